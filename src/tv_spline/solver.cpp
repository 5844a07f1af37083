// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: tricubic B-spline fitted to points and normals with a total-variation penalty, solved
// by split Bregman coarse to fine (doc/TV_SPLINE.md sections 1-5).
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/core/timing.h>
#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/tv_spline/solver.h>

#include <pcl_ext/core/memory.h>
#include <pcl_ext/grid/handle_carving.h>
#include <pcl_ext/grid/vertex_projection.h>

#include <pcl_ext/core/parallel.h>
#include "tv_spline/basis.h"
#include "tv_spline/diagnostics.h"
#include "tv_spline/hierarchy.h"
#include "tv_spline/level.h"

#include <tbb/enumerable_thread_specific.h>


#include <algorithm>
#include <sstream>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>

namespace pcl_ext {
namespace numerics {

namespace {

/// estimateTVSplineBytes: what a fit adds whatever its size, bytes per sample, per coefficient of
/// the coarsest level (stored on its whole box) and per cell of the finest surface (the finer
/// levels' bricks near the data, the split Bregman variables of their active cells, the sampled
/// zero set and the mesh). Least squares (relative) over spheres of 50 000, 150 000 and 300 000
/// points (resolutions 64, 88, 128: test_automatic_resolution) and the corpus bunny with 10^6
/// samples at 288 (bench_all -corpus -shapes bunny00 -variants n1m -methods tvspline@288): within
/// 1.2 % on the four; doc/ARCHITECTURE.md, "Memory".
constexpr double kTVSplineBaseBytes = 13e6;
constexpr double kTVSplineBytesPerPoint = 42.0;
constexpr double kTVSplineBytesPerCoefficient = 106.0;
constexpr double kTVSplineBytesPerSurfaceCell = 5430.0;
/// A refinement level's additions (checked once its blocks are chosen): per stored coefficient
/// (its value, the solver's vectors and lists), per active cell (the split Bregman variables of 8
/// Gauss points) and per surface cell of the mesh grid (the sampled zero set and the mesh).
constexpr double kRefineBytesPerCoefficient = 106.0;
constexpr double kRefineBytesPerCell = 400.0;
constexpr double kRefineBytesPerMeshCell = 1500.0;
constexpr int kRefineMargin = 3;
/// The mesh grid's surface voxels per finest uniform surface cell, in units of the 4 of sampling 2
/// (kRefineBytesPerMeshCell is per such unit).
double meshCellsPerSurfaceCell (const TVSplineParameters& p) { return 0.25 * p.sampling * p.sampling; }
/// Up to sampling 3 (2.25 units) the mesh stays under the solve's peak: the sphere tests' peaks
/// (test_automatic_resolution: 50 000, 150 000, 300 000 points) at 3 are those at 2 (+1 MB at 50 000).
constexpr double kMeshCellsUnderSolvePeak = 2.25;
/// The data projection moves a vertex only when a sample lies within this many spacings of it
/// (farther: a filled hole, where the spline's surface is the only one).
constexpr double kDataProjectionSupport = 2.0;
/// A sample asks for refinement only when it is off f = 0 by more than this many noise sigmas, and
/// when none of its kRefineCreaseNeighbours nearest samples has a normal line more than acos
/// kRefineCreaseCos (45 degrees) from its own.
constexpr double kRefineNoiseSigmas = 3.0;
/// ... and when at least this many of those neighbours ask too.
constexpr int kRefineAgreeing = 3;
/// ... or when grad f is more than acos kRefineNormalCos from its normal (a part thinner than the
/// cells: its two sides' samples cannot both be matched).
constexpr double kRefineNormalCos = 0.9;
constexpr int kRefineCreaseNeighbours = 8;
constexpr double kRefineCreaseCos = 0.7;
/// A refined level fits with the finest uniform level's alpha and this many times its lambda
/// (doc/TUNING.md "refine_levels": 4 and 16 times the level's own weights were tried).
constexpr double kRefineTVFactor = 4.0;
/// cut_unsupported_handles (carveUnsupportedHandles), in cells of the uniform finest level: a
/// vertex with no sample within about this is unsupported; a voxel's side is read from samples
/// within this reach; it is outside by the samples above this mean distance to their tangent planes.
constexpr double kHandleUnsupportedCells = 1.0;
constexpr double kHandleReachCells = 2.0;
constexpr double kHandleMarginCells = 0.1;
constexpr double kHandleGrowCells = 0.5;
/// The automatic levels' coarsest level has at most this many cells (levelsFor).
constexpr int kAutoCoarsestCells = 32;
/// ... and, below 64 finest cells, at least this many (2 levels at 32 - 56 instead of 3).
constexpr int kAutoMinCoarsestCells = 16;


using Clock = std::chrono::steady_clock;

/// A fixed pseudo-random 64-bit value of \a i (splitmix64's finaliser): the subset of samples a
/// level fits is spread like the samples, whatever order the file has them in.
std::uint64_t
mixBits (std::uint64_t i)
{
  std::uint64_t z = i + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
using namespace detail; // tv_spline/basis.h, level.h, diagnostics.h


/** f at the corners of the coarsest box (in the padding, at least two cells from the data) is
  * clearly positive for outward normals (the whole box is solved there; measured 0.02 to 0.08 on
  * a sphere and a torus, and exactly the negative for the reversed normals). The finer levels'
  * far field is flattened towards 0 by the total variation and may change sign: not used. */
bool
coarsestIsNegativeOutside (const HierarchicalBSpline& hierarchy)
{
  const SplineLevel& spline = hierarchy.levels.front ();
  int negative = 0;
  for (int c = 0; c < 8; ++c)
  {
    Eigen::Vector3d x = spline.origin;
    for (int a = 0; a < 3; ++a)
      if ((c >> a) & 1)
        x[a] += spline.cells[a] * spline.h;
    negative += hierarchy.evaluate (x, nullptr, 0) < 0.0;
  }
  return negative > 4;
}

} // namespace

// ---- BSplineVolume --------------------------------------------------------------------------

double
BSplineVolume::evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient) const
{
  return evaluateTensor (origin.data (), h, cells.data (), [this] (int i, int j, int k) { return coef[index (i, j, k)]; },
                         x.data (), gradient ? gradient->data () : nullptr);
}

BSplineVolume
BSplineVolume::subdivided () const
{
  BSplineVolume fine;
  fine.origin = origin;
  fine.h = 0.5 * h;
  Mat1D r[3];
  for (int a = 0; a < 3; ++a)
  {
    fine.cells[a] = 2 * cells[a];
    r[a] = subdivisionRows (0, fine.size (a) - 1, 0, size (a) - 1);
  }
  Dims od;
  applyKron (r[0], r[1], r[2], coef, Dims {size (0), size (1), size (2)}, fine.coef, od);
  return fine;
}

// ---- solver ---------------------------------------------------------------------------------

Status
validate (const TVSplineParameters& p)
{
  if (p.resolution != 0 && (p.resolution < 8 || p.resolution > 1024))
    return Status::failure ("resolution must be 0 (automatic) or in [8, 1024]");
  if (p.levels < 0 || p.levels > 8)
    return Status::failure ("levels must be 0 (automatic) or in [1, 8]");
  if (Status s = validate (p.auto_resolution); !s.ok)
    return s;
  if (p.auto_resolution.max_resolution > 1024)
    return Status::failure ("the automatic resolution's maximum must be at most 1024");
  // (An automatic resolution below min_resolution, the sparse minimum, is raised to what given
  // levels need: solveTVSpline.)
  const int finest = p.resolution != 0 ? p.resolution : p.auto_resolution.min_resolution;
  if ((finest >> (levelsFor (p, finest) - 1)) < 4)
    return Status::failure ("the coarsest level needs at least 4 cells (fewer levels or a higher resolution)");
  if (!std::isfinite (p.alpha) || !(p.alpha_length > 0.0 && std::isfinite (p.alpha_length)))
    return Status::failure ("alpha must be finite (<= 0: automatic) and alpha length > 0");
  if (!std::isfinite (p.lambda) || !(p.lambda_ratio >= 0.0 && std::isfinite (p.lambda_ratio)))
    return Status::failure ("lambda must be finite (< 0: automatic) and lambda ratio >= 0");
  if (!(p.max_points_per_cell >= 0.0 && std::isfinite (p.max_points_per_cell)))
    return Status::failure ("max points per cell must be >= 0 (0: every sample)");
  if (!(p.mu_factor > 0.0 && std::isfinite (p.mu_factor)))
    return Status::failure ("mu factor must be > 0");
  if (p.iterations_coarse < 1 || p.iterations_fine < 0)
    return Status::failure ("iterations must be >= 1 (coarsest) and >= 0 (finer levels)");
  if (!(p.tolerance >= 0.0))
    return Status::failure ("tolerance must be >= 0");
  if (!(p.solver_tolerance > 0.0 && p.solver_tolerance < 1.0) || p.solver_max_iterations < 1)
    return Status::failure ("solver tolerance must be in (0, 1) and iterations >= 1");
  if (!(p.padding >= 0.0 && p.padding <= 1.0))
    return Status::failure ("padding must be in [0, 1]");
  if (p.sampling < 1 || p.sampling > 8)
    return Status::failure ("sampling must be in [1, 8]");
  if (p.refine_levels < 0 || p.refine_levels > 4)
    return Status::failure ("refine levels must be in [0, 4]");
  if (!(p.refine_distance > 0.0 && std::isfinite (p.refine_distance)) ||
      !(p.refine_min_fraction >= 0.0 && p.refine_min_fraction < 1.0))
    return Status::failure ("refine distance must be > 0 and the refine fraction in [0, 1)");
  if (p.active_margin > 64)
    return Status::failure ("active margin must be <= 64 cells (< 0: whole box)");
  if (p.projection_iterations < 0)
    return Status::failure ("projection iterations must be >= 0");
  if (p.data_projection < -1 || p.data_projection > 1 || !(p.data_projection_noise >= 0.0))
    return Status::failure ("data projection must be -1 (automatic), 0 or 1, its noise bound >= 0");
  if (!(p.support_distance > 0.0))
    return Status::failure ("support distance must be > 0");
  if (!(p.min_support_fraction >= 0.0 && p.min_support_fraction < 0.5))
    return Status::failure ("min support fraction must be in [0, 0.5)");
  return Status::success ();
}

namespace {

/** solveTVSpline at a given resolution (p.resolution > 0); \a spacing: nearestSpacing of the points (the caller has
  * it), \a estimate: estimateTVSplineBytes (a refinement level must fit beside it). */
Status
solveAtResolution (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                   const NeighborSearch& search, double spacing, double sigma, bool data_projection, double estimate,
                   const TVSplineParameters& p, TVSplineResult& result, const ProgressCallback& progress)
{
  openvdb::initialize ();
  result = TVSplineResult ();
  if (Status s = validate (p); !s.ok)
    return s;
  if (points.empty () || normals.size () != points.size ())
    return Status::failure ("TVSpline needs one oriented normal per point");
  for (const auto& n : normals)
    if (!n.allFinite () || std::abs (n.norm () - 1.0) > 1e-3)
      return Status::failure ("TVSpline needs unit normals (a normal is zero, non-finite or not normalised)");
  auto report = [&] (double fraction, const std::string& phase) {
    if (progress && !progress (std::clamp (fraction, 0.0, 1.0), phase))
    {
      result.cancelled = true;
      return false;
    }
    return true;
  };
  const auto t_solve = Clock::now ();

  // The coarsest box: the data's box plus padding (whole coarse cells, at least two).
  Eigen::Vector3d lo = points.front (), hi = lo;
  for (const auto& x : points)
  {
    lo = lo.cwiseMin (x);
    hi = hi.cwiseMax (x);
  }
  const int levels = levelsFor (p, p.resolution);
  const int coarse = p.resolution >> (levels - 1);
  HierarchicalBSpline hierarchy;
  hierarchy.levels.reserve (levels);
  {
    const double h = 1.0 / coarse;
    const int pad = std::max (2, static_cast<int> (std::ceil (p.padding / h - 1e-9)));
    std::array<int, 3> cells;
    Eigen::Vector3d origin;
    for (int a = 0; a < 3; ++a)
    {
      cells[a] = std::max (1, static_cast<int> (std::ceil ((hi[a] - lo[a]) / h - 1e-9))) + 2 * pad;
      origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * cells[a] * h;
    }
    SplineLevel& first = hierarchy.levels.emplace_back ();
    first.reset (origin, h, cells);
    first.storeAll ();
  }

  const std::vector<Eigen::Vector3d>* fit_normals = &normals;
  std::vector<Eigen::Vector3d> reversed;
  // A fixed pseudo-random subset of max_points_per_cell samples per surface cell of side h (false:
  // every sample; the subset would be under 64).
  auto levelSubset = [&] (double h, const std::vector<Eigen::Vector3d>& nrm, std::vector<Eigen::Vector3d>& sub_points,
                          std::vector<Eigen::Vector3d>& sub_normals) {
    sub_points.clear ();
    sub_normals.clear ();
    if (!(p.max_points_per_cell > 0.0 && spacing > 0.0))
      return false;
    const double keep = 4.0 * p.max_points_per_cell * (spacing / h) * (spacing / h);
    if (keep >= 1.0)
      return false;
    const auto threshold = static_cast<std::uint64_t> (keep * 18446744073709551615.0);
    for (std::size_t i = 0; i < points.size (); ++i)
      if (mixBits (i) < threshold)
      {
        sub_points.push_back (points[i]);
        sub_normals.push_back (nrm[i]);
      }
    return sub_points.size () >= 64;
  };
  // Components and unsupported ones of level l's zero set, sampled once per cell (counts only).
  auto diagnose = [&] (int l, const std::vector<Eigen::Vector3d>& fitted, TVSplineLevelStatistics& stats) {
    const double h = hierarchy.levels[l].h;
    IndexedMesh coarse_mesh;
    openvdb::FloatGrid::Ptr g = detail::sampleZeroSet (hierarchy, l, h, 3.0 * h);
    meshNarrowBand (*g, coarse_mesh);
    std::vector<int> label;
    std::vector<char> unsupported;
    stats.components = countUnsupported (coarse_mesh, fitted, p.support_distance * h, p.min_support_points,
                                         p.min_support_fraction, label, unsupported);
    stats.unsupported_components = std::count (unsupported.begin (), unsupported.end (), 1);
  };
  double done = 0.0, total = 0.0;
  for (int l = 0; l < levels; ++l)
    total += std::pow (8.0, l);
  for (int l = 0; l < levels; ++l)
  {
    if (l > 0)
    {
      // The finer level: stored and solved only near the data (active_margin), its coefficients
      // the exact subdivision of the level below; elsewhere f stays the coarser level's.
      const SplineLevel& below = hierarchy.levels.back ();
      SplineLevel fine;
      fine.reset (below.origin, 0.5 * below.h, {2 * below.cells[0], 2 * below.cells[1], 2 * below.cells[2]});
      if (p.active_margin < 0)
        fine.storeAll ();
      else
        detail::chooseActiveBlocks (below, fine, points, p.active_margin);
      if (!detail::subdivideInto (below, fine))
        return Status::failure ("internal error: a finer TVSpline level reaches coefficients its coarser level does not store");
      hierarchy.levels.push_back (std::move (fine));
    }
    SplineLevel& spline = hierarchy.levels.back ();
    const auto t_level = Clock::now ();
    TVSplineLevelStatistics stats;
    stats.resolution = coarse << l;
    stats.cells = spline.cells;
    const double weight = std::pow (8.0, l) / total;
    stats.alpha = p.alpha > 0.0 ? p.alpha : std::pow (p.alpha_length * std::max (spline.h, spacing), 2);
    stats.lambda = p.lambda >= 0.0 ? p.lambda : p.lambda_ratio * stats.alpha;
    // The samples this level fits: all, or a fixed subset of max_points_per_cell per surface cell.
    const std::vector<Eigen::Vector3d>* level_points = &points;
    const std::vector<Eigen::Vector3d>* level_normals = fit_normals;
    std::vector<Eigen::Vector3d> subset_points, subset_normals;
    if (levelSubset (spline.h, *fit_normals, subset_points, subset_normals))
    {
      level_points = &subset_points;
      level_normals = &subset_normals;
    }
    stats.points = level_points->size ();
    Level level (spline, *level_points, *level_normals, p, stats.alpha, stats.lambda);
    stats.active_fraction = level.activeFraction ();
    stats.stored_coefficients = spline.coef.size ();
    const int iterations = l == 0 ? p.iterations_coarse : p.iterations_fine;
    if (iterations > 0)
    {
      Status s = level.solve (spline.coef, iterations, stats, [&] (double f) {
        return report (0.9 * (done + weight * f), "fit " + std::to_string (stats.resolution));
      });
      if (!s.ok)
        return s;
    }
    done += weight;
    if (l == 0 && coarsestIsNegativeOutside (hierarchy))
    {
      // The normals point inward as a whole: -f is the fit to the reversed normals exactly (the
      // data terms are odd in f and n, |grad f| even), and the finer levels fit those.
      for (double& c : spline.coef)
        c = -c;
      reversed.resize (normals.size ());
      for (std::size_t i = 0; i < normals.size (); ++i)
        reversed[i] = -normals[i];
      fit_normals = &reversed;
      result.normals_inward = true;
    }
    stats.seconds = secondsSince (t_level);
    // Sheets at the coarser levels: the level's zero set sampled once per cell (cheap next to the
    // solve), components counted, nothing removed. The finest level gets the final mesh's counts.
    if (l + 1 < levels && p.level_diagnostics)
      diagnose (l, *level_points, stats);
    result.levels.push_back (stats);
  }

  // Local refinement: a finer level around the samples the finest one leaves off its f = 0.
  const double h_uniform = hierarchy.levels.back ().h;
  const double uniform_alpha = result.levels.back ().alpha, uniform_lambda = result.levels.back ().lambda;
  const std::size_t limit = memoryLimit (p.max_memory);
  for (int r = 0; r < p.refine_levels; ++r)
  {
    const int below_index = static_cast<int> (hierarchy.levels.size ()) - 1;
    const SplineLevel& below = hierarchy.levels.back ();
    // Off f = 0 by more than refine_distance cells and than the noise, and not on a crease (a
    // spline has none at any cell size: finer cells there only grow spikes; fandisk-clean).
    const double off = std::max (p.refine_distance * below.h, kRefineNoiseSigmas * sigma);
    std::vector<char> off_surface (points.size (), 0);
    detail::parallelFor (static_cast<long> (points.size ()), [&] (long i) {
      Eigen::Vector3d g;
      const double f = hierarchy.evaluate (points[i], &g);
      const double gn = g.norm ();
      off_surface[i] = !(std::abs (f) <= off * gn && g.dot ((*fit_normals)[i]) >= kRefineNormalCos * gn);
    }, 1024);
    std::vector<int> candidates;
    for (std::size_t i = 0; i < points.size (); ++i)
      if (off_surface[i])
        candidates.push_back (static_cast<int> (i));
    // The candidates' nearest samples, searched once for both rules below (-1: fewer found).
    const int k = kRefineCreaseNeighbours;
    std::vector<int> near (candidates.size () * k, -1);
    std::vector<char> asks (points.size (), 0);
    detail::parallelFor (static_cast<long> (candidates.size ()), [&] (long c) {
      const int i = candidates[c];
      thread_local std::vector<int> idx;
      thread_local std::vector<double> sqd;
      search.knn (points[i], k, idx, sqd);
      std::copy_n (idx.begin (), std::min<std::size_t> (idx.size (), k), near.begin () + c * k);
      for (int j : idx)
        if (std::abs ((*fit_normals)[j].dot ((*fit_normals)[i])) < kRefineCreaseCos)
          return; // (nearly opposite normals: the other side of a thin part, which does ask)
      asks[i] = 1;
    }, 256);
    // Kept when enough of its nearest samples ask too: detail the cells miss is a patch of the
    // surface, noise scatters single samples (bunny00-noise: 5 % asked, spread over 14 % of the
    // cells at 128, and its solve took 9 times the uniform levels').
    std::vector<char> kept (points.size (), 0);
    detail::parallelFor (static_cast<long> (candidates.size ()), [&] (long c) {
      const int i = candidates[c];
      if (!asks[i])
        return;
      int with = 0;
      for (int q = 0; q < k; ++q)
      {
        const int j = near[c * k + q];
        with += j >= 0 && j != i && asks[j];
      }
      kept[i] = with >= kRefineAgreeing;
    }, 256);
    std::vector<Eigen::Vector3d> asking;
    for (std::size_t i = 0; i < points.size (); ++i)
      if (kept[i])
        asking.push_back (points[i]);
    const double need = std::max<double> (p.refine_min_points, p.refine_min_fraction * points.size ());
    if (static_cast<double> (asking.size ()) < need)
      break;
    const auto t_level = Clock::now ();
    SplineLevel fine;
    fine.reset (below.origin, 0.5 * below.h, {2 * below.cells[0], 2 * below.cells[1], 2 * below.cells[2]});
    const std::size_t active_blocks = detail::chooseActiveBlocks (below, fine, asking, kRefineMargin);
    // What it adds (doc/ARCHITECTURE.md "Memory"): the level's stored coefficients and solver
    // vectors, the split Bregman variables of its cells, and the mesh at half the voxel on the
    // whole surface (3 times more surface voxels than before).
    const double cells_active = static_cast<double> (active_blocks) * SplineLevel::kBlock * SplineLevel::kBlock * SplineLevel::kBlock;
    const double surface_cells = 4.0 * static_cast<double> (points.size ()) * std::pow (spacing / below.h, 2.0);
    const double bytes = kRefineBytesPerCoefficient * static_cast<double> (fine.coef.size ()) +
                         kRefineBytesPerCell * cells_active +
                         kRefineBytesPerMeshCell * std::max (0.0, 4.0 - std::max (1.0, meshCellsPerSurfaceCell (p))) * surface_cells;
    if (limit > 0 && bytes + estimate > static_cast<double> (limit))
    {
      result.refinement_skipped_bytes = bytes;
      break;
    }
    if (!detail::subdivideInto (below, fine))
      return Status::failure ("internal error: a TVSpline refinement level reaches coefficients its coarser level does not store");
    if (p.level_diagnostics && r == 0)
      diagnose (below_index, points, result.levels.back ());
    hierarchy.levels.push_back (std::move (fine));
    SplineLevel& spline = hierarchy.levels.back ();
    TVSplineLevelStatistics stats;
    stats.refinement = true;
    stats.refine_samples = asking.size ();
    stats.resolution = result.levels.back ().resolution * 2;
    stats.cells = spline.cells;
    // The weights of the finest uniform level, the automatic total variation kRefineTVFactor
    // times its: a refined level's own (alpha and lambda shrinking with h) fitted noise and thin
    // parts with tiny handles between samples (dino-noise, dino-nonormals, triceratops-nonormals).
    // Weights the user fixed do not shrink with h, so they are kept as they are.
    stats.alpha = uniform_alpha;
    stats.lambda = p.lambda >= 0.0 ? p.lambda : kRefineTVFactor * uniform_lambda;
    // The level's samples in the cells it covers; the data terms weighted as in a fit of them all.
    std::vector<Eigen::Vector3d> subset_points, subset_normals, level_points, level_normals;
    const bool subset = levelSubset (spline.h, *fit_normals, subset_points, subset_normals);
    const std::vector<Eigen::Vector3d>& from_points = subset ? subset_points : points;
    const std::vector<Eigen::Vector3d>& from_normals = subset ? subset_normals : *fit_normals;
    for (std::size_t i = 0; i < from_points.size (); ++i)
    {
      int c[3];
      for (int a = 0; a < 3; ++a)
      {
        double t;
        c[a] = detail::locate (from_points[i][a], spline.origin[a], spline.h, spline.cells[a], t);
      }
      if (spline.coversCell (c[0], c[1], c[2]))
      {
        level_points.push_back (from_points[i]);
        level_normals.push_back (from_normals[i]);
      }
    }
    stats.points = level_points.size ();
    Level level (spline, level_points, level_normals, p, stats.alpha, stats.lambda,
                 static_cast<double> (from_points.size ()));
    stats.active_fraction = level.activeFraction ();
    stats.stored_coefficients = spline.coef.size ();
    if (p.iterations_fine > 0 && !level_points.empty ())
    {
      Status s = level.solve (spline.coef, p.iterations_fine, stats, [&] (double f) {
        return report (0.9, "refine " + std::to_string (stats.resolution) + " (" + std::to_string (static_cast<int> (100 * f)) + "%)");
      });
      if (!s.ok)
        return s;
    }
    stats.seconds = secondsSince (t_level);
    result.levels.push_back (stats);
  }
  const SplineLevel& spline = hierarchy.levels.back ();
  const int top = static_cast<int> (hierarchy.levels.size ()) - 1;
  result.solve_seconds = secondsSince (t_solve);

  if (!report (0.9, "mesh"))
    return Status::failure ("cancelled");
  const auto t_mesh = Clock::now ();
  // sampling voxels per cell of the uniform finest level; a refined level's cells get at least 2.
  const double voxel = p.sampling == 1 ? spline.h : std::min (h_uniform / p.sampling, 0.5 * spline.h);
  openvdb::FloatGrid::Ptr grid = detail::sampleZeroSet (hierarchy, top, voxel, 3.0 * voxel);
  meshNarrowBand (*grid, result.mesh);
  if (result.mesh.empty ())
    return Status::failure ("f has no zero level set inside the box");

  // Bubbles under two spline cells (of the uniform finest level) across are below what the spline
  // resolves (noise leaves a few next to the surface).
  // What is removed from the mesh is erased from the grid too (eraseComponentsFromGrid): the
  // field the class returns is the mesh's, and the handle carving below remeshes parts of it.
  IndexedMesh removed_parts;
  result.small_components = removeSmallComponents (result.mesh, 2.0 * h_uniform, &removed_parts);
  // Spurious sheets and outlier bubbles: components too few input points support.
  {
    std::vector<int> label;
    std::vector<char> unsupported;
    const std::size_t n = countUnsupported (result.mesh, points, p.support_distance * h_uniform, p.min_support_points,
                                            p.min_support_fraction, label, unsupported);
    result.unsupported_components = std::count (unsupported.begin (), unsupported.end (), 1);
    // A void the data supports, thinner on average than a cell, is a gap sealed at its rim (the
    // spline does not resolve whether it is open): filled, never left as a closed cavity
    // (LevelSetPDE's slot rule too: open or filled). Unsupported ones are sheets (above).
    std::vector<char> drop (n, 0);
    if (p.fill_thin_cavities)
    {
      const std::vector<char> thin = thinCavities (result.mesh, label, n, kThinCavityCells * h_uniform);
      for (std::size_t k = 0; k < n; ++k)
        if (thin[k] && !unsupported[k])
        {
          drop[k] = 1;
          ++result.thin_cavities;
        }
      if (result.thin_cavities == n) // voids only: an inside-out mesh, not cavities in a solid
      {
        std::fill (drop.begin (), drop.end (), 0);
        result.thin_cavities = 0;
      }
    }
    const bool remove_sheets = p.remove_unsupported && result.unsupported_components < n;
    if (remove_sheets)
      for (std::size_t k = 0; k < n; ++k)
        drop[k] = drop[k] || unsupported[k];
    if (remove_sheets || result.thin_cavities > 0)
      removeComponents (result.mesh, label, drop, &removed_parts);
    if (remove_sheets)
      result.removed_components = result.unsupported_components;
    TVSplineLevelStatistics& finest = result.levels.back ();
    finest.components = n - result.thin_cavities;
    finest.unsupported_components = result.unsupported_components;
    finest.removed_components = result.removed_components;
  }
  eraseComponentsFromGrid (*grid, removed_parts);
  removed_parts.clear ();
  // Handles through space the samples say is outside (a bridge across a narrow gap).
  std::vector<char> carved_vertex;
  if (p.cut_unsupported_handles)
  {
    HandleCarvingParameters hp;
    hp.unsupported_distance = kHandleUnsupportedCells * h_uniform;
    hp.reach = kHandleReachCells * h_uniform;
    hp.margin = kHandleMarginCells * h_uniform;
    hp.small_extent = 2.0 * h_uniform; // removeSmallComponents' extent above
    hp.grow_tolerance = kHandleGrowCells * h_uniform;
    HandleCarvingResult hc = carveUnsupportedHandles (*grid, result.mesh, points, *fit_normals, search, hp);
    result.handle_regions = hc.regions;
    result.carved_handle_regions = hc.carved_regions;
    result.handles_cut = hc.handles_removed;
    carved_vertex = std::move (hc.carved_vertex);
  }
  result.mesh_seconds = secondsSince (t_mesh);

  if (p.projection_iterations > 0)
  {
    if (!report (0.95, "project"))
      return Status::failure ("cancelled");
    const auto t_proj = Clock::now ();
    // Newton steps f / |grad f|^2 along grad f. The marching-cubes vertex is within a voxel of
    // f = 0; a longer path left the cell's polynomial: the original is kept.
    projectVertices (result.mesh.vertices, p.projection_iterations, voxel, ProjectionOvershoot::restore_at_end,
                     [&] (const std::vector<Eigen::Vector3d>& v, std::vector<char>& active, std::vector<Eigen::Vector3d>& step) {
                       detail::parallelFor (static_cast<long> (v.size ()), [&] (long i) {
                         if (!active[i])
                           return;
                         if (!carved_vertex.empty () && carved_vertex[i])
                         {
                           active[i] = 0; // on a carved region: placed by the samples, not by f = 0
                           return;
                         }
                         Eigen::Vector3d g;
                         const double f = hierarchy.evaluate (v[i], &g);
                         const double g2 = g.squaredNorm ();
                         if (!(g2 > 1e-12))
                           active[i] = 0;
                         else
                           step[i] = -((f / g2) * g);
                       });
                     });
    result.projection_seconds = secondsSince (t_proj);
  }
  if (data_projection)
  {
    const auto t_data = Clock::now ();
    std::vector<Eigen::Vector3d> reference (result.mesh.vertices.size ());
    detail::parallelFor (static_cast<long> (reference.size ()), [&] (long i) {
      hierarchy.evaluate (result.mesh.vertices[i], &reference[i]);
    });
    SampleProjectionParameters q;
    q.support = std::max (kDataProjectionSupport * spacing, voxel);
    q.limit = voxel;
    result.data_projected_vertices = projectOntoSamples (result.mesh.vertices, reference, points, normals, search, q);
    result.data_projection_seconds = secondsSince (t_data);
  }
  result.field = ImplicitField (grid, Frame {});
  result.spline = std::move (hierarchy);
  report (1.0, "done");
  return Status::success ();
}

} // namespace

Status
solveTVSpline (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
               const NeighborSearch& search, const TVSplineParameters& params, TVSplineResult& result,
               const ProgressCallback& progress)
{
  result = TVSplineResult ();
  if (Status s = validate (params); !s.ok)
    return s;
  if (points.empty () || normals.size () != points.size ())
    return Status::failure ("TVSpline needs one oriented normal per point");
  TVSplineParameters p = params;
  ResolutionChoice choice;
  if (p.resolution == 0)
  {
    const auto t_choice = Clock::now ();
    choice = chooseResolution (points, normals, search, p.auto_resolution);
    choice.seconds = secondsSince (t_choice);
    p.resolution = choice.resolution;
    // Given levels need a coarsest of at least 4 cells: the sparse minimum gives way to them.
    if (p.levels > 0)
      p.resolution = std::max (p.resolution, 4 << (p.levels - 1));
  }
  // The memory the fit will add, known before it starts (its arrays cover the whole box).
  Eigen::Vector3d lo = points.front (), hi = lo;
  for (const auto& x : points)
  {
    lo = lo.cwiseMin (x);
    hi = hi.cwiseMax (x);
  }
  const double spacing = choice.resolution > 0 ? choice.spacing : nearestSpacing (points, search);
  const double estimate = estimateTVSplineBytes (points.size (), spacing, hi - lo, p);
  const std::size_t limit = memoryLimit (p.max_memory);
  if (limit > 0 && estimate > static_cast<double> (limit))
  {
    int fit = 0;
    TVSplineParameters q = p;
    for (int r = (p.resolution - 1) / 8 * 8; r >= 8 && (r >> (levelsFor (p, r) - 1)) >= 4 && fit == 0; r -= 8)
    {
      q.resolution = r;
      if (estimateTVSplineBytes (points.size (), spacing, hi - lo, q) <= static_cast<double> (limit))
        fit = r;
    }
    q.resolution = fit;
    result.resolution_choice = choice;
    result.estimated_bytes = estimate;
    result.memory_limit = static_cast<double> (limit);
    return Status::failure (memoryRefusal (estimate, p.resolution, limit, p.max_memory > 0, fit,
                                           fit > 0 ? estimateTVSplineBytes (points.size (), spacing, hi - lo, q) : 0.0));
  }
  const double sigma = p.refine_levels > 0 ? (choice.resolution > 0 ? choice.sigma : estimateNoise (points, search).sigma) : 0.0;
  // The samples' own surface is followed only where they are not noisy (LevelSetPDE's MLS test).
  double noise_ratio = 0.0;
  if (p.data_projection < 0)
    noise_ratio = estimateNoise (points, search).ratio ();
  const bool data_projection = p.data_projection > 0 || (p.data_projection < 0 && noise_ratio <= p.data_projection_noise);
  const Status s = solveAtResolution (points, normals, search, spacing, sigma, data_projection, estimate, p, result, progress);
  result.noise_ratio = noise_ratio;
  result.resolution_choice = choice;
  result.resolution = p.resolution;
  result.estimated_bytes = estimate;
  result.memory_limit = static_cast<double> (limit);
  return s;
}

int
levelsFor (const TVSplineParameters& p, int resolution)
{
  if (p.levels > 0)
    return p.levels;
  int levels = 3;
  while ((resolution >> (levels - 1)) > kAutoCoarsestCells && levels < 8)
    ++levels;
  // A coarse finest level (a sparse input's 32 - 56) keeps its coarsest at 16 cells or more: at 8
  // the whole-box solve grows sheets far from the samples that the finer levels, near the data
  // only, cannot remove (the corpus' sparse anchor at 32: a blob 16 % of the diagonal away).
  while (levels > 1 && (resolution >> (levels - 1)) < kAutoMinCoarsestCells)
    --levels;
  return levels;
}

double
estimateTVSplineBytes (std::size_t points, double spacing, const Eigen::Vector3d& extent, const TVSplineParameters& p)
{
  // The coarsest level is stored on its whole box (the data's box plus padding in whole coarse
  // cells); the finer ones near the data only, which the surface cells account for.
  const int levels = levelsFor (p, p.resolution);
  const int coarse = std::max (1, p.resolution >> (levels - 1));
  const double h = 1.0 / coarse;
  const int pad = std::max (2, static_cast<int> (std::ceil (p.padding / h - 1e-9)));
  double coefficients = 1.0;
  for (int a = 0; a < 3; ++a)
  {
    const int cells = std::max (1, static_cast<int> (std::ceil (extent[a] / h - 1e-9))) + 2 * pad;
    coefficients *= cells + 3;
  }
  // Cells of the finest surface: a uniformly sampled surface has area 4 points spacing^2.
  const double cells = spacing * p.resolution;
  const double surface_cells = 4.0 * static_cast<double> (points) * cells * cells;
  return kTVSplineBaseBytes + kTVSplineBytesPerPoint * static_cast<double> (points) +
         kTVSplineBytesPerCoefficient * coefficients +
         (kTVSplineBytesPerSurfaceCell +
          kRefineBytesPerMeshCell * std::max (0.0, meshCellsPerSurfaceCell (p) - kMeshCellsUnderSolvePeak)) * surface_cells;
}

} // namespace numerics
} // namespace pcl_ext
