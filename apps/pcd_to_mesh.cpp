// SPDX-License-Identifier: BSD-3-Clause
// pcd_to_mesh: watertight mesh from a point cloud with pcl::LevelSetPDE or pcl::TVSpline.
//
// Exit codes: 0 success, 1 error (bad arguments, unreadable input, reconstruction failed, write
// failed), 130 interrupted. On any error a single line "pcd_to_mesh: error: ..." goes to stderr
// and no output file is created: the mesh is written to OUTPUT.tmp-<pid> and renamed at the end.
// -screenshot / -view (pcl_ext_view) come after the mesh is written: their failure exits 1 with
// one line but keeps the mesh. Without an X display they are refused before the reconstruction.

#include "cli_args.h"
#include "mesh_view.h"

#include <pcl_ext/core/memory.h>
#include <pcl_ext/surface/boolean.h>
#include <pcl_ext/surface/height_field.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/mesh_trimming.h>
#include <pcl_ext/core/timing.h>
#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>
#include <pcl_ext/io/pcl_verbosity.h>
#include <pcl_ext/surface/normal_orientation.h>
#include <pcl_ext/surface/tv_spline.h>
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/vtk_io.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using Parameters = pcl_ext::numerics::LevelSetPDEParameters;
using TVParameters = pcl_ext::numerics::TVSplineParameters;

enum class Method { levelset, tvspline };

/** Flags that only one method reads; giving one with the other method is an error. */
constexpr const char* kDemoInput = "bunny_sample.pcd";
constexpr const char* kDemoOutput = "bunny_mesh.ply";

/** Every failure is thrown as this and turned into one stderr line and exit code 1 by main. */
struct Failure : std::runtime_error
{
  explicit Failure (const std::string& what) : std::runtime_error (what) {}
};

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void onInterrupt (int) { g_interrupted = 1; }

/** A length given as world units ("0.05") or as a percentage of the input's bounding-box
  * diagonal ("2%"). */
struct Length
{
  double value = 0.0;
  bool percent = false;
  bool given = false;
  double resolve (double diagonal) const { return percent ? 0.01 * value * diagonal : value; }
};

/** A length > 0 (world units, or "N%"). */
bool parseLength (const std::string& text, Length& out)
{
  std::string number = text;
  out.percent = !number.empty () && number.back () == '%';
  if (out.percent)
    number.pop_back ();
  double v = 0.0;
  if (!pcl_ext::tools::parseDouble (number, v) || !std::isfinite (v) || !(v > 0.0))
    return false;
  out.value = v;
  out.given = true;
  return true;
}

struct Options
{
  std::string input, output;
  std::string second_input;        ///< B of "A B OUTPUT -union|-intersection|-difference" (empty: none)
  bool boolean = false;
  pcl_ext::BooleanOperation operation = pcl_ext::BooleanOperation::Union;
  Method method = Method::levelset;
  Parameters params;              ///< -method levelset
  TVParameters tv;                ///< -method tvspline
  pcl_ext::NormalOrientationOptions normals; ///< -method tvspline, input without (usable) normals
  bool orient_normals = false;    ///< -method tvspline: re-orient the input's normals
  bool use_normals = true;
  bool quiet = false;
  bool demo = false;
  bool view = false;               ///< -view: window after the reconstruction
  std::string screenshot;          ///< -screenshot FILE.png (empty: none)
  Length trim;                     ///< -trim D: remove the surface farther than D from the data
  Length max_hole_size;            ///< -max_hole_size S: holes up to S stay closed, larger ones open
  bool height_field = false;       ///< -height_field: close an airborne scan by a skirt, reconstruct, trim
  bool attributes = true;          ///< vertex colours / intensity / confidence (-no_attributes: off)
  pcl_ext::view::ViewOptions view_options; ///< -screenshot_size, -distance_colors
};

struct Timings
{
  double load = 0, normals = 0, reconstruct = 0, save = 0; // normals: -method tvspline, outside reconstruct
  /** The method's own phases, in the order they are printed ("rbf", "flow", ... or "normals", "solve", ...). */
  std::vector<std::pair<std::string, double>> phases;
  int resolution = 0; ///< the finest resolution the method used (automatic or given), for the summary
};

using pcl_ext::numerics::secondsSince;
using pcl_ext::io::lowerExtension;

std::string onOff (bool b) { return b ? "on" : "off"; }

/** -max_memory MB in bytes (at least 1 MB). */
std::size_t memoryBytes (int megabytes)
{
  if (megabytes < 1)
    throw Failure ("-max_memory must be at least 1 (MB)");
  return static_cast<std::size_t> (megabytes) * 1000000;
}

/** Whether the classes add the vertex attributes themselves: not with -height_field, whose
  * classes see the skirt as samples (the confidence is measured to the scan alone afterwards). */
bool classAttributes (const Options& opt) { return opt.attributes && !opt.height_field; }

std::string formatNumber (double v)
{
  std::ostringstream o;
  o << v;
  return o.str ();
}

/** The summary's coverage line (pcl_ext::sampleCoverage: each point averaged with its nearest). */
std::string coverageLine (double coverage)
{
  return "coverage:   " + formatNumber (100.0 * coverage) + " % of the points (each averaged with its " +
         std::to_string (pcl_ext::kCoverageNeighbours - 1) + " nearest) within " + formatNumber (pcl_ext::kCoverageVoxels) +
         " voxels of the surface\n";
}

/** -h: the usage, then the flag table of \a parser (every accepted flag, with its default). */
void printHelp (const std::string& name, const pcl_ext::tools::ArgParser& parser)
{
  parser.printHelpPage (
      "Usage: " + name + " [INPUT OUTPUT] [options]\n"
      "       " + name + " A B OUTPUT -union|-intersection|-difference [options]\n\n"
      "Reconstructs a watertight triangle mesh from a point cloud; with two clouds and an operation,\n"
      "the union, intersection or difference (A minus B) of their reconstructions as one surface.\n"
      "  INPUT   .pcd, .ply, or .xyz/.txt text ('x y z' or 'x y z nx ny nz' per line); normals are\n"
      "          used when present, finite and non-zero (else levelset uses PCA normals inside the\n"
      "          library, tvspline estimates and orients them, see below)\n"
      "  OUTPUT  .ply (binary), .obj, .vtk or .stl (binary), chosen by the extension\n"
      "Without INPUT and OUTPUT it runs the demo: data/" + std::string (kDemoInput) + " -> ./" + kDemoOutput + "\n\n",
      "\nExit status: 0 success, 1 error, 130 interrupted. No output file is left on error.\n");
}

// ---------------------------------------------------------------------------------------------
// Arguments

/** Locate the demo cloud: the source tree baked in at configure time, then beside the executable
  * (build tree: <build>/apps/pcd_to_mesh; install tree: <prefix>/bin/pcd_to_mesh). */
std::string findDemoInput ()
{
  std::vector<fs::path> candidates = {fs::path (PCL_EXT_SOURCE_DIR) / "data" / kDemoInput};
  std::error_code ec;
  const std::string exe_dir = pcl_ext::tools::executableDirectory ();
  if (!exe_dir.empty ())
  {
    const fs::path dir (exe_dir);
    candidates.push_back (dir / ".." / ".." / "data" / kDemoInput);
    candidates.push_back (dir / ".." / PCL_EXT_INSTALL_DATADIR / kDemoInput);
  }
  std::string looked;
  for (const auto& c : candidates)
  {
    if (fs::is_regular_file (c, ec))
      return c.lexically_normal ().string ();
    looked += (looked.empty () ? "" : ", ") + c.lexically_normal ().string ();
  }
  throw Failure ("demo input " + std::string (kDemoInput) + " not found (looked in " + looked + ")");
}

/** Returns false when -h was given (help printed). */
bool parseArguments (int argc, char** argv, Options& opt)
{
  const pcl::LevelSetPDE<pcl::PointXYZ> defaults;
  opt.params = defaults.getParameters ();
  opt.use_normals = defaults.getUseNormals ();
  Parameters& p = opt.params;
  const pcl::TVSpline<pcl::PointNormal> tv_defaults;
  opt.tv = tv_defaults.getParameters ();
  TVParameters& tv = opt.tv;

  std::string method = "levelset";
  int resolution = 0, max_resolution = 0, max_memory = 0, levels = 0;
  bool no_normals = false, no_curvature = false, no_projection = false, no_fairing = false, keep_sheets = false,
       keep_cavities = false, keep_handles = false, keep_outliers = false, winding_coarse = false;
  // One table: each flag is registered once, under the method it belongs to ("" = both), with
  // its help; the defaults shown are the classes' own (opt.params and opt.tv hold them here).
  const pcl_ext::NormalOrientationOptions nd;
  const auto n = formatNumber;
  pcl_ext::tools::ArgParser parser;
  parser.beginSection ("Options of both methods:");
  parser.addString ("-method", method, {"M", "levelset (pcl::LevelSetPDE, default) or tvspline (pcl::TVSpline)"});
  parser.addInt ("-resolution", resolution,
                 {"N", "cells along the longest side of the bounding box; default 0: chosen from the samples' "
                       "spacing and thinnest parts (printed)"});
  parser.addInt ("-max_resolution", max_resolution,
                 {"N", "upper bound of the automatic resolution (default levelset " +
                           n (p.auto_resolution.max_resolution) + ", tvspline " + n (tv.auto_resolution.max_resolution) + ")"});
  parser.addInt ("-max_memory", max_memory,
                 {"MB", "memory the reconstruction may add, in MB: above its estimate it refuses before the work "
                        "(default: what the system has available)"});
  parser.addInt ("-levels", levels,
                 {"N", "coarse-to-fine levels (default levelset " + n (p.levels) +
                        ", tvspline automatic: at least 3, the coarsest at most 32 cells; 2 at 32-63, 1 below)"});
  int refine_levels = 0;
  double refine_distance = 0.0;
  parser.addInt ("-refine_levels", refine_levels,
                 {"N", "local refinement levels after the uniform ones, cells half as large around the samples the "
                       "finer level left off its surface (levelset [0, 1], default " + n (p.refine_levels) +
                       "; tvspline [0, 4], default " + n (tv.refine_levels) + "; 0: uniform cells only)"});
  parser.addDouble ("-refine_distance", refine_distance,
                    {"D", "a sample farther than D cells from the level's surface asks for a finer level around it "
                          "(default levelset " + n (p.refine_distance) + ", tvspline " + n (tv.refine_distance) + ")"});
  parser.addSwitch ("-no_normals", no_normals, "ignore the input's normals (tvspline: estimate and orient new ones)");
  parser.addSwitch ("-no_projection", no_projection,
                    "no final projection of the vertices onto the surface (default " + onOff (p.project_vertices) +
                        "; tvspline: " + n (tv.projection_iterations) + " Newton iterations -> 0, no data projection)");
  parser.addSwitch ("-keep_outliers", keep_outliers,
                    "keep every point (default: isolated points and clusters under " +
                        n (pcl_ext::detail::kOutlierMinClusterFraction * 100.0) + " % of the points, linked at " +
                        n (pcl_ext::detail::kOutlierLinkFactor) + " median " + n (pcl_ext::detail::kOutlierK) +
                        "-NN distances, and points whose given normal is within " +
                        n (std::round (std::acos (pcl_ext::detail::kNormalOutlierMinCos) * 180.0 / M_PI)) +
                        " degrees of " +
                        (pcl_ext::detail::kNormalOutlierMinAgreeing == 1 ? std::string ("none")
                                                                         : "fewer than " + n (pcl_ext::detail::kNormalOutlierMinAgreeing)) +
                        " of its " + n (pcl_ext::detail::kNormalOutlierK) + " neighbours', are dropped)");
  parser.addSwitch ("-quiet", opt.quiet, "print errors only");
  bool no_attributes = false;
  parser.addSwitch ("-no_attributes", no_attributes,
                    "write x y z and normals only: no colours, intensity, sample_distance, sample_density");
  parser.beginSection ("Open surfaces (after the reconstruction; a length is world units, or N% of the input's\n"
                       "bounding-box diagonal):");
  parser.addCustom ("-trim", [&opt] (const std::string& v) { return parseLength (v, opt.trim); },
                    "a length > 0 (world units, or N%)",
                    {"D", "remove the surface farther than D from every input point, cutting along that distance "
                          "(with -max_hole_size: default " + n (pcl_ext::kTrimSpacings) +
                          " median point spacings); without -max_hole_size every hole (a region deeper than " +
                          n (pcl_ext::kMinHoleDepth) + " D) is opened"});
  parser.addCustom ("-max_hole_size", [&opt] (const std::string& v) { return parseLength (v, opt.max_hole_size); },
                    "a length > 0 (world units, or N%)",
                    {"S", "keep holes up to diameter S closed, open larger ones (default: everything closed)"});
  parser.addSwitch ("-height_field", opt.height_field,
                    "the input is an open airborne scan (terrain, buildings; z up): closed by a floor and walls "
                    "(pcl_ext::heightFieldSkirt) for the reconstruction, which are trimmed off again (with -trim "
                    "and -max_hole_size as given)");
  bool op_union = false, op_intersection = false, op_difference = false;
  parser.beginSection ("Boolean operations (A B OUTPUT; each input reconstructed with the options above, the fields\n"
                       "combined on the finer of the two grids):");
  parser.addSwitch ("-union", op_union, "inside A or inside B");
  parser.addSwitch ("-intersection", op_intersection, "inside A and inside B (an empty result is an error)");
  parser.addSwitch ("-difference", op_difference, "inside A and outside B (an empty result is an error)");
  std::string screenshot_size;
  parser.beginSection ("Viewer (after the mesh is written; needs an X display, else run under\n"
                       "xvfb-run -a -s \"-screen 0 1600x1200x24\"):");
  parser.addSwitch ("-view", opt.view, "open a window: input points left, mesh right, one camera");
  parser.addString ("-screenshot", opt.screenshot, {"FILE.png", "render that view offscreen to FILE.png"});
  parser.addString ("-screenshot_size", screenshot_size,
                    {"WxH", "size of the image and the window (default " + n (opt.view_options.width) + "x" +
                                n (opt.view_options.height) + ")"});
  parser.addSwitch ("-distance_colors", opt.view_options.distance_colors,
                    "colour the mesh by the distance of each vertex to the nearest input point, in % of the "
                    "input's bounding-box diagonal (window: key d)");
  parser.addVerbatim (pcl_ext::view::keyHelp ());
  parser.setGroup ("levelset");
  parser.beginSection ("Options of -method levelset (defaults from pcl::LevelSetPDE):");
  parser.addDouble ("-level_ratio", p.level_ratio,
                    {"R", "resolution ratio between successive levels (default " + n (p.level_ratio) + ")"});
  parser.addDouble ("-epsilon", p.epsilon, {"E", "epsilon of |grad u|_eps (default " + n (p.epsilon) + ")"});
  parser.addDouble ("-time_step", p.time_step, {"T", "time step in voxels (default " + n (p.time_step) + ")"});
  parser.addIntPair ("-max_steps", p.max_steps_coarse, p.max_steps_fine,
                     {"C,F", "step limits, coarsest level and finer levels (default " + n (p.max_steps_coarse) + "," +
                                 n (p.max_steps_fine) + ")"});
  parser.addSwitch ("-winding_coarse", winding_coarse,
                    "with oriented normals, decide inside/outside by the winding number on the coarsest level "
                    "and run every level (default: on the finest level, which then runs alone)");
  parser.addInt ("-winding_steps", p.max_steps_coarse_winding,
                 {"W", "step limit of the level the winding number of oriented normals initialised (default " +
                           n (p.max_steps_coarse_winding) + ")"});
  parser.addDouble ("-tolerance", p.tolerance,
                    {"T", "stop a level when the surface moves less than T voxels per step (RMS; default " +
                              n (p.tolerance) + ")"});
  parser.addDouble ("-band_width", p.band_width,
                    {"B", "narrow-band half width in voxels, coarsest level (default " + n (p.band_width) + ")"});
  parser.addDouble ("-smoothed_band_width", p.smoothed_band_width,
                    {"B", "coarsest band half width for input smoothed for noise (default " + n (p.smoothed_band_width) + ")"});
  parser.addDouble ("-closing_band_width", p.closing_band_width,
                    {"B", "coarsest band half width (at least) with the tagging start (default " + n (p.closing_band_width) + ")"});
  parser.addDouble ("-fine_band_width", p.fine_band_width,
                    {"B", "narrow-band half width in voxels, finer levels (default " + n (p.fine_band_width) + ")"});
  parser.addDouble ("-max_hole_fill", p.max_hole_fill,
                    {"D", "cap of the edge weight in voxels (default " + n (p.max_hole_fill) + ")"});
  parser.addInt ("-closing_radius", p.fixed_closing_radius,
                 {"R", "closing radius in coarsest voxels, -1 = automatic (default " + n (p.fixed_closing_radius) + ")"});
  parser.addInt ("-k", p.rbf.k_neighbors, {"K", "neighbours per local RBF patch, 4 to 64 (default " + n (p.rbf.k_neighbors) + ")"});
  parser.addInt ("-smoothing", p.smoothing,
                 {"M", "MLS smoothing of noisy input: -1 automatic, 0 off, 1 on (default " + n (p.smoothing) + ")"});
  parser.addSwitch ("-no_curvature", no_curvature,
                    "no curvature compensation (default " + onOff (p.curvature_compensation) +
                        ", but off on input smoothed for noise)");
  parser.addSwitch ("-no_fairing", no_fairing,
                    "no bi-harmonic fairing of the surface far from the data (default " + onOff (p.fair_unsupported) +
                        ")");
  parser.setGroup ("tvspline");
  parser.beginSection ("Options of -method tvspline (defaults from pcl::TVSpline):");
  parser.addCustom ("-alpha", [&tv] (const std::string& v) {
                      if (v == "auto")
                      {
                        tv.alpha = -1.0;
                        return true;
                      }
                      return pcl_ext::tools::parseDouble (v, tv.alpha) && tv.alpha > 0.0; },
                    "a number > 0 or auto",
                    {"A", "weight of the normal term, > 0, or auto (default auto: per level (" + n (tv.alpha_length) +
                              " x max(cell, point spacing))^2)"});
  parser.addCustom ("-lambda", [&tv] (const std::string& v) {
                      if (v == "auto")
                      {
                        tv.lambda = -1.0;
                        return true;
                      }
                      return pcl_ext::tools::parseDouble (v, tv.lambda) && tv.lambda >= 0.0; },
                    "a number >= 0 or auto",
                    {"L", "weight of the total variation, >= 0 (0: none), or auto (default auto: " +
                              n (tv.lambda_ratio) + " x alpha)"});
  parser.addDouble ("-mu", tv.mu_factor,
                    {"F", "split Bregman penalty in multiples of lambda (default " + n (tv.mu_factor) + ")"});
  parser.addIntPair ("-iterations", tv.iterations_coarse, tv.iterations_fine,
                     {"C,F", "split Bregman iterations, coarsest level and finer levels (default " +
                                 n (tv.iterations_coarse) + "," + n (tv.iterations_fine) + ")"});
  parser.addInt ("-sampling", tv.sampling,
                 {"S", "mesh voxels per spline cell of the finest uniform level, [1, 8] (default " + n (tv.sampling) + ")"});
  parser.addInt ("-data_projection", tv.data_projection,
                 {"M", "move the vertices onto the samples' own surface: -1 when they are not noisy (noise / spacing <= " +
                         n (tv.data_projection_noise) + "), 0 never, 1 always (default " + n (tv.data_projection) + ")"});
  parser.addSwitch ("-keep_sheets", keep_sheets, "keep the mesh components no input point supports (default: removed)");
  parser.addSwitch ("-keep_cavities", keep_cavities,
                    "keep closed cavities thinner on average than a spline cell (default: filled, a gap sealed at its rim)");
  parser.addSwitch ("-keep_handles", keep_handles,
                    "keep handles grown through space the samples say is outside (default: cut, a bridge across a narrow gap)");
  parser.addSwitch ("-orient_normals", opt.orient_normals,
                    "re-orient the input's normals (directions kept, invalid ones estimated)");
  parser.addInt ("-normal_k", opt.normals.k_neighbors,
                 {"K", "neighbours of the PCA normals (default " + n (nd.k_neighbors) + ")"});
  parser.addNote ("TVSpline needs oriented normals: when the input has none (or -no_normals) they are estimated by PCA "
                  "(pcl::NormalEstimationOMP) and oriented outward by a coarse pcl::LevelSetPDE field (resolution " +
                  n (nd.field_resolution) + ", again at its automatic resolution when that one leaves more than 20 % of the "
                  "points off its surface); normals the input has are used as given unless -orient_normals.");

  std::vector<std::string> files;
  std::string error;
  if (!parser.parse (argc, argv, files, error))
    throw Failure (error);
  if (parser.help ())
  {
    printHelp (pcl_ext::tools::programName (argv[0]), parser);
    return false;
  }
  if (method == "levelset")
    opt.method = Method::levelset;
  else if (method == "tvspline")
    opt.method = Method::tvspline;
  else
    throw Failure ("unknown method '" + method + "' (use levelset or tvspline)");
  const std::string other = opt.method == Method::levelset ? "tvspline" : "levelset";
  const std::vector<std::string> foreign = parser.givenIn (other);
  if (!foreign.empty ())
    throw Failure ("option '" + foreign.front () + "' belongs to -method " + other + ", not " + method);
  if (no_normals)
    opt.use_normals = false;
  opt.attributes = !no_attributes;
  if (parser.given ("-screenshot") && lowerExtension (opt.screenshot) != ".png")
    throw Failure ("-screenshot '" + opt.screenshot + "' must end in .png");
  if (parser.given ("-screenshot_size") &&
      !pcl_ext::view::parseSize (screenshot_size, opt.view_options.width, opt.view_options.height))
    throw Failure ("invalid -screenshot_size '" + screenshot_size + "' (expected WxH, each 16 to 8192)");
  if ((parser.given ("-screenshot_size") || parser.given ("-distance_colors")) && !opt.view &&
      opt.screenshot.empty ())
    throw Failure ("-screenshot_size and -distance_colors need -screenshot or -view");
  if (opt.method == Method::levelset)
  {
    if (parser.given ("-resolution"))
      p.resolution = resolution;
    if (parser.given ("-max_resolution"))
      p.auto_resolution.max_resolution = max_resolution;
    if (parser.given ("-max_memory"))
      p.max_memory = memoryBytes (max_memory);
    if (parser.given ("-levels"))
      p.levels = levels;
    if (parser.given ("-refine_levels"))
      p.refine_levels = refine_levels;
    if (parser.given ("-refine_distance"))
      p.refine_distance = refine_distance;
    if (no_curvature)
      p.curvature_compensation = false;
    if (no_projection)
      p.project_vertices = false;
    if (no_fairing)
      p.fair_unsupported = false;
    if (winding_coarse)
      p.winding_finest = false;
    if (keep_outliers)
      p.remove_outliers = false;
    const pcl_ext::numerics::Status status = pcl_ext::numerics::validate (p);
    if (!status.ok)
      throw Failure ("invalid parameters: " + status.message);
  }
  else
  {
    if (parser.given ("-resolution"))
      tv.resolution = resolution;
    if (parser.given ("-max_resolution"))
      tv.auto_resolution.max_resolution = max_resolution;
    if (parser.given ("-max_memory"))
      tv.max_memory = memoryBytes (max_memory);
    if (parser.given ("-levels"))
      tv.levels = levels;
    if (parser.given ("-refine_levels"))
      tv.refine_levels = refine_levels;
    if (parser.given ("-refine_distance"))
      tv.refine_distance = refine_distance;
    if (no_projection)
    {
      tv.projection_iterations = 0;
      tv.data_projection = 0;
    }
    if (keep_sheets)
      tv.remove_unsupported = false;
    if (keep_cavities)
      tv.fill_thin_cavities = false;
    if (keep_handles)
      tv.cut_unsupported_handles = false;
    if (keep_outliers)
      tv.remove_outliers = false;
    if (no_normals && opt.orient_normals)
      throw Failure ("-no_normals (estimate new normals) and -orient_normals (re-orient the input's) exclude each other");
    if (opt.normals.k_neighbors < 3 || opt.normals.k_neighbors > 256)
      throw Failure ("invalid parameters: -normal_k must be in [3, 256]");
    const pcl_ext::numerics::Status status = pcl_ext::numerics::validate (tv);
    if (!status.ok)
      throw Failure ("invalid parameters: " + status.message);
  }

  const int operations = int (op_union) + int (op_intersection) + int (op_difference);
  if (operations > 1)
    throw Failure ("-union, -intersection and -difference exclude each other");
  opt.boolean = operations == 1;
  opt.operation = op_intersection ? pcl_ext::BooleanOperation::Intersection
                : op_difference   ? pcl_ext::BooleanOperation::Difference
                                  : pcl_ext::BooleanOperation::Union;
  if (opt.boolean && opt.height_field)
    throw Failure ("-height_field and the Boolean operations exclude each other");
  if (opt.boolean)
  {
    if (files.size () != 3)
      throw Failure (std::string ("-") + pcl_ext::numerics::toString (opt.operation) + " expects A B OUTPUT, got " +
                     std::to_string (files.size ()) + " file argument(s) (see -h)");
    opt.input = files[0];
    opt.second_input = files[1];
    opt.output = files[2];
  }
  else if (files.size () == 3)
    throw Failure ("three file arguments need -union, -intersection or -difference (A B OUTPUT; see -h)");
  else if (files.empty ())
  {
    opt.demo = true;
    opt.input = findDemoInput ();
    opt.output = kDemoOutput;
  }
  else if (files.size () == 2)
  {
    opt.input = files[0];
    opt.output = files[1];
  }
  else
    throw Failure ("expected INPUT and OUTPUT, got " + std::to_string (files.size ()) +
                   " file argument(s) (see -h)");

  const std::string ext = lowerExtension (opt.output);
  if (ext != ".ply" && ext != ".obj" && ext != ".vtk" && ext != ".stl")
    throw Failure ("unknown output extension '" + ext + "' of '" + opt.output + "' (use .ply, .obj, .vtk or .stl)");
  std::error_code ec;
  if (fs::exists (opt.output, ec) && fs::equivalent (opt.input, opt.output, ec))
    throw Failure ("output '" + opt.output + "' is the input file");
  if (opt.boolean && fs::exists (opt.output, ec) && fs::equivalent (opt.second_input, opt.output, ec))
    throw Failure ("output '" + opt.output + "' is the input file '" + opt.second_input + "'");
  return true;
}

// ---------------------------------------------------------------------------------------------
// Input

using pcl_ext::io::LoadedCloud;

LoadedCloud loadCloud (const std::string& path, bool use_normals)
{
  LoadedCloud in;
  const pcl_ext::numerics::Status s = pcl_ext::io::loadCloud (path, use_normals, in);
  if (!s.ok)
    throw Failure (s.message);
  return in;
}

// ---------------------------------------------------------------------------------------------
// Reconstruction

/** Progress on stderr: a redrawn bar on a terminal, one line per phase (and per 25%) otherwise. */
class ProgressBar
{
public:
  explicit ProgressBar (bool enabled) : enabled_ (enabled), tty_ (::isatty (STDERR_FILENO) != 0) {}

  void update (double fraction, const std::string& phase)
  {
    if (!enabled_)
      return;
    const int percent = static_cast<int> (std::lround (100.0 * std::clamp (fraction, 0.0, 1.0)));
    if (tty_)
    {
      if (percent == percent_ && phase == phase_)
        return;
      constexpr int width = 40;
      const int filled = percent * width / 100;
      std::fprintf (stderr, "\r  %-12.12s [%s%s] %3d%%", phase.c_str (), std::string (filled, '#').c_str (),
                    std::string (width - filled, '.').c_str (), percent);
      open_line_ = true;
    }
    else if (phase != phase_ || percent / 25 != percent_ / 25)
      std::fprintf (stderr, "  progress: %-12s %3d%%\n", phase.c_str (), percent);
    std::fflush (stderr);
    percent_ = percent;
    phase_ = phase;
  }

  /** End the bar's line so that what follows starts in column 0. */
  void finish ()
  {
    if (open_line_)
      std::fputc ('\n', stderr);
    open_line_ = false;
  }

private:
  bool enabled_, tty_;
  bool open_line_ = false;
  int percent_ = -1;
  std::string phase_;
};

/** The library's progress shown on \a bar; a SIGINT / SIGTERM cancels the run. */
std::function<bool (double, const std::string&)> reportTo (ProgressBar& bar)
{
  return [&bar] (double fraction, const std::string& phase) {
    bar.update (fraction, phase);
    return g_interrupted == 0;
  };
}

/** " (fields ignored: rgb label)" and the shift of far-away coordinates, for the input line. */
std::string inputNotes (const LoadedCloud& in)
{
  std::ostringstream o;
  if (!in.ignored_fields.empty ())
    o << "\n            fields ignored: " << in.ignored_fields;
  if (!in.origin.isZero ())
    o << std::setprecision (15) << "\n            far from the origin: shifted by (" << in.origin.x () << ", "
      << in.origin.y () << ", " << in.origin.z () << ") in double before the reconstruction, shifted back on output";
  return o.str ();
}

/** The "input:" and "output:" lines of both methods; \a normals says what happens to the normals. */
std::string describeInput (const Options& opt, const LoadedCloud& in, const std::string& normals)
{
  std::ostringstream o;
  o << "input:      " << opt.input << (opt.demo ? " (demo)" : "") << ": " << in.points << " points, "
    << in.finite_points << " finite, normals: " << normals << inputNotes (in) << "\noutput:     " << opt.output << "\n";
  return o.str ();
}

/** "none", "ignored" or "none valid": why the input's normals are not used. */
std::string missingNormals (const Options& opt, const LoadedCloud& in)
{
  return in.normal_fields ? (opt.use_normals ? "none valid" : "ignored") : "none";
}

/** "N" for a given resolution, "auto (max M)" for the automatic one. */
std::string resolutionSetting (int resolution, const pcl_ext::numerics::ResolutionRule& rule)
{
  return resolution > 0 ? std::to_string (resolution) : "auto (max " + std::to_string (rule.max_resolution) + ")";
}

/** The resolution line of the summary: the automatic choice and its reasons, or the given one. */
void printResolution (int used, const pcl_ext::numerics::ResolutionChoice& choice, double estimated_bytes)
{
  std::cout << "resolution: " << (choice.resolution > 0 ? choice.describe () : std::to_string (used) + " (given)")
            << (choice.resolution > 0 && used != choice.resolution ? "; used " + std::to_string (used) : std::string ())
            << "\n";
  if (estimated_bytes > 0.0)
    std::cout << "memory:     " << pcl_ext::numerics::formatBytes (estimated_bytes) << " estimated for the run, "
              << pcl_ext::numerics::formatBytes (static_cast<double> (pcl_ext::numerics::peakResidentBytes ()))
              << " peak of the process\n";
  std::cout << std::flush;
}

void printParameters (const Options& opt, const LoadedCloud& in)
{
  const Parameters& p = opt.params;
  std::ostringstream o;
  o << describeInput (opt, in, in.with_normals ? std::to_string (in.valid_normals) + " valid (pcl::PointNormal)"
                                               : missingNormals (opt, in) + " -> PCA (pcl::PointXYZ)")
    << "parameters: method levelset, resolution " << resolutionSetting (p.resolution, p.auto_resolution) << ", levels " << p.levels
    << " (ratio " << p.level_ratio << "), epsilon " << p.epsilon << ", time_step " << p.time_step << ", max_steps " << p.max_steps_coarse
    << "," << p.max_steps_fine << " (" << p.max_steps_coarse_winding << " after the winding number, on the "
    << (p.winding_finest ? "finest" : "coarsest") << " level)" << ", tolerance " << p.tolerance << "\n"
    << "            band_width " << p.band_width << "," << p.fine_band_width << " (smoothed input " << p.smoothed_band_width
    << ", tagging start " << p.closing_band_width << "), max_hole_fill " << p.max_hole_fill
    << ", closing_radius " << (p.fixed_closing_radius < 0 ? std::string ("auto") : std::to_string (p.fixed_closing_radius))
    << ", k " << p.rbf.k_neighbors << ", curvature " << onOff (p.curvature_compensation)
    << ", projection " << onOff (p.project_vertices) << ", fairing " << onOff (p.fair_unsupported) << ", smoothing "
    << (p.smoothing < 0 ? std::string ("auto") : onOff (p.smoothing > 0)) << ", eroded lips "
    << (p.restore_lost_samples ? "restored" : "left") << "\n"
    << "            min_coarse_resolution " << p.min_coarse_resolution << ", solver_tolerance "
    << p.solver_tolerance << ", solver_max_iterations " << p.solver_max_iterations
    << ", redistance_interval " << p.redistance_interval << ", refine " << p.refine_levels << " (distance "
    << p.refine_distance << " voxels)\n";
  std::cout << o.str () << std::flush;
}

void printLevelStatistics (const std::vector<pcl_ext::numerics::LevelStatistics>& levels)
{
  std::ostringstream o;
  o << "levels:\n"
    << "  level  res  steps  converged  pcg_its  max_residual  motion_vox  band_voxels  band  closing  seconds\n";
  for (std::size_t i = 0; i < levels.size (); ++i)
  {
    const auto& s = levels[i];
    o << "  " << std::setw (5) << (s.refined ? "r" + std::to_string (i) : std::to_string (i)) << std::setw (5) << s.resolution
      << std::setw (7) << s.steps << std::setw (11) << (s.converged ? "yes" : "no") << std::setw (9) << s.solver_iterations
      << std::setw (14) << std::setprecision (3) << std::scientific << s.max_solver_residual
      << std::fixed << std::setprecision (4) << std::setw (12) << s.interface_motion
      << std::defaultfloat << std::setw (13) << s.band_voxels
      << std::setw (6) << std::setprecision (3) << s.band_width
      << std::setw (9) << (i > 0 ? std::string ("-") : s.winding_number ? std::string ("winding") : std::to_string (s.closing_radius))
      << std::setw (9) << std::fixed << std::setprecision (3) << s.seconds << std::defaultfloat << "\n";
  }
  for (std::size_t i = 0; i < levels.size (); ++i)
  {
    const auto& s = levels[i];
    o << "  level " << i << " [s]: start " << std::fixed << std::setprecision (3) << s.start_seconds << ", cache "
      << s.cache_seconds << ", assemble " << s.assemble_seconds << ", pcg " << s.solve_seconds << ", redistance "
      << s.redistance_seconds << std::defaultfloat;
    if (s.refined)
      o << " (refinement: " << s.refine_samples << " samples asked, region " << s.region_voxels << " voxels)";
    o << "\n";
  }
  std::cout << o.str () << std::flush;
}

void printOutliers (std::size_t removed, bool enabled)
{
  if (!enabled)
    std::cout << "outliers:   kept (-keep_outliers)\n" << std::flush;
  else
    std::cout << "outliers:   " << removed << " points dropped (isolated, in clusters under "
              << pcl_ext::detail::kOutlierMinClusterFraction * 100.0
              << " % of the points, or with a normal unlike its neighbours')\n" << std::flush;
}

/** The part both methods share: progress bar, the timed reconstruct() with PCL's console
  * silenced (the class's warnings are printed from getLastWarnings(), one "pcd_to_mesh: warning:"
  * line each unless -quiet, its error from getLastError() as the one error line), the interrupt
  * check. */
template <typename Reconstructor>
pcl::PolygonMesh reconstructWith (Reconstructor& method, const Options& opt, Timings& t)
{
  ProgressBar bar (!opt.quiet);
  method.setProgressCallback (reportTo (bar));
  pcl::PolygonMesh mesh;
  {
    const pcl_ext::io::ScopedPclVerbosity quiet;
    const auto start = std::chrono::steady_clock::now ();
    method.reconstruct (mesh);
    t.reconstruct = secondsSince (start);
  }
  bar.finish ();
  if (g_interrupted)
    throw Failure ("interrupted");
  if (!opt.quiet)
    for (const std::string& w : method.getLastWarnings ())
      std::cerr << "pcd_to_mesh: warning: " << w << "\n";
  if (mesh.polygons.empty () || mesh.cloud.width * mesh.cloud.height == 0)
  {
    const std::string why = method.getLastError ();
    throw Failure ("reconstruction produced an empty mesh" + (why.empty () ? std::string () : ": " + why));
  }
  return mesh;
}

template <typename PointT>
pcl::PolygonMesh compute (const typename pcl::PointCloud<PointT>::Ptr& cloud, const Options& opt, Timings& t,
                          pcl_ext::numerics::ImplicitField& field, double& cell)
{
  pcl::LevelSetPDE<PointT> lsp;
  lsp.setParameters (opt.params);
  lsp.setVertexAttributes (classAttributes (opt));
  lsp.setUseNormals (opt.use_normals);
  lsp.setInputCloud (cloud);
  const pcl::PolygonMesh mesh = reconstructWith (lsp, opt, t);
  field = lsp.getImplicitField ();
  cell = lsp.getCellSize ();
  const auto& r = lsp.getLastResult ();
  t.phases = {{"rbf", r.rbf_seconds}, {"resolution", r.resolution_choice.seconds}, {"flow", r.flow_seconds}, {"mesh", r.mesh_seconds},
              {"projection", r.projection_seconds}, {"data projection", r.data_projection_seconds},
              {"fairing", r.fairing_seconds}};
  t.resolution = lsp.getUsedResolution ();
  if (!opt.quiet)
  {
    printResolution (t.resolution, r.resolution_choice, r.estimated_bytes);
    printLevelStatistics (lsp.getLevelStatistics ());
    printOutliers (r.outliers_removed, opt.params.remove_outliers);
    std::cout << "components: " << r.components << " (initial surface " << r.initial_components << ", chi "
              << r.initial_euler << "; "
              << r.removed_components << " small bubbles removed"
              << (r.simple_retry ? "; the flow split the surface, added handles or cut handles the points show, the run eroding through simple points only was kept" : "")
              << (r.restored_walls > 0 ? "; " + std::to_string (r.restored_walls) + " hole(s) the flow punched through thin walls put back" : std::string ())
              << (r.restored_lost_samples > 0 ? "; an eroded lip put back under " + std::to_string (r.restored_lost_samples) + " samples" : std::string ())
              << (r.coarse_retry ? "; the finest-level start split the surface, the coarse start was kept" : "")
              << (r.unsmoothed_retry ? "; the smoothed input's surface left data off it, the unsmoothed input's was kept" : "")
              << (r.normals_estimated ? "; started from the winding number of PCA normals oriented by a coarse field" : "")
              << ")\n";
    std::cout << coverageLine (r.sample_coverage) << std::flush;
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// -method tvspline

/** Where the normals TVSpline gets come from. */
using pcl_ext::NormalSource;

NormalSource normalSource (const Options& opt, const LoadedCloud& in)
{
  return in.with_normals ? pcl_ext::chooseNormalSource (in.finite_points, in.valid_normals, opt.orient_normals)
                         : NormalSource::estimate;
}

void printTVSplineParameters (const Options& opt, const LoadedCloud& in)
{
  const TVParameters& p = opt.tv;
  const NormalSource source = normalSource (opt, in);
  const std::string normals =
    source == NormalSource::input    ? std::to_string (in.valid_normals) + " valid, used as given"
    : source == NormalSource::orient ? std::to_string (in.valid_normals) + " valid -> " +
                                         (opt.orient_normals ? "" : "invalid ones estimated, ") + "re-oriented"
                                     : missingNormals (opt, in) + " -> estimated and oriented";
  std::ostringstream o;
  o << describeInput (opt, in, normals + " (pcl::PointNormal)")
    << "parameters: method tvspline, resolution " << resolutionSetting (p.resolution, p.auto_resolution) << ", levels "
    << (p.levels > 0 ? std::to_string (p.levels) : std::string ("auto")) << ", alpha "
    << (p.alpha <= 0 ? "auto (length " + formatNumber (p.alpha_length) + ")" : formatNumber (p.alpha)) << ", lambda "
    << (p.lambda < 0 ? "auto (" + formatNumber (p.lambda_ratio) + " x alpha)" : formatNumber (p.lambda))
    << ", mu " << p.mu_factor << " x lambda, iterations " << p.iterations_coarse << "," << p.iterations_fine
    << ", refine " << p.refine_levels << " (distance " << p.refine_distance << " cells)\n"
    << "            tolerance " << p.tolerance << ", solver_tolerance " << p.solver_tolerance
    << ", solver_max_iterations " << p.solver_max_iterations << ", padding " << p.padding << ", sampling "
    << p.sampling << ", projection " << p.projection_iterations << " iterations, data projection "
    << (p.data_projection < 0 ? "auto" : p.data_projection > 0 ? "on" : "off") << ", support_distance "
    << p.support_distance << ", unsupported components " << (p.remove_unsupported ? "removed" : "kept")
    << ", thin cavities " << (p.fill_thin_cavities ? "filled" : "kept") << ", unsupported handles "
    << (p.cut_unsupported_handles ? "cut" : "kept") << "\n";
  if (source != NormalSource::input)
    o << "            normals: PCA k " << opt.normals.k_neighbors << " (pcl::NormalEstimationOMP, "
      << opt.normals.threads << " threads), orientation by a pcl::LevelSetPDE of resolution "
      << opt.normals.field_resolution << (opt.normals.refine_field_coverage > 0.0 ? " (automatic where it misses data)" : "")
      << ", min agreement " << opt.normals.min_agreement << "\n";
  std::cout << o.str () << std::flush;
}

/** The cloud TVSpline gets: the input's when its normals are all valid (and no -orient_normals),
  * else a copy with estimated and/or re-oriented normals. */
pcl::PointCloud<pcl::PointNormal>::Ptr prepareNormals (const Options& opt, const LoadedCloud& in, Timings& t)
{
  const NormalSource source = normalSource (opt, in);
  if (source == NormalSource::input)
    return in.with_normals;

  pcl_ext::NormalOrientationOptions no = opt.normals;
  ProgressBar bar (!opt.quiet);
  no.progress = reportTo (bar);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  pcl_ext::NormalOrientationResult r;
  // Errors come back in the Status (one line below); the inner level set's PCL messages repeat them.
  pcl_ext::numerics::Status status;
  {
    const pcl_ext::io::ScopedPclVerbosity quiet;
    const auto start = std::chrono::steady_clock::now ();
    if (source == NormalSource::estimate)
      status = pcl_ext::estimateOrientedNormals (*in.xyz, *cloud, no, &r);
    else
    {
      *cloud = *in.with_normals;
      status = pcl_ext::orientNormals (*cloud, no, &r);
    }
    t.normals = secondsSince (start);
  }
  bar.finish ();
  if (g_interrupted)
    throw Failure ("interrupted");
  if (!status.ok)
    throw Failure (status.message);
  if (!r.field_error.empty ())
    std::cerr << "pcd_to_mesh: warning: normal orientation without a field: " << r.field_error << "; each of "
              << r.seeded << " part(s) oriented from its point farthest from the centroid, then propagated; an open "
                 "scan has no inside, check the side the normals face\n";
  if (!opt.quiet)
  {
    std::ostringstream o;
    o << "normals:    " << (source == NormalSource::estimate ? "estimated" : "re-oriented") << " for "
      << r.output_points << " points (" << r.estimated << " by PCA), oriented: " << r.oriented_by_field
      << " by the field (resolution " << r.field_resolution
      << (r.field_refined ? ", automatic: the one at " + std::to_string (no.field_resolution) + " missed part of the data" : "")
      << "), " << r.propagated << " propagated, " << r.unresolved << " unresolved; " << r.flipped
      << " flipped\n"
      << "            " << r.invalid_pca << " PCA normals zero or NaN (" << r.replaced_by_field
      << " set to the field gradient, " << r.dropped << " points dropped), " << r.non_finite_points
      << " non-finite points dropped; " << std::fixed << std::setprecision (3) << t.normals << " s (pca "
      << r.estimation_seconds << ", field " << r.field_seconds << ", orientation " << r.orientation_seconds << ")\n";
    std::cout << o.str () << std::flush;
  }
  return cloud;
}

void printTVSplineLevels (const std::vector<pcl_ext::numerics::TVSplineLevelStatistics>& levels)
{
  std::ostringstream o;
  o << "levels:\n"
    << "  level  res         cells   points  active   stored      alpha     lambda  iterations  converged  pcg_its  max_residual"
       "  last_change  components  unsupported  seconds\n";
  for (std::size_t i = 0; i < levels.size (); ++i)
  {
    const auto& s = levels[i];
    const std::string cells = std::to_string (s.cells[0]) + "x" + std::to_string (s.cells[1]) + "x" +
                              std::to_string (s.cells[2]);
    o << "  " << std::setw (5) << (s.refinement ? "r" + std::to_string (i) : std::to_string (i)) << std::setw (5) << s.resolution << std::setw (14) << cells << std::setw (9) << s.points
      << std::fixed << std::setprecision (2) << std::setw (8) << s.active_fraction << std::setw (9)
      << (std::to_string (s.stored_coefficients / 1000) + "k") << std::scientific << std::setprecision (3) << std::setw (11) << s.alpha << std::setw (11) << s.lambda
      << std::setw (12) << s.iterations << std::setw (11) << (s.converged ? "yes" : "no")
      << std::setw (9) << s.solver_iterations << std::setw (14) << s.max_solver_residual
      << std::setw (13) << s.last_change << std::setw (12) << s.components << std::setw (13)
      << s.unsupported_components << std::fixed << std::setw (9) << s.seconds << std::defaultfloat;
    if (s.refinement)
      o << "  (refined around " << s.refine_samples << " samples)";
    o << "\n";
  }
  std::cout << o.str () << std::flush;
}

pcl::PolygonMesh computeTVSpline (const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, const Options& opt, Timings& t,
                                  pcl_ext::numerics::ImplicitField& field, double& cell)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setParameters (opt.tv);
  tvs.setVertexAttributes (classAttributes (opt));
  tvs.setInputCloud (cloud);
  const pcl::PolygonMesh mesh = reconstructWith (tvs, opt, t);
  field = tvs.getImplicitField ();
  cell = tvs.getCellSize ();
  const auto& r = tvs.getLastResult ();
  t.phases = {{"normals", t.normals}, {"resolution", r.resolution_choice.seconds}, {"solve", r.solve_seconds}, {"mesh", r.mesh_seconds},
              {"projection", r.projection_seconds}, {"data projection", r.data_projection_seconds}};
  t.resolution = tvs.getUsedResolution ();
  if (!opt.quiet)
  {
    printResolution (t.resolution, r.resolution_choice, r.estimated_bytes);
    printTVSplineLevels (tvs.getLevelStatistics ());
    printOutliers (r.outliers_removed, opt.tv.remove_outliers);
    std::ostringstream o;
    o << "components: " << r.unsupported_components << " unsupported (fewer than max("
      << opt.tv.min_support_points << ", " << 100.0 * opt.tv.min_support_fraction
      << " %) of the points within " << opt.tv.support_distance << " cells nearest to them), " << r.removed_components << " of them removed"
      << (opt.tv.remove_unsupported ? "" : " (-keep_sheets)") << "; " << r.small_components
      << " small bubbles removed, " << r.thin_cavities << " thin cavities filled\n";
    o << "handles: " << r.handle_regions << " regions inside the fit and outside by the samples' normals next to unsupported surface, "
      << r.carved_handle_regions << " carved out (" << r.handles_cut << " handles cut)" << (opt.tv.cut_unsupported_handles ? "" : " (-keep_handles)") << "\n";
    o << "data projection: " << r.data_projected_vertices << " vertices moved onto the samples' surface";
    if (opt.tv.data_projection < 0)
      o << " (noise / spacing " << formatNumber (r.noise_ratio)
        << (r.noise_ratio <= opt.tv.data_projection_noise ? " <= " : " > ") << formatNumber (opt.tv.data_projection_noise) << ")";
    o << "\n" << coverageLine (r.sample_coverage);
    std::cout << o.str () << std::flush;
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Output

/** OUTPUT.tmp-<pid> created now (fails before a long run when the directory is not writable). */
void probeWritable (const std::string& path)
{
  pcl_ext::io::AtomicOutput probe (path);
  const pcl_ext::numerics::Status s = probe.open ();
  if (!s.ok)
    throw Failure (s.message);
}

/** Through OUTPUT.tmp-<pid>, renamed at the end (never a partial OUTPUT); shifted back by
  * \a origin (in double for .ply). Not renamed when interrupted meanwhile. */
void saveMesh (const pcl::PolygonMesh& mesh, const std::string& output, const Eigen::Vector3d& origin)
{
  const std::string ext = lowerExtension (output);
  if (!origin.isZero () && ext != ".ply" && ext != ".vtk")
    std::cerr << "pcd_to_mesh: warning: " << ext.substr (1)
              << " holds float coordinates: far from the origin they are rounded (write .ply or .vtk for double)\n";
  const pcl_ext::numerics::Status s = pcl_ext::io::saveMesh (output, mesh, origin, [] { return !g_interrupted; });
  if (g_interrupted)
    throw Failure ("interrupted");
  if (!s.ok)
    throw Failure (s.message);
}

/** -screenshot and -view: the mesh is already written, a failure here keeps it. */
void showResult (const Options& opt, const std::vector<const LoadedCloud*>& inputs, const pcl::PolygonMesh& mesh,
                 const Timings& t, const Eigen::Vector3d& origin)
{
  pcl_ext::view::Scene scene;
  std::size_t finite_points = 0;
  for (const LoadedCloud* in : inputs)
  {
    auto points = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
    if (in->with_normals)
      pcl::copyPointCloud (*in->with_normals, *points);
    else
      *points = *in->xyz;
    // The clouds hold (file - their origin); shown relative to the mesh's \a origin.
    const Eigen::Vector3f shift = (in->origin - origin).cast<float> ();
    if (!shift.isZero ())
      for (auto& p : *points)
        p.getVector3fMap () += shift;
    scene.clouds.push_back (points);
    finite_points += in->finite_points;
  }
  scene.meshes.push_back (std::make_shared<pcl::PolygonMesh> (mesh));
  const int resolution = t.resolution;
  std::ostringstream title;
  title << "pcd_to_mesh: " << (opt.method == Method::tvspline ? "tvspline" : "levelset") << ", resolution "
        << resolution << ", " << std::fixed << std::setprecision (2) << t.normals + t.reconstruct << " s - "
        << fs::path (opt.input).filename ().string ();
  if (opt.boolean)
    title << " " << pcl_ext::numerics::toString (opt.operation) << " " << fs::path (opt.second_input).filename ().string ();
  scene.title = title.str ();
  scene.cloud_label = (inputs.size () > 1 ? "inputs: " : "input: ") + std::to_string (finite_points) + " points";
  scene.mesh_label = "mesh: " + std::to_string (mesh.cloud.width * mesh.cloud.height) + " vertices, " +
                     std::to_string (mesh.polygons.size ()) + " triangles";
  const char* phase = "-screenshot";
  try
  {
    if (!opt.screenshot.empty ())
    {
      const pcl_ext::view::DistanceSummary d = pcl_ext::view::saveScreenshot (scene, opt.view_options, opt.screenshot);
      if (!opt.quiet)
      {
        std::ostringstream o;
        o << "screenshot: " << opt.screenshot << " (" << opt.view_options.width << "x" << opt.view_options.height << ")";
        if (opt.view_options.distance_colors && d.computed)
          o << ", distance of the vertices to the input: max " << d.max_percent << " %, mean " << d.mean_percent
            << " % of the diagonal " << d.diagonal;
        std::cout << o.str () << "\n" << std::flush;
      }
    }
    if (opt.view)
    {
      phase = "-view";
      // The mesh is written: Ctrl-C may end the program again while the window is open.
      std::signal (SIGINT, SIG_DFL);
      std::signal (SIGTERM, SIG_DFL);
      if (!opt.quiet)
        std::cout << pcl_ext::view::keyHelp () << std::flush;
      pcl_ext::view::showInteractive (scene, opt.view_options);
    }
  }
  catch (const pcl_ext::view::ViewError& e)
  {
    throw Failure (std::string (phase) + ": " + e.what () +
                   " (the mesh '" + opt.output + "' was written)");
  }
}

/** The finite points of \a in moved by \a shift, with the file's colours and intensity when
  * \a attributes (the samples of pcl_ext::addVertexAttributes). */
pcl_ext::AttributeSamples samplesOf (const LoadedCloud& in, const Eigen::Vector3d& shift, bool attributes)
{
  pcl_ext::AttributeSamples s;
  const std::size_t n = in.with_normals ? in.with_normals->size () : in.xyz->size ();
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3f p = in.with_normals ? (*in.with_normals)[i].getVector3fMap () : (*in.xyz)[i].getVector3fMap ();
    if (!p.allFinite ())
      continue;
    s.points.push_back (p.cast<double> () + shift);
    if (attributes && in.rgb.size () == n)
      s.rgb.push_back (in.rgb[i]);
    if (attributes && in.intensity.size () == n)
      s.intensity.push_back (in.intensity[i]);
  }
  return s;
}

/** The files' colours and intensity onto \a mesh's vertices, from the points of the \a inputs
  * (each moved by its shift) when every input has them; the library's classes got the points
  * only, the confidence they added stays. */
void addFileAttributes (const std::vector<std::pair<const LoadedCloud*, Eigen::Vector3d>>& inputs, pcl::PolygonMesh& mesh)
{
  // (Called only with the attributes on.) Colours and intensity only when every input has them.
  pcl_ext::AttributeSamples samples;
  for (const auto& [in, shift] : inputs)
    pcl_ext::appendSamples (samplesOf (*in, shift, true), samples);
  for (const bool colours : {true, false})
    if ((colours ? samples.rgb.empty () : samples.intensity.empty ()) &&
        std::any_of (inputs.begin (), inputs.end (), [colours] (const auto& in) {
          return colours ? !in.first->rgb.empty () : !in.first->intensity.empty ();
        }))
      std::cerr << "pcd_to_mesh: warning: only one input has " << (colours ? "colours" : "intensity")
                << ": the result has none\n";
  if (samples.rgb.empty () && samples.intensity.empty ())
    return;
  pcl_ext::VertexAttributeOptions o;
  o.confidence = false;
  const pcl_ext::numerics::Status st = pcl_ext::addVertexAttributes (samples, o, mesh);
  if (!st.ok)
    throw Failure ("vertex colours / intensity: " + st.message);
}

/** sample_distance and sample_density of \a mesh's vertices (replacing those it has), measured to
  * \a samples in cells of \a cell. */
void addConfidence (const pcl_ext::AttributeSamples& samples, double cell, pcl::PolygonMesh& mesh)
{
  pcl_ext::VertexAttributeOptions o;
  o.colours = o.intensity = false;
  o.cell = cell;
  const pcl_ext::numerics::Status st = pcl_ext::addVertexAttributes (samples, o, mesh);
  if (!st.ok)
    throw Failure ("vertex confidence: " + st.message);
}

/** -trim / -max_hole_size on \a mesh, the distances measured to \a samples. */
void trimOutput (const Options& opt, const pcl_ext::AttributeSamples& samples, pcl::PolygonMesh& mesh,
                 const std::vector<Eigen::Vector3d>& remove = {})
{
  if (!opt.trim.given && !opt.max_hole_size.given && remove.empty ())
    return;
  Eigen::Vector3d lo = samples.points.front (), hi = lo;
  for (const auto& p : samples.points)
  {
    lo = lo.cwiseMin (p);
    hi = hi.cwiseMax (p);
  }
  const double diagonal = (hi - lo).norm ();
  pcl_ext::TrimOptions o;
  o.distance = opt.trim.given ? opt.trim.resolve (diagonal) : pcl_ext::defaultTrimDistance (samples.points);
  o.max_hole_size = opt.max_hole_size.given ? opt.max_hole_size.resolve (diagonal) : 0.0;
  o.remove = remove;
  pcl_ext::TrimResult r;
  const pcl_ext::numerics::Status s = pcl_ext::trimMesh (samples.points, o, mesh, &r);
  if (!s.ok)
    throw Failure ("trimming: " + s.message);
  if (!opt.quiet)
    std::cout << "trim:       distance " << o.distance << (opt.trim.given ? "" : " (default)")
              << (o.max_hole_size > 0.0 ? ", holes up to " + formatNumber (o.max_hole_size) + " closed" : std::string ())
              << ": " << r.regions << " region(s) beyond it, " << r.opened << " opened, " << r.boundary_loops
              << " boundary loop(s)\n" << std::flush;
}

/** One input: loaded, described, reconstructed with the chosen method. */
struct Reconstructed
{
  LoadedCloud in;
  pcl::PolygonMesh mesh;
  pcl_ext::numerics::ImplicitField field;
  double cell = 0.0; ///< world length of the finest cell (the unit of sample_distance)
};

Reconstructed reconstructInput (const Options& opt, Timings& t)
{
  Reconstructed r;
  const auto start = std::chrono::steady_clock::now ();
  r.in = loadCloud (opt.input, opt.use_normals);
  t.load = secondsSince (start);
  for (const std::string& w : r.in.warnings)
    std::cerr << "pcd_to_mesh: warning: " << w << "\n";
  if (g_interrupted)
    throw Failure ("interrupted");
  // -height_field: the reconstruction sees the scan plus its skirt (without normals), the
  // attributes and the trim the scan alone.
  LoadedCloud closed;
  const LoadedCloud* to_reconstruct = &r.in;
  std::vector<Eigen::Vector3d> skirt;
  if (opt.height_field)
  {
    const pcl_ext::AttributeSamples scan = samplesOf (r.in, Eigen::Vector3d::Zero (), false);
    const pcl_ext::numerics::Status s = pcl_ext::heightFieldSkirt (scan.points, pcl_ext::HeightFieldOptions (), skirt);
    if (!s.ok)
      throw Failure ("-height_field: " + s.message);
    closed = r.in;
    closed.with_normals.reset ();
    closed.xyz.reset (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : scan.points)
      closed.xyz->push_back (pcl::PointXYZ (static_cast<float> (p.x ()), static_cast<float> (p.y ()), static_cast<float> (p.z ())));
    for (const auto& p : skirt)
      closed.xyz->push_back (pcl::PointXYZ (static_cast<float> (p.x ()), static_cast<float> (p.y ()), static_cast<float> (p.z ())));
    closed.points = closed.finite_points = closed.xyz->size ();
    closed.valid_normals = 0;
    to_reconstruct = &closed;
    if (!opt.quiet)
      std::cout << "height field: " << skirt.size () << " points of floor and walls added below and around the "
                << scan.points.size () << " of the scan (trimmed off after the reconstruction)\n" << std::flush;
  }
  const LoadedCloud& in = *to_reconstruct;
  if (opt.method == Method::tvspline)
  {
    if (!opt.quiet)
      printTVSplineParameters (opt, r.in);
    const pcl::PointCloud<pcl::PointNormal>::Ptr cloud = prepareNormals (opt, in, t);
    r.mesh = computeTVSpline (cloud, opt, t, r.field, r.cell);
  }
  else
  {
    if (!opt.quiet)
      printParameters (opt, r.in);
    r.mesh = in.with_normals ? compute<pcl::PointNormal> (in.with_normals, opt, t, r.field, r.cell)
                             : compute<pcl::PointXYZ> (in.xyz, opt, t, r.field, r.cell);
  }
  if (!opt.boolean)
  {
    if (opt.attributes)
    {
      addFileAttributes ({{&r.in, Eigen::Vector3d::Zero ()}}, r.mesh);
      // The class saw the scan and its skirt and added no attributes: the confidence to the scan.
      if (opt.height_field)
        addConfidence (samplesOf (r.in, Eigen::Vector3d::Zero (), false), r.cell, r.mesh);
    }
    trimOutput (opt, samplesOf (r.in, Eigen::Vector3d::Zero (), false), r.mesh, skirt);
  }
  return r;
}

int run (int argc, char** argv)
{
  Options opt;
  if (!parseArguments (argc, argv, opt))
    return 0;
  probeWritable (opt.output);
  if (opt.view || !opt.screenshot.empty ())
  {
    const std::string problem = pcl_ext::view::displayProblem ();
    if (!problem.empty ())
      throw Failure ((opt.view ? "-view: " : "-screenshot: ") + problem);
    if (!opt.screenshot.empty ())
      probeWritable (opt.screenshot);
  }

  struct sigaction action = {};
  action.sa_handler = onInterrupt;
  sigemptyset (&action.sa_mask);
  sigaction (SIGINT, &action, nullptr);
  sigaction (SIGTERM, &action, nullptr);

  Timings t;
  Reconstructed a;
  try
  {
    a = reconstructInput (opt, t);
  }
  catch (const Failure& e)
  {
    if (g_interrupted || !opt.boolean)
      throw;
    throw Failure ("A '" + opt.input + "': " + e.what ());
  }
  pcl::PolygonMesh mesh;
  Eigen::Vector3d origin = a.in.origin;
  Reconstructed b;
  if (opt.boolean)
  {
    Options second = opt;
    second.input = opt.second_input;
    Timings tb;
    try
    {
      b = reconstructInput (second, tb);
    }
    catch (const Failure& e)
    {
      if (g_interrupted)
        throw;
      throw Failure ("B '" + opt.second_input + "': " + e.what ());
    }
    // Both fields in the frame of one origin (each file was shifted by its own, in double).
    if (origin.isZero ())
      origin = b.in.origin;
    for (Reconstructed* r : {&a, &b})
    {
      pcl_ext::numerics::Frame frame = r->field.frame ();
      frame.center += r->in.origin - origin;
      r->field.setFrame (frame);
    }
    const auto start = std::chrono::steady_clock::now ();
    pcl_ext::numerics::BooleanResult result;
    std::string error;
    {
      const pcl_ext::io::ScopedPclVerbosity quiet;
      pcl_ext::booleanMesh (a.field, b.field, opt.operation, mesh, 0.0, &result, &error);
    }
    if (g_interrupted)
      throw Failure ("interrupted");
    if (!error.empty ())
      throw Failure (error);
    // Confidence from the samples of both (in voxels of the combined grid), colours from each
    // input that has them.
    {
      pcl_ext::AttributeSamples both = samplesOf (a.in, a.in.origin - origin, false);
      pcl_ext::appendSamples (samplesOf (b.in, b.in.origin - origin, false), both);
      if (opt.attributes)
      {
        pcl_ext::VertexAttributeOptions o;
        o.cell = result.voxel;
        const pcl_ext::numerics::Status s = pcl_ext::addVertexAttributes (both, o, mesh);
        if (!s.ok)
          throw Failure ("vertex attributes: " + s.message);
        addFileAttributes ({{&a.in, a.in.origin - origin}, {&b.in, b.in.origin - origin}}, mesh);
      }
      trimOutput (opt, both, mesh);
    }
    const double seconds = secondsSince (start);
    if (!opt.quiet)
      std::cout << "boolean:    " << pcl_ext::numerics::toString (opt.operation) << " of " << opt.input << " and "
                << opt.second_input << " on a grid of voxel " << result.voxel << ": " << result.components
                << " component(s)\n" << std::flush;
    t.phases = {{"A", t.normals + t.reconstruct}, {"B", tb.normals + tb.reconstruct}, {"boolean", seconds}};
    t.load += tb.load;
    t.normals += tb.normals;
    t.reconstruct += tb.reconstruct + seconds;
  }
  else
    mesh = std::move (a.mesh);
  const auto start = std::chrono::steady_clock::now ();
  saveMesh (mesh, opt.output, origin);
  t.save = secondsSince (start);

  if (!opt.quiet)
  {
    std::ostringstream o;
    o << std::fixed << std::setprecision (3);
    o << "time [s]:   load " << t.load;
    for (const auto& phase : t.phases)
      o << ", " << phase.first << " " << phase.second;
    o << ", save " << t.save << " (reconstruct " << t.reconstruct << ", total "
      << t.load + t.normals + t.reconstruct + t.save << ")\n";
    o << "wrote:      " << opt.output << ": " << mesh.cloud.width * mesh.cloud.height << " vertices, "
      << mesh.polygons.size () << " triangles\n";
    std::cout << o.str () << std::flush;
  }
  if (opt.view || !opt.screenshot.empty ())
  {
    std::vector<const LoadedCloud*> inputs = {&a.in};
    if (opt.boolean)
      inputs.push_back (&b.in);
    showResult (opt, inputs, mesh, t, origin);
  }
  return 0;
}

} // namespace

int main (int argc, char** argv)
{
  return pcl_ext::tools::guardedMain ("pcd_to_mesh", [&] { return run (argc, argv); },
                                      [] { return g_interrupted ? 130 : 1; });
}
