// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/geometry/resolution_choice.h>
#include <pcl_ext/grid/implicit_field.h>
#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/core/types.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief A tricubic uniform B-spline function on a box (unit frame).
  *
  * f(x) = sum_ijk c_ijk B_i(x) B_j(y) B_k(z). The box has cells[a] cells of side h along axis a,
  * starting at origin; cells[a] + 3 coefficients per axis (z fastest in coef). In cell i with local
  * t in [0, 1) the four non-zero basis functions are those of coefficients i .. i + 3
  * (doc/TV_SPLINE.md section 2).
  */
struct BSplineVolume
{
  Eigen::Vector3d origin = Eigen::Vector3d::Zero ();
  double h = 1.0;
  std::array<int, 3> cells {{1, 1, 1}};
  std::vector<double> coef;

  int size (int axis) const { return cells[axis] + 3; }
  std::size_t numCoefficients () const
  {
    return static_cast<std::size_t> (size (0)) * size (1) * size (2);
  }
  std::size_t index (int i, int j, int k) const
  {
    return (static_cast<std::size_t> (i) * size (1) + j) * size (2) + k;
  }
  /** \brief f(x), and its gradient if \a gradient is given. Points outside the box are evaluated
    * on the polynomial of the nearest cell. */
  double evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr) const;
  /** \brief The same function on cells twice as small (exact cubic B-spline refinement, applied
    * separably: c'_{2j-1} = (c_{j-1} + 6 c_j + c_{j+1}) / 8, c'_{2j} = (c_j + c_{j+1}) / 2). */
  BSplineVolume subdivided () const;
};

/** \brief One level of a hierarchical tricubic B-spline, stored only where the level was solved.
  *
  * The coefficient lattice (cells[a] + 3 per axis, as BSplineVolume) is kept in bricks of 8^3
  * coefficients, allocated where the level's active blocks (8^3 cells) reach; the block table says
  * which cells the level covers. An empty \a block_active means the whole box (the coarsest level,
  * or active_margin < 0). Tables are per brick and per block: 1/512 of the lattice. */
struct SplineLevel
{
  static constexpr int kBrick = 8; ///< coefficients per brick side
  static constexpr int kBlock = 4; ///< cells per block side
  Eigen::Vector3d origin = Eigen::Vector3d::Zero ();
  double h = 1.0;
  std::array<int, 3> cells {{1, 1, 1}};
  std::array<int, 3> bricks {{0, 0, 0}};  ///< bricks per axis of the coefficient lattice
  std::vector<std::int32_t> brick_slot;   ///< brick -> slot in coef (units of 512), -1: not stored
  std::vector<double> coef;               ///< 512 coefficients per stored brick, z fastest in a brick
  std::array<int, 3> blocks {{0, 0, 0}};  ///< blocks per axis of the cells
  std::vector<char> block_active;         ///< per block: the level covers it (empty: every block)

  int size (int axis) const { return cells[axis] + 3; }
  /** Position of coefficient (i, j, k) in coef; -1 when its brick is not stored. */
  std::int64_t index (int i, int j, int k) const
  {
    const std::int64_t b = (static_cast<std::int64_t> (i / kBrick) * bricks[1] + j / kBrick) * bricks[2] + k / kBrick;
    const std::int32_t slot = brick_slot[b];
    if (slot < 0)
      return -1;
    return static_cast<std::int64_t> (slot) * (kBrick * kBrick * kBrick) + ((i % kBrick) * kBrick + j % kBrick) * kBrick + k % kBrick;
  }
  std::size_t blockIndex (int bi, int bj, int bk) const
  {
    return (static_cast<std::size_t> (bi) * blocks[1] + bj) * blocks[2] + bk;
  }
  /** The level covers cell (i, j, k): its 64 coefficients are stored and are the final ones. */
  bool coversCell (int i, int j, int k) const
  {
    return block_active.empty () || block_active[blockIndex (i / kBlock, j / kBlock, k / kBlock)] != 0;
  }
  /** Empty level of \a cells cells of side \a h from \a origin (tables sized, nothing stored). */
  void reset (const Eigen::Vector3d& origin, double h, const std::array<int, 3>& cells);
  /** Store every brick (the whole box). */
  void storeAll ();
  /** Store the bricks that the coefficients lo .. hi (inclusive, per axis) reach. */
  void storeRange (const std::array<int, 3>& lo, const std::array<int, 3>& hi);
  std::size_t storedBricks () const { return coef.size () / (kBrick * kBrick * kBrick); }
};

/** \brief A tricubic B-spline refined level by level (the TVSpline fit's f).
  *
  * Level l + 1 has cells half the size of level l's and covers a subset of the cells level l
  * covers; where level l + 1 does not cover a cell, f is level l's there (the finer levels leave
  * the subdivided coefficients of the cells they do not cover unchanged, so this is the finest
  * level's function exactly, without storing it over the whole box). */
struct HierarchicalBSpline
{
  std::vector<SplineLevel> levels;
  /** The finest level that covers the cell of \a x (at most \a top; < 0: the finest). */
  int levelAt (const Eigen::Vector3d& x, int top = -1) const;
  /** f(x) and its gradient, on the finest level covering x (at most \a top; < 0: the finest).
    * Points outside the box are evaluated on the polynomial of the nearest cell. */
  double evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr, int top = -1) const;
  /** Coefficients stored over all levels. */
  std::size_t storedCoefficients () const;
};

/** Mean thickness (2 |volume| / area), in cells of the uniform finest level, under which a closed
  * cavity is filled (TVSplineParameters::fill_thin_cavities): a void thinner than the cell the
  * spline's zero set is fitted at is a gap it sealed, not one it resolves. Measured on the
  * unit tests' sphereWithVoid (a flat void of 0.7 / 1.0 / 1.5 cells reads 0.69 - 0.71 / 0.95 -
  * 1.00 / 1.38 - 1.43 at 32 and 48 cells); the sealed gap of the corpus reads 0.30. */
constexpr double kThinCavityCells = 1.0;

/** \brief Parameters of the TVSpline fit, in the unit frame (longest side of the data's bounding
  * box = 1). Defaults follow doc/TV_SPLINE.md section 6 where not measured otherwise. */
struct TVSplineParameters
{
  /** Spline cells along the longest side of the data's bounding box at the finest level, [8, 1024];
    * 0 (the default): chosen from the samples by chooseResolution with auto_resolution. */
  int resolution = 0;
  /** The rule of the automatic resolution: 0.21 spline cells per mean nearest-sample spacing (the
    * 64 the fixed default had on the corpus' 50 000-point inputs; a spline cell is two mesh
    * voxels), within [64, 512], and no finer for thin parts (the cap equals the density): finer
    * spline cells make TVSpline's topology worse, not better (the corpus with thin parts asking for
    * up to 0.35 cells per spacing: 59 of 96 correct, outliers 3 of 16, against 72 and 9 at 64;
    * bench/results/corpus_auto_b3bb1f2.md); an earlier solver lost the 4 000-point inputs' topology
    * below 64 (6 of 16 correct with 40 - 88 chosen per input, 8 at 64), today's gains at 32 (below).
    * And at most
    * 64 sqrt(N / 50 000) for N samples (count_reference): with the density alone, within [64, 512],
    * the compact corpus shapes got 72 - 104 and the corpus fell to 67 of 96 correct from 72 (dino
    * and triceratops grow a handle between close parts at 88 - 104;
    * bench/results/corpus_tvspline_density_512.md), so the 50 000-sample inputs keep the 64 they were validated at
    * (the bound rounded to the nearest multiple of 8: rounded down, the 36 corpus inputs a few
    * points short of 50 000 got 56, dino-clean with a handle; 85 of 96 correct against 84,
    * bench/results/corpus.md against corpus_94f7c00.md), and
    * denser scans get finer cells, which their finer levels, stored near the data only, afford:
    * 10^6 samples get about 280 (the corpus bunny at 288: Chamfer 0.008 ‰ against Screened
    * Poisson depth 10's 0.009 ‰, 0.059 ‰ at 64; bench/results/scaling.md). Below 50 000 samples
    * the minimum falls with that bound down to 32 (sparse_min_resolution): the corpus' 4 000-point
    * inputs at 64 grow handles between samples several cells apart (8 of 16 correct at ab65a5f),
    * at 48 8, at 40 10, at 32 12 (bench_all -corpus -variants sparse -methods
    * tvspline@32,tvspline@40,tvspline@48: bench/results/corpus_tvspline_sparse_32_48.md; 11 at 32
    * with the two levels of levelsFor, corpus_tvspline_sparse_2levels.md; doc/ARCHITECTURE.md
    * "Resolution"). */
  ResolutionRule auto_resolution {0.21, 0.21, 2.0, 64, 512, 8, 50000.0, 32};
  /** Levels of the hierarchy: the coarsest has resolution / 2^(levels-1) cells. Default 0:
    * automatic, levelsFor (resolution): the fewest levels, at least 3, whose coarsest level has at
    * most 32 cells (3 up to 128, then one more per doubling), so that the level solved on the
    * whole box stays small, and fewer (2 at 32 - 63 finest cells, 1 below) where 3 would leave the
    * coarsest fewer than 16 cells (a sparse
    * input's 32 - 56: at 8 cells the whole-box solve grew a blob 16 % of the diagonal away from the
    * corpus' sparse anchor, Chamfer 8.4 per mille against 1.2 with 2 levels; the sparse variant 11
    * of 16 correct with 2 levels, 12 with 3 but that blob); range [1, 8] when given; the coarsest
    * must keep at least 4 cells. */
  int levels = 0;
  /** Weight alpha of the normal term (1/N) sum |grad f(p_i) - n_i|^2; <= 0 automatic, per level:
    * (alpha_length * max(h, s))^2 with h the level's cell and s the mean distance between nearest
    * input points. Default -1. alpha sets the length sqrt(alpha) below which the fit prefers the
    * points to the normals, so it must grow with the cell and with the gaps between samples.
    * (A fixed small alpha breaks sparse samples into bubbles; doc/TUNING.md.) */
  double alpha = -1.0;
  /** alpha_length of the automatic alpha, in cells (or spacings). Default 2. */
  double alpha_length = 2.0;
  /** Weight lambda of the total variation (1/|Omega|) int |grad f|; < 0 automatic:
    * lambda_ratio * alpha. 0: plain least squares on points and normals, which grows spurious
    * sheets. Default -1. */
  double lambda = -1.0;
  /** lambda / alpha of the automatic lambda. Default 0.05. TV biases the surface inwards where it
    * curves, and too little leaves floating blobs on noisy input (doc/TUNING.md). */
  double lambda_ratio = 0.05;
  /** The finer levels solve only near the data: on blocks of 8^3 cells within active_margin cells
    * of a cell holding a point; the other coefficients keep the values subdivided from the level
    * below (the coarsest level solves on the whole box, so sheets far from the data are the coarse
    * level's to suppress). Default 3; < 0: every level on the whole box (doc/TUNING.md). */
  int active_margin = 3;
  /** A level fits at most this many samples per cell of its surface (about 4 N (s / h)^2 cells
    * for N samples a mean nearest distance s apart and cells of side h): above it, a fixed
    * pseudo-random subset of that density (every sample has the same chance). Coarse levels of
    * dense scans need far fewer samples than the finest (10^6 samples, 288 cells: the coarsest
    * level had 3 600 per surface cell), and the coarsest level's 30 iterations are the fit's
    * largest cost. Default 128 (the 50 000-sample corpus inputs have at most about 90 per cell
    * at their coarsest level, so their fits are unchanged); 0: every sample at every level. */
  double max_points_per_cell = 128.0;
  /** Local refinement, after the uniform levels (resolution): up to refine_levels more levels,
    * each with cells half the size of the one below, stored and solved only around the samples
    * that ask for it, within 3 cells of them. A sample asks when the level below leaves it
    * farther than max(refine_distance cells, 3 noise sigmas) from f = 0 (|f| / |grad f|) or with
    * grad f more than 25 degrees from its normal, when no normal line among its 8 nearest samples
    * is more than 45 degrees from its own (not on a crease: a spline has none at any cell size,
    * finer cells there grow spikes; fandisk-clean), and when at least 3 of those 8 ask too (noise
    * scatters single samples). The level fits the samples of its cells, weighted as in a fit of
    * all of them (its data terms divided by the level's whole sample count), with the finest
    * uniform level's alpha and 4 times its automatic lambda (its own, shrunk with h, fitted noise
    * and thin parts with tiny handles between samples; a fixed lambda is kept). f stays one C2
    * spline (the refined level's coefficients that reach uncovered cells keep their subdivided
    * values) and the mesh samples it at the finest voxel on one grid, so no crack opens at a
    * refinement boundary. A level is built only when at least max(refine_min_points,
    * refine_min_fraction x N) samples ask, and skipped (with a warning) when its memory, known once
    * its blocks are, exceeds the limit. Defaults 1, 0.1, 16, 0.001: on the corpus it refined 24
    * of 96 inputs and made 2 of them correct, none wrong, 81 of 96 against 79 with 0 (uniform
    * levels only; doc/TUNING.md "refine_levels"). */
  int refine_levels = 1;
  double refine_distance = 0.1;
  std::size_t refine_min_points = 16;
  double refine_min_fraction = 0.001;
  /** Split Bregman penalty mu, in multiples of lambda. Default 10. */
  double mu_factor = 10.0;
  /** Split Bregman iterations at the coarsest level / at each finer level. Default 30 / 5. The
    * finer levels start from the subdivided coarse fit, and more TV iterations there mostly add
    * its bias (doc/TUNING.md). */
  int iterations_coarse = 30;
  int iterations_fine = 5;
  /** Stop a level when the relative change of the coefficients is below this. Default 1e-4. */
  double tolerance = 1e-4;
  /** PCG of the c-step: relative residual and iteration cap. Defaults 1e-3, 200 (split Bregman
    * corrects inexact c-steps: 1e-4 gives the same Chamfer on the clean bunny in 2.5x the time). */
  double solver_tolerance = 1e-3;
  int solver_max_iterations = 200;
  /** Padding of the spline box around the data, in unit-frame lengths; at least 2 coarsest cells
    * are used. Default 0.1. */
  double padding = 0.1;
  /** Mesh sampling: voxels per spline cell of the finest uniform level (a refined level's cells
    * get at least 2, except with 1: one voxel per finest cell). Default 3, range [1, 8]. */
  int sampling = 3;
  /** Newton iterations moving the mesh vertices onto f = 0. Default 2, >= 0. */
  int projection_iterations = 2;
  /** Then move the vertices onto the samples' own surface (projectOntoSamples: the algebraic
    * point set surface of the 8 nearest samples and their normals), at most one mesh voxel,
    * where a sample lies within two spacings: the spline's cells and its total variation round
    * what the samples show. -1 (default): when the samples are not noisy (noise sigma / spacing
    * at most data_projection_noise: noisy samples would be followed, the spline averages them);
    * 0 never; 1 always. */
  int data_projection = -1;
  double data_projection_noise = 0.15;
  /** Support of a mesh component: the input points within this distance of the mesh (in finest
    * spline cells) whose nearest vertex is on it. Default 2. */
  double support_distance = 2.0;
  /** A component with fewer supporting points than max(min_support_points, min_support_fraction
    * x #points) is unsupported: a spurious sheet far from the data, or a bubble grown on a few
    * outliers next to the surface. Defaults 10 and 0.002 (the outlier rule's cluster size). */
  std::size_t min_support_points = 10;
  double min_support_fraction = 0.002;
  /** Remove the unsupported components from the mesh. Default true. */
  bool remove_unsupported = true;
  /** Fill the closed cavities whose mean thickness (removeThinCavities: 2 |volume| / area) is
    * under kThinCavityCells cells of the uniform finest level (TVSplineResult::thin_cavities):
    * between walls that close the spline cannot tell an open gap from a closed void, and seals
    * the rim of a gap (the corpus' sparse homer: the gap between chin and chest closed into a void
    * 0.3 cells thick, 3.4 long, 43 of its 4 000 samples nearest to it). Scans see surfaces from
    * outside; false keeps such voids (volume data with real thin cavities). Default true. */
  bool fill_thin_cavities = true;
  /** Cut the handles the fit grew through space the samples say is outside (carveUnsupportedHandles:
    * a bridge between two walls a gap under a cell wide separates, whose surface no sample
    * within kHandleUnsupportedCells cells supports; its voxels are set outside where the mean signed
    * distance to their 8 nearest samples' tangent planes is above kHandleMarginCells cells, kept only
    * where that raises the mesh's chi without splitting a component). Default true. */
  bool cut_unsupported_handles = true;
  /** Count components and unsupported ones at the coarser levels too (per-level statistics).
    * Default true. */
  bool level_diagnostics = true;
  /** Drop outliers before the fit (pcl_ext::detail::findOutliers: points in clusters of fewer
    * than max(10, 0.2 %) points when linked at 3 median 8-NN distances), so that strays neither
    * decide the bounding box nor grow blobs. Default true. */
  bool remove_outliers = true;
  /** Memory the run may add, in bytes: above it (estimateTVSplineBytes) the fit is refused before
    * it starts, with the estimate and the resolution that would fit. Default 0: what the system
    * has available (availableMemoryBytes). */
  std::size_t max_memory = 0;
};

/** \brief The levels a fit at \a resolution uses: \a p.levels, or the automatic rule when it is 0. */
int levelsFor (const TVSplineParameters& p, int resolution);

/** \brief The memory a TVSpline fit adds to its process, in bytes, for \a points samples a mean
  * nearest distance \a spacing apart whose bounding box (unit frame) has sides \a extent, at
  * \a p.resolution (> 0): per sample, per coefficient of the coarsest level (the only one stored
  * on the whole box) and per cell of the finest surface, about 4 points (spacing resolution)^2
  * (the finer levels are stored and solved near the data only: their bricks, the split Bregman
  * variables, the sampled zero set, the mesh). Constants measured (doc/ARCHITECTURE.md, "Memory"). */
double estimateTVSplineBytes (std::size_t points, double spacing, const Eigen::Vector3d& extent,
                              const TVSplineParameters& p);

/** \brief What one level of the hierarchy did. */
struct TVSplineLevelStatistics
{
  int resolution = 0;                 ///< cells along the longest side of the data's box
  double alpha = 0.0, lambda = 0.0;   ///< the weights used at this level
  std::array<int, 3> cells {{0, 0, 0}}; ///< cells of the spline box per axis (with padding)
  double active_fraction = 1.0;       ///< fraction of the box's cells solved on (1: whole box)
  std::size_t stored_coefficients = 0; ///< coefficients the level stores (bricks of 8^3 near the data)
  std::size_t points = 0;            ///< samples the level fitted (max_points_per_cell)
  int iterations = 0;                 ///< split Bregman iterations taken
  int solver_iterations = 0;          ///< PCG iterations summed over them
  double max_solver_residual = 0.0;   ///< worst final relative residual of the c-steps
  double last_change = 0.0;           ///< relative change of c at the last iteration
  bool converged = false;             ///< stopped by the tolerance (false: iteration limit)
  std::vector<double> energy;         ///< E(c) after each iteration (data + normal + lambda TV)
  /** Components of this level's zero set and how many of them are unsupported (no input point
    * within support_distance cells). Coarser levels: the level's f meshed once per cell for the
    * count only (with level_diagnostics); the finest level: the final mesh, after the removal of
    * sub-resolution bubbles and the filling of thin cavities, before that of the unsupported
    * components. */
  std::size_t components = 0, unsupported_components = 0;
  std::size_t removed_components = 0; ///< unsupported components removed (finest level only)
  /** A local refinement level (refine_levels): the samples that asked for it (farther than
    * refine_distance cells of the level below from its f = 0). */
  bool refinement = false;
  std::size_t refine_samples = 0;
  double seconds = 0.0;
};

/** \brief Output of solveTVSpline. */

struct TVSplineResult
{
  int resolution = 0;                 ///< finest spline cells used (the parameter or the automatic choice)
  /** The automatic choice (resolution 0 in the parameters; .resolution 0 when it was given). */
  ResolutionChoice resolution_choice;
  /** estimateTVSplineBytes at the resolution used, and the limit it was checked against (0: none). */
  double estimated_bytes = 0.0, memory_limit = 0.0;
  HierarchicalBSpline spline;         ///< the final f (unit frame), stored near the data
  ImplicitField field;                ///< f sampled on the narrow band of the mesh grid (unit frame)
  IndexedMesh mesh;                   ///< f = 0, unit frame, outward
  std::vector<TVSplineLevelStatistics> levels;
  std::size_t unsupported_components = 0; ///< components with no input point near them (sheets)
  std::size_t removed_components = 0;     ///< of those, removed from the mesh
  std::size_t small_components = 0;       ///< bubbles under two finest cells across, removed
  /** Cavities (closed components around a void) thinner on average than kThinCavityCells cells
    * of the uniform finest level and supported by the data (the unsupported ones are sheets),
    * filled (fill_thin_cavities): a gap the spline sealed at its rim, not a void it resolves. The
    * PCL class warns. */
  std::size_t thin_cavities = 0;
  /** cut_unsupported_handles: the regions inside f and outside by the samples next to unsupported
    * surface, how many were carved out, and the handles that removed (chi rose by twice that). */
  std::size_t handle_regions = 0, carved_handle_regions = 0;
  long handles_cut = 0;
  /** Of the pairs (point, one of its 8 nearest neighbours) with nearly parallel normal lines
    * (|cos| > 0.7), the fraction whose normals point opposite ways: ~0 for consistently oriented
    * normals (thin parts aside), ~0.5 for randomly flipped ones (orientationDisagreement).
    * Set by pcl::TVSpline, which checks the normals before the solve (solveTVSpline trusts their
    * orientation up to a global flip): above kOrientationDisagreementWarning it warns, above
    * kOrientationDisagreementUnoriented it refuses them (the fit would be garbage). */
  double orientation_disagreement = 0.0;
  /** The normals pointed inward as a whole (consistent, but f came out negative at the corners
    * of the box, outside). f was negated, which is the fit to the reversed normals exactly (the
    * problem is odd in the normals), so mesh and field are the outward ones. */
  bool normals_inward = false;
  double solve_seconds = 0.0, mesh_seconds = 0.0, projection_seconds = 0.0;
  /** The vertices moved onto the samples' surface (TVSplineParameters::data_projection), the
    * noise ratio that decided it (sigma / spacing; 0 when not estimated) and its time. */
  std::size_t data_projected_vertices = 0;
  double noise_ratio = 0.0, data_projection_seconds = 0.0;
  std::size_t outliers_removed = 0;   ///< input points dropped as outliers (remove_outliers)
  /** Share of the (prepared) input points within kCoverageVoxels voxels of a mesh vertex (set by
    * the PCL class; under kIncompleteCoverage it warns that part of the data is off the surface). */
  double sample_coverage = 0.0;
  /** A refinement level that asked for more than the memory limit and was not built: its
    * estimate in bytes (0: none skipped). The result is the coarser levels' f. */
  double refinement_skipped_bytes = 0.0;
  bool cancelled = false;
};

/** \brief Fit f to points with oriented unit normals (unit frame) and mesh f = 0.
  *
  * Minimises E(c) = (1/N) sum f(p_i)^2 + (alpha/N) sum |grad f(p_i) - n_i|^2
  * + (lambda/|Omega|) int |grad f| (TV by 2x2x2 Gauss points per cell) by split Bregman; the c-step
  * (2H + mu sum_q w_q G_q^T G_q) c = rhs is solved by Jacobi-preconditioned CG, warm-started, with
  * the operator applied matrix-free: the data part point by point (64 coefficients each), the TV
  * part as a sum of Kronecker products of 1-D banded matrices. Coarse to fine by exact subdivision.
  * \note Based on "Implicit surface reconstruction with total variation regularization", CAGD
  *       52-53 (2017) 135-153; see doc/TV_SPLINE.md. */
Status solveTVSpline (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                      const NeighborSearch& search, const TVSplineParameters& params,
                      TVSplineResult& result, const ProgressCallback& progress = {});

/** \brief Check \a params (returns the first problem found). */
Status validate (const TVSplineParameters& params);

} // namespace numerics
} // namespace pcl_ext
