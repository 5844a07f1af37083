// SPDX-License-Identifier: BSD-3-Clause
#include "methods.h"

#include "cli_args.h"

#include <pcl_ext/core/memory.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#ifdef PCL_EXT_BENCH_HAVE_LEVELSET
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/normal_orientation.h>
#include <pcl_ext/surface/tv_spline.h>
#endif

#include <sstream>

#include <dlfcn.h>
#include <unistd.h>

namespace pcl_ext {
namespace bench {

namespace {

// PCL's own reconstructors (pcl::Poisson, pcl::MarchingCubesHoppe) live in libpcl_surface, which
// loads VTK and qhull: about 20 MB of resident library pages that every bench_run process would
// carry, ours included. They are built into a module (pcl_peers.cpp) that bench_run opens only
// when one of them runs, so each method's peak memory holds only the libraries it uses.
using PeerEntry = void (*) (const pcl::PCLPointCloud2&, const MethodOptions&, pcl::PolygonMesh&, MethodReport&);

void
runPeer (const char* symbol, const pcl::PCLPointCloud2& input, const MethodOptions& options,
         pcl::PolygonMesh& output, MethodReport& report)
{
  // Beside this executable first (a copied bench_run with its module), then where the build put it.
  std::vector<std::string> candidates;
  const std::string dir = pcl_ext::tools::executableDirectory ();
  if (!dir.empty ())
    candidates.push_back (dir + PCL_EXT_BENCH_PEERS_MODULE_NAME);
  candidates.push_back (PCL_EXT_BENCH_PEERS_MODULE);
  std::string why;
  for (const std::string& path : candidates)
  {
    void* module = ::dlopen (path.c_str (), RTLD_NOW | RTLD_LOCAL);
    if (!module)
    {
      const char* e = ::dlerror ();
      why += (why.empty () ? "" : "; ") + std::string (e ? e : path.c_str ());
      continue;
    }
    auto entry = reinterpret_cast<PeerEntry> (::dlsym (module, symbol));
    if (!entry)
    {
      report.error = std::string ("module ") + path + " has no " + symbol;
      return;
    }
    entry (input, options, output, report); // the module stays loaded until the process exits
    return;
  }
  report.error = "cannot open the PCL peers module: " + why;
}

void
runPoisson (const pcl::PCLPointCloud2& input, bool, const MethodOptions& options,
            pcl::PolygonMesh& output, MethodReport& report)
{
  runPeer ("pcl_ext_bench_poisson", input, options, output, report);
}

void
runHoppe (const pcl::PCLPointCloud2& input, bool, const MethodOptions& options,
          pcl::PolygonMesh& output, MethodReport& report)
{
  runPeer ("pcl_ext_bench_hoppe", input, options, output, report);
}

#ifdef PCL_EXT_BENCH_HAVE_LEVELSET
template <typename PointT>
void
runLevelSetTyped (const pcl::PCLPointCloud2& input, const MethodOptions& options,
                  pcl::PolygonMesh& output, MethodReport& report)
{
  pcl::LevelSetPDE<PointT> ls;
  if (options.resolution > 0)
    ls.setResolution (options.resolution);
  if (options.winding_steps > 0)
  {
    auto p = ls.getParameters ();
    p.max_steps_coarse_winding = options.winding_steps;
    ls.setParameters (p);
  }
  if (options.simple_erosion >= 0)
  {
    auto p = ls.getParameters ();
    p.simple_erosion = options.simple_erosion == 1;
    p.simple_erosion_retry = false;
    ls.setParameters (p);
  }
  if (options.band_width > 0.0)
  {
    auto p = ls.getParameters ();
    p.band_width = options.band_width;
    ls.setParameters (p);
  }
  if (options.winding_coarse > 0)
  {
    auto p = ls.getParameters ();
    p.winding_finest = false;
    ls.setParameters (p);
  }
  if (options.refine_levels >= 0)
    ls.setRefineLevels (options.refine_levels);
  if (options.restore_lips >= 0)
    ls.setRestoreLostSamples (options.restore_lips == 1);
  // No setSearchMethod: the class builds its KdTree on the finite points (a given tree is re-fed).
  ls.setInputCloud (convert<PointT> (input));
  const double before = static_cast<double> (pcl_ext::numerics::currentResidentBytes ());
  ls.reconstruct (output);
  if (!ls.getLastError ().empty ())
    report.error = ls.getLastError ();
  const auto& r = ls.getLastResult ();
  report.values = {{"phase_rbf_seconds", r.rbf_seconds},
                   {"phase_flow_seconds", r.flow_seconds},
                   {"phase_mesh_seconds", r.mesh_seconds},
                   {"phase_projection_seconds", r.projection_seconds},
                   {"phase_data_projection_seconds", r.data_projection_seconds},
                   {"data_projected_vertices", static_cast<double> (r.data_projected_vertices)},
                   {"phase_fairing_seconds", r.fairing_seconds},
                   {"outliers_removed", static_cast<double> (r.outliers_removed)},
                   {"initial_components", static_cast<double> (r.initial_components)},
                   {"initial_euler", static_cast<double> (r.initial_euler)},
                   {"coarse_retry", r.coarse_retry ? 1.0 : 0.0},
                   {"simple_retry", r.simple_retry ? 1.0 : 0.0},
                   {"restored_walls", static_cast<double> (r.restored_walls)},
                   {"restored_wall_voxels", static_cast<double> (r.restored_wall_voxels)},
                   {"restored_lost_samples", static_cast<double> (r.restored_lost_samples)},
                   {"raised_resolution", static_cast<double> (r.raised_resolution)},
                   {"refined_resolution", static_cast<double> (r.refined_resolution)},
                   {"unsmoothed_retry", r.unsmoothed_retry ? 1.0 : 0.0},
                   {"smoothed", ls.getLastSmoothed () ? 1.0 : 0.0},
                   {"normals_estimated", r.normals_estimated ? 1.0 : 0.0},
                   {"phase_orientation_seconds", r.orientation_seconds},
                   {"noise_ratio", ls.getLastNoise ().ratio ()},
                   {"resolution", static_cast<double> (ls.getUsedResolution ())},
                   {"memory_estimate_mb", r.estimated_bytes / 1e6},
                   {"memory_before_mb", before / 1e6},
                   {"sample_coverage", r.sample_coverage},
                   {"resolution_spacing_cells", r.resolution_choice.spacing * r.resolution_choice.resolution},
                   {"resolution_feature_cells", r.resolution_choice.feature * r.resolution_choice.resolution}};
  if (!r.levels.empty ())
  {
    report.values.push_back ({"winding_number", r.levels.front ().winding_number ? 1.0 : 0.0});
    report.values.push_back ({"closing_radius", static_cast<double> (r.levels.front ().closing_radius)});
    std::size_t kept = 0, unjoined = 0;
    for (const auto& level : r.levels)
    {
      kept += level.kept_voxels;
      unjoined += level.unjoined_voxels;
      if (level.refined)
      {
        report.values.push_back ({"refine_samples", static_cast<double> (level.refine_samples)});
        report.values.push_back ({"refine_region_voxels", static_cast<double> (level.region_voxels)});
        report.values.push_back ({"phase_refine_seconds", level.seconds});
        report.values.push_back ({"refine_added_voxels", static_cast<double> (level.added_voxels)});
      }
    }
    report.values.push_back ({"kept_voxels", static_cast<double> (kept)});
    report.values.push_back ({"unjoined_voxels", static_cast<double> (unjoined)});
  }
  std::ostringstream s;
  s << "resolution " << (ls.getResolution () > 0 ? std::to_string (ls.getResolution ()) : "automatic (max " + std::to_string (ls.getMaxResolution ()) + ")") << ", levels " << ls.getLevels () << ", winding number on the "
    << (ls.getParameters ().winding_finest ? "finest" : "coarsest") << " level, winding steps "
    << ls.getParameters ().max_steps_coarse_winding << ", erosion "
    << (ls.getParameters ().simple_erosion ? "through simple points only"
        : ls.getParameters ().simple_erosion_retry ? "free, through simple points only after a split" : "free")
    << (ls.getParameters ().grow_without_joining ? ", growth without joining" : ", free growth")
    << ", refine levels " << ls.getParameters ().refine_levels << " (distance " << ls.getParameters ().refine_distance << " voxels), "
    << pcl::getFieldsList (input) << " input, class defaults otherwise";
  report.settings = s.str ();
}

void
runLevelSet (const pcl::PCLPointCloud2& input, bool has_normals, const MethodOptions& options,
             pcl::PolygonMesh& output, MethodReport& report)
{
  if (has_normals)
    runLevelSetTyped<pcl::PointNormal> (input, options, output, report);
  else
    runLevelSetTyped<pcl::PointXYZ> (input, options, output, report);
}

// TVSpline at the defaults of pcd_to_mesh -method tvspline (the class defaults): the input's own
// normals, or, without normals, what pcd_to_mesh does: PCL normals oriented by a coarse
// LevelSetPDE field (pcl_ext::estimateOrientedNormals), timed as part of the run.
void
runTVSpline (const pcl::PCLPointCloud2& input, bool has_normals, const MethodOptions& options,
             pcl::PolygonMesh& output, MethodReport& report)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  if (options.resolution > 0)
    tvs.setResolution (options.resolution);
  if (options.refine_levels >= 0)
    tvs.setRefineLevels (options.refine_levels);
  if (options.tv_fine_iterations > 0)
    tvs.setIterations (tvs.getIterationsCoarse (), options.tv_fine_iterations);
  if (options.tv_data_projection != -2)
    tvs.setDataProjection (options.tv_data_projection);
  if (options.tv_sampling > 0)
  {
    auto q = tvs.getParameters ();
    q.sampling = options.tv_sampling;
    tvs.setParameters (q);
  }
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud;
  pcl_ext::NormalOrientationResult orientation;
  // pcd_to_mesh's rule (pcl_ext::chooseNormalSource): given, re-oriented when some are invalid, or
  // estimated.
  pcl_ext::NormalSource source = pcl_ext::NormalSource::estimate;
  if (has_normals)
  {
    cloud = convert<pcl::PointNormal> (input);
    std::size_t finite = 0, valid = 0;
    pcl_ext::countNormals (*cloud, finite, valid);
    source = pcl_ext::chooseNormalSource (finite, valid);
  }
  if (source == pcl_ext::NormalSource::estimate)
  {
    cloud.reset (new pcl::PointCloud<pcl::PointNormal>);
    const pcl_ext::numerics::Status s = pcl_ext::estimateOrientedNormals (*convert<pcl::PointXYZ> (input), *cloud, {}, &orientation);
    if (!s.ok)
    {
      report.error = "normal estimation: " + s.message;
      return;
    }
  }
  else if (source == pcl_ext::NormalSource::orient)
  {
    const pcl_ext::numerics::Status s = pcl_ext::orientNormals (*cloud, {}, &orientation);
    if (!s.ok)
    {
      report.error = "normal orientation: " + s.message;
      return;
    }
  }
  tvs.setInputCloud (cloud);
  const double before = static_cast<double> (pcl_ext::numerics::currentResidentBytes ());
  tvs.reconstruct (output);
  if (!tvs.getLastError ().empty ())
    report.error = tvs.getLastError ();
  const auto& r = tvs.getLastResult ();
  report.values = {{"phase_solve_seconds", r.solve_seconds},
                   {"phase_mesh_seconds", r.mesh_seconds},
                   {"phase_projection_seconds", r.projection_seconds},
                   {"phase_data_projection_seconds", r.data_projection_seconds},
                   {"data_projected_vertices", static_cast<double> (r.data_projected_vertices)},
                   {"noise_ratio", r.noise_ratio},
                   {"unsupported_components", static_cast<double> (r.unsupported_components)},
                   {"removed_components", static_cast<double> (r.removed_components)},
                   {"thin_cavities", static_cast<double> (r.thin_cavities)},
                   {"handle_regions", static_cast<double> (r.handle_regions)},
                   {"handles_cut", static_cast<double> (r.handles_cut)},
                   {"outliers_removed", static_cast<double> (r.outliers_removed)},
                   {"resolution", static_cast<double> (tvs.getUsedResolution ())},
                   {"memory_estimate_mb", r.estimated_bytes / 1e6},
                   {"memory_before_mb", before / 1e6},
                   {"sample_coverage", r.sample_coverage},
                   {"resolution_spacing_cells", r.resolution_choice.spacing * r.resolution_choice.resolution},
                   {"resolution_feature_cells", r.resolution_choice.feature * r.resolution_choice.resolution}};
  for (const auto& level : r.levels)
    if (level.refinement)
    {
      report.values.push_back ({"refined_samples", static_cast<double> (level.refine_samples)});
      report.values.push_back ({"refined_active", level.active_fraction});
      break;
    }
  if (source != pcl_ext::NormalSource::input)
  {
    report.values.push_back ({"phase_normals_seconds", orientation.field_seconds + orientation.estimation_seconds +
                                                           orientation.orientation_seconds});
    report.values.push_back ({"normals_flipped", static_cast<double> (orientation.flipped)});
    report.values.push_back ({"normals_unresolved", static_cast<double> (orientation.unresolved)});
    report.values.push_back ({"normals_seeded", static_cast<double> (orientation.seeded)}); // > 0: the field failed
    report.values.push_back ({"normals_field_resolution", static_cast<double> (orientation.field_resolution)});
    report.values.push_back ({"normals_field_coverage", orientation.field_coverage});
  }
  std::ostringstream s;
  s << (source == pcl_ext::NormalSource::input    ? "input normals"
        : source == pcl_ext::NormalSource::orient ? "input normals, invalid ones estimated, all re-oriented by a LevelSetPDE field at 128 (automatic where it misses data)"
                                                  : "normals estimated (k 16) and oriented by a LevelSetPDE field at 128 (automatic where it misses data)")
    << ", resolution " << (tvs.getResolution () > 0 ? std::to_string (tvs.getResolution ()) : "automatic (max " + std::to_string (tvs.getMaxResolution ()) + ")") << ", levels " << tvs.getLevels ()
    << ", refine levels " << tvs.getRefineLevels () << " (distance " << tvs.getRefineDistance () << " cells)"
    << ", iterations " << tvs.getIterationsCoarse () << "," << tvs.getIterationsFine ()
    << ", alpha/lambda automatic per level, class defaults otherwise";
  if (!r.levels.empty ())
    s << " (finest alpha " << r.levels.back ().alpha << ", lambda " << r.levels.back ().lambda << ")";
  report.settings = s.str ();
}
#endif

// A method's variant: \a Run with one MethodOptions field (\a Field) set to \a kValue (the
// runners-up of the defaults in doc/TUNING.md: erosion, band width, refinement, sampling, data
// projection).
template <auto Field, auto kValue,
          void (*Run) (const pcl::PCLPointCloud2&, bool, const MethodOptions&, pcl::PolygonMesh&, MethodReport&)>
void
runWith (const pcl::PCLPointCloud2& input, bool has_normals, const MethodOptions& options, pcl::PolygonMesh& output,
         MethodReport& report)
{
  MethodOptions variant = options;
  variant.*Field = kValue;
  Run (input, has_normals, variant, output, report);
}

} // namespace

const std::vector<Method>&
methods ()
{
  static const std::vector<Method> table = {
#ifdef PCL_EXT_BENCH_HAVE_LEVELSET
    {"levelset", false, true, "pcl::LevelSetPDE (PointNormal, or PointXYZ without normals), automatic resolution",
     runLevelSet},
    {"levelset_free_erosion", false, true,
     "pcl::LevelSetPDE as levelset, the flow eroding through any voxel, also after a split (simple_erosion_retry false)",
     runWith<&MethodOptions::simple_erosion, 0, runLevelSet>},
    {"levelset_simple_erosion", false, true,
     "pcl::LevelSetPDE as levelset, eroding through simple points only on the winding-number level, always "
     "(simple_erosion true)",
     runWith<&MethodOptions::simple_erosion, 1, runLevelSet>},
    {"levelset_band3", false, true,
     "pcl::LevelSetPDE as levelset, the winding number's start in a band 3 voxels wide each side (band_width 3, "
     "the default before 2c8a03a; default 2)",
     runWith<&MethodOptions::band_width, 3, runLevelSet>},
    {"levelset_eroded_lips", false, true,
     "pcl::LevelSetPDE as levelset, what the winding level's later steps eroded from thin lips left eroded "
     "(setRestoreLostSamples (false); default true)",
     runWith<&MethodOptions::restore_lips, 0, runLevelSet>},
    {"levelset_refine", false, true,
     "pcl::LevelSetPDE as levelset, with one local refinement level around the samples the finest level left off "
     "its surface (setRefineLevels (1); default 0)",
     runWith<&MethodOptions::refine_levels, 1, runLevelSet>},
    {"tvspline", false, false,
     "pcl::TVSpline<pcl::PointNormal>, class defaults (automatic resolution); without normals, PCL normals oriented by "
     "a coarse LevelSetPDE field as in pcd_to_mesh",
     runTVSpline},
    {"tvspline_uniform", false, false,
     "pcl::TVSpline<pcl::PointNormal> as tvspline, without its local refinement level (setRefineLevels (0))",
     runWith<&MethodOptions::refine_levels, 0, runTVSpline>},
    {"tvspline_data_projection", false, false,
     "pcl::TVSpline<pcl::PointNormal> as tvspline, the vertices always moved onto the samples' surface "
     "(setDataProjection (1), also on noisy samples)",
     runWith<&MethodOptions::tv_data_projection, 1, runTVSpline>},
    {"tvspline_spline_only", false, false,
     "pcl::TVSpline<pcl::PointNormal> as tvspline, the vertices left on the spline's zero set (setDataProjection (0))",
     runWith<&MethodOptions::tv_data_projection, 0, runTVSpline>},
    {"tvspline_sampling4", false, false, "pcl::TVSpline<pcl::PointNormal> as tvspline, 4 mesh voxels per uniform spline cell (default 3)",
     runWith<&MethodOptions::tv_sampling, 4, runTVSpline>},

#endif
    {"poisson", true, false, "pcl::Poisson<pcl::PointNormal>, depth 8", runPoisson},
    {"hoppe", true, false, "pcl::MarchingCubesHoppe<pcl::PointNormal>, grid 128^3", runHoppe},
  };
  return table;
}

const Method*
findMethod (const std::string& name)
{
  for (const auto& m : methods ())
    if (name == m.name)
      return &m;
  return nullptr;
}

} // namespace bench
} // namespace pcl_ext
