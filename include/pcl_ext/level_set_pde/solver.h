// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/geometry/resolution_choice.h>
#include <pcl_ext/grid/implicit_field.h>
#include <pcl_ext/level_set_pde/rbf_distance.h>
#include <pcl_ext/core/types.h>

#include <functional>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Every parameter of LevelSetPDE, with its default (the single place defaults live).
  * Lengths in "voxels" are multiples of the voxel size h of the level concerned. */
struct LevelSetPDEParameters
{
  /** Cells along the longest side of the bounding box at the finest level, [16, 1024]; 0 (the
    * default): chosen from the samples by chooseResolution with auto_resolution (their spacing and
    * the thinnest parts and gaps they show; doc/ARCHITECTURE.md, "Resolution"). */
  int resolution = 0;
  /** The rule of the automatic resolution: 0.85 cells per mean nearest-sample spacing (the 256 the
    * fixed default had on the corpus' 50 000-point inputs), at most 1.0 where a thin part or gap
    * asks for more (with 1.3 the corpus took 2.31 times Screened Poisson's time against 1.28 at a
    * fixed 256, for 72 correct against 70: bench/results/corpus_auto_b3bb1f2.md), the thinnest
    * part or gap 6 cells across (two spheres fuse across a gap up to 3.9 cells wide and stay apart
    * at 4.1; a gap that narrows to a point reads 1.2 - 1.4 times its width), within [32, 640]
    * (640: 10^6 samples of the corpus elephant and hand more accurate than Screened Poisson depth
    * 10 in less time and memory, bench/results/n1m_levelset_640.md; at 512 they were not).
    * Its max_resolution is the upper bound a user sets (setMaxResolution, -max_resolution). */
  ResolutionRule auto_resolution {0.85, 1.0, 6.0, 32, 640, 8};
  /** Number of coarse-to-fine levels (resolution * level_ratio^(levels-1) at the coarsest). Default 2, [1, 6].
    * (Our choice: a start at n/8 loses thin parts and closes handles; doc/TUNING.md.) */
  int levels = 2;
  /** Resolution of a level over that of the next finer one. Default 0.625 (160 -> 256), range
    * [0.25, 0.9]. (0.5 fused two parts of the elephant; doc/TUNING.md.) */
  double level_ratio = 0.625;
  /** Coarse levels below this resolution are skipped: thin parts must survive the tagging and the
    * first flow. Default 32, range [8, 256]. */
  int min_coarse_resolution = 32;
  /** epsilon of |grad u|_eps = sqrt(eps^2 + |grad u|^2) (dimensionless, |grad u| ~ 1). Default 0.05. */
  double epsilon = 0.05;
  /** Time step in voxels (tau = time_step * h). Default 1.0, range (0, 10]. */
  double time_step = 1.0;
  /** Maximum flow steps at the coarsest level (it starts tag_threshold voxels from the data).
    * Default 8. */
  int max_steps_coarse = 8;
  /** Maximum flow steps of the level the winding number initialised (the finest, alone, with
    * winding_finest; else the coarsest, finer levels following). Default 4: that surface already
    * lies within tag_threshold of the data everywhere (no closing to travel back from). (Chosen
    * on the corpus against 2 steps; doc/TUNING.md.) */
  int max_steps_coarse_winding = 4;
  /** Maximum flow steps at every finer level. Default 4 (a finer level starts from the upsampled
    * coarser surface, within a coarse voxel of the data; the projection does the last fraction). */
  int max_steps_fine = 4;
  /** Stop a level when the zero level set moves less than this per step (RMS, voxels). Default
    * 0.02. (Our choice: the paper's ||u^n - u^{n-1}|| / ||u^{n-1}|| over the band is dominated by
    * the level sets compressing around the data, which re-distancing resets: it never settles.) */
  double tolerance = 0.02;
  /** Relative residual of the inner PCG solve. Default 1e-4, range [1e-6, 1e-1] (float vectors). */
  double solver_tolerance = 1e-4;
  /** Maximum PCG iterations per step. Default 200. */
  int solver_max_iterations = 200;
  /** Narrow-band half width in voxels at the coarsest level when it starts from the winding
    * number (unknowns: |u| < band_width h). Default 2, range [2, 8]: that start lies within a few
    * voxels of where the flow ends, and the narrower band lands nearer the data, in less time
    * (doc/TUNING.md "band_width"; 3 before). Input the PCL class smoothed for noise uses
    * smoothed_band_width instead; the tagging (closing) start, closing_band_width. */
  double band_width = 2.0;
  /** band_width for input smoothed because it is noisy (see smoothing). Default 3, range [2, 8]:
    * there the narrower band kept two spurious handles of a start (doc/TUNING.md). Applied by
    * the PCL class, which does the smoothing. */
  double smoothed_band_width = 3.0;
  /** The coarsest band with the tagging (closing) start, at least; closing_band_factor widens it
    * with the closing radius. Default 3, range [2, 8]: that start lies up to R voxels out and the
    * flow travels (with 2, 150 samples of a sphere lost the surface and a torus without normals
    * ended off the data). */
  double closing_band_width = 3.0;
  /** Narrow-band half width at the finer levels, voxels. Default 2, range [2, 8]. (Narrower than
    * the coarsest: faster and more accurate where the surface no longer travels; doc/TUNING.md.) */
  double fine_band_width = 2.0;
  /** The coarsest band is at least this times the closing radius R wide (capped at 8 voxels).
    * Default 1/3. (A large closing leaves the surface far to travel; doc/TUNING.md.) */
  double closing_band_factor = 1.0 / 3.0;
  /** Re-distance the band every this many steps. Default 4. (By OpenVDB's LevelSetTracker, or by
    * levelSetRebuild where the coarsest band was widened for a large closing; doc/TUNING.md.) */
  int redistance_interval = 4;
  /** Cap d_max of the edge weight g = clamp(d, g_min, d_max), in voxels of the level: beyond it the
    * flow is pure minimal-surface flow, so holes get a smooth patch. Default 8, range [1, 20].
    * (A low cap leaves webs across concavities; doc/TUNING.md.) */
  double max_hole_fill = 8.0;
  /** Floor g_min of the weight in voxels. Default 1e-3. */
  double min_weight = 1e-3;
  /** Flood threshold c of the tagging initialisation, in coarsest voxels. Default 1.0 (a 6-connected flood cannot cross a surface for c >= 0.5; smaller c lets narrower gaps - the elephant's handles at 128 - stay open). */
  double tag_threshold = 1.0;
  /** Closing radius R before the flood, in coarsest voxels; < 0 picks the smallest R that leaves
    * an interior with real volume (automatic). Default -1. */
  int fixed_closing_radius = -1;
  /** Largest R tried by the automatic choice (coarsest voxels). Default 16 (1/10 of the box at 160). */
  int max_closing_radius = 16;
  /** With oriented normals (given, or MLS normals oriented by the given ones), the initial
    * inside/outside comes from the generalised winding number of the samples (Barill et al.
    * 2018) instead of the closing search: interior = the voxels within tag_threshold of a sample
    * and those where |w| >= 1/2, on a sparse octree that splits cells only near the samples and
    * where w is undecided (no dense box), so holes and gaps between sparse samples do not let the
    * outside in. Used when at least this share of the volume away from the data has |w| < 1/4 or
    * > 3/4 (consistent normals) and the interior has real volume. Default 0.9; > 1 turns it off. */
  double winding_decisive = 0.9;
  /** Where the winding number decides the inside: true, on the finest level's voxels, and that
    * level alone runs (max_steps_coarse_winding steps; handles and gaps down to a few finest
    * voxels keep their topology), and if the flow split the surface (more components than the
    * initial surface) the coarse start below is run too and the result with fewer components kept (coarse_retry in
    * the result); false, on the coarsest level's, then every level. Default true. */
  bool winding_finest = true;
  /** On the level the winding number started (its start holds the thin parts and handles near
    * the data), the flow may erode the inside only through simple points: a voxel leaves the
    * inside only where that changes no component, cavity or tunnel count (Bertrand and Malandain
    * 1994) with either pairing of 6- and 26-connectivity, so the flow cannot split a thin part,
    * punch a hole in a thin wall or cut a bridge of the start, while it still grows the inside
    * freely (fills the start's tunnels, merges its parts). Not on the closing start, which lies
    * far from the data. Default false: always on, it also keeps the spurious bridges a start has
    * (a sphere with a fin 1 - 1.2 voxels thick at 48 cells: a handle; doc/TUNING.md). */
  bool simple_erosion = false;
  /** On the level the winding number started, the flow may grow the inside only where the new
    * voxel touches one part of it (joinsOnePart: its inside neighbours one component with either
    * connectivity): it still closes the start's tunnels (its spurious handles, most of which go
    * that way) and fills, but does not fuse two surfaces a gap thinner than a voxel apart (the
    * sparse homer's chin and chest: a handle; two parts: a merge). A refused voxel stays outside,
    * at most kKeptInsideVoxels from the surface. Default true (doc/TUNING.md "grow_without_joining"). */
  bool grow_without_joining = true;
  /** When the free flow from the winding number split the surface (more components than its
    * start) or, with no more components, left it more handles than its start had (sum of genera,
    * components - chi / 2), run that level again with simple_erosion and keep the result if it
    * has fewer components, or as many and fewer handles (before the coarse retry below;
    * simple_retry in the result). Default true: the thin drum wall of the corpus' rotor, the holes
    * punched in the coupling's thin walls (doc/TUNING.md). */
  bool simple_erosion_retry = true;
  /** With simple_erosion_retry, also when the free flow from the winding number cut handles its
    * start had (fewer handles, no more components) and its surface passes by fewer of the samples
    * (numerics::sampleCoverage within kCoverageVoxels finest voxels) than 1 - kLostDataGain: run
    * that level again with simple_erosion and keep it if it passes by at least kLostDataGain more
    * of them with no more components. Cutting a start's spurious bridge loses no data; cutting a
    * handle the samples show leaves the samples along it off the surface (the corpus' sparse
    * elephant: 99.3 % free, 100 % through simple points, which keeps its 3 handles). Only on
    * exact data: the PCL class sets it false on input it smoothed because it is noisy, where the
    * bridges a start grows through the noise lie near noisy samples and cover more of them (the
    * corpus' noisy dinosaur: 98.2 % free and right, 100.0 % through simple points with 36 spurious
    * handles). Default true (doc/TUNING.md "simple_erosion_on_lost_data"). */
  bool simple_erosion_on_lost_data = true;
  /** When the free flow from the winding number changed its start's handles (more or fewer, no
    * more components), run that level again with simple_erosion and put back into the free flow's
    * result the holes it punched through thin walls: the clusters of voxels the simple run kept
    * inside and the free flow eroded whose adding back closes tunnels (the cubical complex's Euler
    * characteristic rises) and that lie on average within kPunchedWallVoxels of the data (a wall the samples
    * show on both faces; a membrane across an opening lies away from them). The free flow's cuts
    * of the start's spurious bridges stay (adding a bridge back opens a tunnel). Kept when the
    * result has no more components and fewer handles than the free flow's (and, after a flow that
    * added handles, no more than the simple run's); restored_walls in the result. Default true
    * (doc/TUNING.md "restore_punched_walls"). */
  bool restore_punched_walls = true;
  /** Put back what the winding-number level's later steps eroded from a thin lip or rim (from
    * its edge: no topology changes, so no retry restores it) where samples are left off the
    * surface: the clusters of voxels inside that level's surface after 2 steps and outside the
    * final one that touch its inside, whose adding back changes no topology and that hold at
    * least 4 samples the final surface leaves half a voxel or more outside, set half a voxel
    * inside; the mesh rebuilt and kept when it has no more components and no more handles (else
    * the grid is put back; restored_lost_samples in the result). Default true (doc/TUNING.md "restore_lost_samples"). */
  bool restore_lost_samples = true;
  /** With an automatic resolution: when the normals' winding number is decisive but encloses no
    * volume beyond the 3 voxels next to the samples that their tangent planes decide (parts
    * thinner than about 6 cells, not an open scan or scrambled normals) it is computed again on
    * finer grids (each about a tenth finer, at most four) up to this many times the chosen resolution
    * (and the rule's max_resolution and the memory limit), and the run goes on the first grid
    * where it encloses (raised_resolution in the result; the PCL class warns) instead of from the
    * tagging start, which loses such parts. <= 1: never. Default 1.5 (doc/TUNING.md
    * "max_thin_raise"). */
  double max_thin_raise = 1.5;
  /** Compensate the curvature of the data (-g kappa_F |grad u|): keeps thin parts. Default true. */
  bool curvature_compensation = true;
  /** Keep the compensation on input that was smoothed because it is noisy (see smoothing).
    * Default false: there the patches' curvature follows the noise the smoothing left
    * (doc/TUNING.md). Applied by the PCL class, which does the smoothing. */
  bool compensate_smoothed_input = false;
  /** Tikhonov regularisation of the local RBF systems (relative to their diagonal) on input
    * smoothed because it is noisy: the patches approximate instead of interpolating. Default 10,
    * >= 0. (Clean input keeps interpolating; doc/TUNING.md.) Applied by the PCL class. */
  double smoothed_regularization = 10.0;
  /** Newton-project the final vertices onto the RBF zero set. Default true. */
  bool project_vertices = true;
  /** Newton iterations of the projection. Default 2 (3 gives the same Chamfer on the benchmark
    * inputs, to 0.002 per mille, for 4 % more time). */
  int projection_iterations = 2;
  /** Farthest a vertex may move in the projection, in finest voxels. Default 1.5. */
  double max_projection = 1.5;
  /** After that projection (and only with project_vertices), move the vertices onto the samples'
    * algebraic point set surface (projectOntoSamples: 8 neighbours), at most one finest voxel,
    * where a sample lies within two spacings. -1 (default): on when the input has normals and
    * the PCL class did not smooth it for noise (with PCA normals, or on the MLS points, the RBF's
    * zero set was closer on the corpus: doc/TUNING.md); 0 never; 1 always. The numerics treat -1
    * as on. */
  int data_projection = -1;
  /** Fair the surface where it has no data (holes, gaps of sparse samples): the vertices farther
    * than fairing_distance from every input point are placed by bi-harmonic fairing
    * (fairVertices) with the rest fixed, so the patches continue the surface's tangent plane
    * instead of spanning the hole as the flow's minimal surface. Default true (doc/TUNING.md). */
  bool fair_unsupported = true;
  /** Distance from the data beyond which a vertex is faired, in multiples of max(finest voxel,
    * mean distance between nearest input points). Default 2 (doc/TUNING.md). */
  double fairing_distance = 2.0;
  /** Smoothing of noisy input before the RBF by PCL's MovingLeastSquares (in the PCL glue):
    * -1 automatic (when estimateNoise's sigma / spacing exceeds noise_ratio), 0 off, 1 always.
    * Default -1. */
  int smoothing = -1;
  /** sigma / spacing above which the automatic smoothing starts. Default 0.15 (smooth clean
    * samples measure a few hundredths). */
  double noise_ratio = 0.15;
  /** MLS search radius in multiples of max(spacing, 3 sigma). Default 2.5. (Below 2 the fit
    * follows the noise; doc/TUNING.md.) */
  double smoothing_radius = 2.5;
  /** With the automatic smoothing (smoothing -1): when the smoothed input's surface passes within
    * kCoverageVoxels voxels of fewer than kIncompleteCoverage of the points, the unsmoothed input
    * is run too and its result kept when it passes by at least kIncompleteCoverage of them
    * (unsmoothed_retry in the result). Default true (doc/TUNING.md "unsmoothed_on_lost_data"). */
  bool unsmoothed_on_lost_data = true;
  /** Without usable oriented normals (none given, or given ones of random signs, or
    * setUseNormals (false)), estimate PCA normals and orient them by a coarse field
    * (pcl_ext::estimateOrientedNormals, its defaults: a LevelSetPDE at 128 cells without normals,
    * this option off there), so that the start is the winding number's and not the tagging and
    * closing's (normals_estimated in the result). Default true (doc/TUNING.md
    * "orient_missing_normals"). */
  bool orient_missing_normals = true;
  /** When the normals' winding number was refused as not decisive and the tagging start lost the
    * surface (an open scan), run from the winding number all the same (winding_forced in the
    * result). Default true; the PCL class turns it off on normals it estimated itself
    * (orient_missing_normals): an open sheet without normals stays an error that names the
    * collapse (its forced start was a slab with handles: the LiDAR tile of cli.height_field). */
  bool force_undecisive_winding = true;
  /** Drop outliers before anything else (in the PCL glue, pcl_ext::detail::findOutliers: points
    * in clusters of fewer than max(10, 0.2 %) points when linked at 3 median 8-NN distances), so
    * that strays neither decide the bounding box nor grow blobs. Default true. */
  bool remove_outliers = true;
  /** Local refinement (issue 21 item 2): after the finest level, this many levels (0 or 1) of
    * cells half as large, solved only around the samples the finest level left off its surface
    * (their average with their 7 nearest farther than refine_distance voxels from it, and at least
    * 3 of those neighbours so too; at least max(16, 0.1 %) of the samples), in whole 8^3 leaves
    * within 3 coarse voxels of them: there the parts of the winding number's inside at the fine
    * voxels that reach more than a coarse voxel outside the finest level's surface and touch its
    * inside (what it lost under its cells) are added to it and the flow runs max_steps_fine
    * steps (eroding through simple points, growing without joining), the rest of the fine grid
    * being that level's u interpolated (Dirichlet data); the mesh is taken from the one fine grid
    * (no crack at the region's edge, 4x the triangles elsewhere) and kept only with no more
    * components and handles than the finest level's (else refine_skipped says why). Skipped when the fine
    * cells would be smaller than the asking samples' spacing allows (their median nearest
    * distance over auto_resolution.max_cells_per_spacing: an automatic resolution on uniformly
    * spaced samples leaves no room) or estimateLevelSetPDEBytes at twice the resolution exceeds
    * the memory limit. Default 0
    * (doc/TUNING.md "refine_levels"). */
  int refine_levels = 0;
  /** refine_levels: a sample asks for finer cells farther than this many finest voxels from the
    * surface. Default 1.0. */
  double refine_distance = 1.0;
  /** Memory the run may add, in bytes: above it (estimateLevelSetPDEBytes at the chosen
    * resolution) the run is refused before the flow, with the estimate and the resolution that
    * would fit. Default 0: what the system has available (availableMemoryBytes). */
  std::size_t max_memory = 0;
  /** The local RBF interpolants. */
  RbfDistanceParameters rbf;
};

/** \brief The memory a LevelSetPDE run adds to its process, in bytes (the peak over the memory in
  * use when it starts), for \a points samples a mean nearest distance \a spacing apart (unit
  * frame) at \a resolution: per sample (kd-tree, RBF patches, the input's copies) and per cell of
  * the finest surface, whose count is about 4 points (spacing resolution)^2 (the area of a
  * uniformly sampled surface is 4 points spacing^2): its band, linear system, distance cache and
  * mesh. Constants measured on the corpus (doc/ARCHITECTURE.md, "Memory"). */
double estimateLevelSetPDEBytes (std::size_t points, double spacing, int resolution);

/** \brief What one level did. */
struct LevelStatistics
{
  int resolution = 0;            ///< cells along the longest side
  int steps = 0;                 ///< flow steps taken
  int solver_iterations = 0;     ///< PCG iterations summed over the steps
  double max_solver_residual = 0.0; ///< worst final relative residual of the steps' solves
  double interface_motion = 0.0; ///< RMS motion of the zero level set at the last step, voxels
  bool converged = false;        ///< stopped by the tolerance (false: step limit)
  std::size_t band_voxels = 0;   ///< unknowns at the last step
  int closing_radius = 0;        ///< first level only: R used before the flood
  bool winding_number = false;   ///< first level only: inside/outside decided by the winding number
  double winding_decisive = 0.0; ///< first level only: share of the volume away from the data with |w| < 1/4 or > 3/4
  double band_width = 0.0;       ///< narrow-band half width used, voxels
  /** With simple_erosion: the erosions (inside to outside) the simple-point test accepted and
    * refused, summed over the steps. */
  std::size_t eroded_voxels = 0, kept_voxels = 0;
  /** With grow_without_joining: the growths (outside to inside) refused because the voxel
    * touched two parts of the inside, summed over the steps. */
  std::size_t unjoined_voxels = 0;
  double seconds = 0.0;          ///< wall time of the level
  /** Wall time of its phases (seconds, summed over the steps): the start (first level: winding
    * number or tagging, the initial level set and its components; finer levels: the rebuild from
    * the coarser one), the distance cache (RBF distance and curvature on new band voxels), the
    * assembly of the linear system, its PCG solve, and the re-distancing. */
  double start_seconds = 0.0, cache_seconds = 0.0, assemble_seconds = 0.0, solve_seconds = 0.0,
         redistance_seconds = 0.0;
  std::vector<double> energy;    ///< discrete energy sum_T g_T |grad u_T|_eps |T| before each step and after the last
  /** A local refinement level (refine_levels): its samples that asked and the fine voxels of its
    * region (the flow ran on the band voxels in it only). */
  bool refined = false;
  std::size_t refine_samples = 0, region_voxels = 0;
  /** Refinement: fine voxels of the winding number's inside added to the coarse surface (the
    * parts it lost: reaching farther than one coarse voxel outside it). */
  std::size_t added_voxels = 0;
  /** Refinement: median nearest-sample distance of the asking samples (unit frame). */
  double refine_spacing = 0.0;
};

/** \brief When the level-set surface vanishes at a resolution whose cells are this many times
  * smaller than the mean sample spacing (or more), the samples were too sparse for it (the
  * surface slips between them: the flow's band is 3 voxels wide); with closer samples the cause
  * is the shape (an opening the flow does not bridge, as in an open scan, or thin parts), and the
  * message says that instead. By reasoning, not tuned: 150 samples of a sphere vanish at 128
  * with a mean spacing of 25 cells, 4000 samples of an open hemisphere at 64 with 1.7. */
constexpr double kSparseSpacingCells = 3.0;

/** \brief Why the surface vanished at \a resolution, for samples \a spacing apart (unit frame):
  * too sparse (spacing >= kSparseSpacingCells cells), or else the shape (an opening, an open scan,
  * thin parts). The one wording of the solver's failure and the PCL class's clamp warning. */
std::string vanishedCause (double spacing, int resolution);

/** \brief Output of solveLevelSetPDE. */
struct LevelSetPDEResult
{
  /** The finest resolution the result was made at: the parameter's, the automatic choice, or the
    * clamped one (clamped_resolution). */
  int resolution = 0;
  /** The automatic choice (resolution 0 in the parameters); resolution_choice.resolution is 0
    * when the resolution was given. */
  ResolutionChoice resolution_choice;
  /** estimateLevelSetPDEBytes at the first resolution tried (at the raised one when it was
    * raised: raised_resolution), and the limit it was checked against (0: none known). */
  double estimated_bytes = 0.0, memory_limit = 0.0;
  ImplicitField field;             ///< final u (unit frame; frame set by the caller)
  IndexedMesh mesh;                ///< zero level set, unit frame, outward, projected if asked
  std::vector<LevelStatistics> levels;
  double rbf_seconds = 0.0, flow_seconds = 0.0, mesh_seconds = 0.0, projection_seconds = 0.0;
  /** Vertices the data projection moved (LevelSetPDEParameters::data_projection) and its time. */
  std::size_t data_projected_vertices = 0;
  double data_projection_seconds = 0.0;
  std::size_t removed_components = 0; ///< bubbles under two finest voxels across, dropped from the mesh
  /** Components of the initial surface (first level, after the inside/outside tagging) and of
    * the final mesh. More at the end means the flow split the surface: parts thinner than about
    * two voxels pinched off (the PCL class warns; raise the resolution). */
  std::size_t initial_components = 0, components = 0;
  /** Euler characteristic of the initial surface (as counted for initial_components): with the
    * final mesh's, it tells whether a wrong genus came from the start or from the flow. */
  long initial_euler = 0;
  /** The flow split the surface, added handles to it, or cut handles and lost data
    * (simple_erosion_on_lost_data), and the run with simple_erosion (simple_erosion_retry) was
    * kept. */
  bool simple_retry = false;
  /** Holes punched by the free flow through thin walls that were put back (restore_punched_walls)
    * and their voxels; 0 when none was. */
  std::size_t restored_walls = 0, restored_wall_voxels = 0;
  /** restore_lost_samples: the samples put back (0 when none were, or the result was refused). */
  std::size_t restored_lost_samples = 0;
  /** The winding number's finest-level start split the surface (components > initial), so the
    * coarse start (winding_finest = false) was run too and kept, having fewer components; the
    * statistics are then those of that run. */
  bool coarse_retry = false;
  /** The input was smoothed for noise, its surface left part of the data off it, and the run on
    * the unsmoothed input, passing by more of the points, was kept (unsmoothed_on_lost_data; the
    * PCL class sets it and warns). */
  bool unsmoothed_retry = false;
  /** The input had no usable oriented normals and the run used PCA normals oriented by a coarse
    * field (orient_missing_normals; the PCL class sets it). */
  bool normals_estimated = false;
  double orientation_seconds = 0.0; ///< estimating and orienting them (in rbf_seconds too)
  std::size_t faired_vertices = 0;    ///< vertices placed by the fairing of the unsupported surface
  double fairing_seconds = 0.0;
  std::size_t outliers_removed = 0;   ///< input points dropped as outliers (remove_outliers)
  /** Share of the (prepared) input points within kCoverageVoxels voxels of a mesh vertex (set by
    * the PCL class; under kIncompleteCoverage it warns that part of the data is off the surface). */
  double sample_coverage = 0.0;
  /** The resolution at which the surface vanished during the flow (0: it did not). When that
    * was a finer level, the run was repeated with the finest level that had held it as the
    * finest (\a clamped_resolution; the PCL class warns "resolution clamped"): cells much
    * smaller than the spacing of sparse samples let the surface fall through between them. */
  int vanished_resolution = 0, clamped_resolution = 0;
  /** The winding number of the normals was computed but refused (less than winding_decisive of
    * the volume away from the data decisive; this share): 0 when it was accepted or not computed.
    * An open scan with consistent normals has w near 1/2 over its opening and is refused so; when
    * the flow from the other start then loses the surface, the run is repeated from the winding
    * number all the same (\a winding_forced; the PCL class warns), before any resolution clamp. */
  double refused_winding_decisive = 0.0;
  bool winding_forced = false;
  /** The finest resolution the run was raised to because the winding number enclosed no volume
    * at the chosen one (max_thin_raise); 0 when it was not. */
  int raised_resolution = 0;
  /** The resolution of the local refinement level the mesh was taken from (refine_levels); 0
    * when none ran (too few samples asked, or the memory limit). */
  int refined_resolution = 0;
  /** Why refine_levels asked for and did not run (samples too sparse for the finer cells, the
    * memory limit); empty when it ran or no sample asked. (estimated_bytes is at the refined
    * resolution when it ran.) */
  std::string refine_skipped;
  bool cancelled = false;
};

/** Share of the samples (numerics::sampleCoverage) the run through simple points must pass by
  * beyond the free flow's to be kept after the free flow cut handles
  * (simple_erosion_on_lost_data): 2 in 1 000, ten times the share one sample of the sparse
  * variant's 4 000 carries after its 7-neighbour averaging spreads it. On the corpus the gains
  * were 0.70 % (elephant-sparse: its handles) and <= 0 elsewhere. */
constexpr double kLostDataGain = 0.002;

/** restore_punched_walls: the voxels of a hole put back lie on average within this many finest
  * voxels of the data (the RBF distance). Across a wall t voxels thick between its two sampled
  * faces the mean is about t / 4; over a membrane spanning an opening of radius r, about r / 3.
  * The four holes the corpus' noisy rotor, coupling and rotor without normals had punched: 1.00
  * to 1.17 (their largest 2.0 - 2.4). */
constexpr double kPunchedWallVoxels = 1.5;

/** \brief Run the whole LevelSetPDE method on a built distance field (unit frame).
  * \note Based on Franchini, Morigi, Sgallari, NMTMA 3(4) 2010; see doc/LEVEL_SET_PDE.md. */
Status solveLevelSetPDE (const RbfDistance& distance, const LevelSetPDEParameters& params,
                         LevelSetPDEResult& result, const ProgressCallback& progress = {},
                         const std::vector<Eigen::Vector3d>& oriented_normals = {});

/** \brief Check \a params (returns the first problem found). */
Status validate (const LevelSetPDEParameters& params);

} // namespace numerics
} // namespace pcl_ext
