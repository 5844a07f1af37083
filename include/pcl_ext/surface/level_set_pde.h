// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/level_set_pde/solver.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/reconstruction_output.h>

#include <pcl/point_types.h>
#include <pcl/surface/reconstruction.h>

#include <chrono>
#include <string>
#include <vector>

namespace pcl {

/** \brief Watertight surface reconstruction by a PDE-deformed level set.
  *
  * An enclosing surface is deformed by a semi-implicit finite co-volume discretisation of the
  * distance-weighted curvature flow u_t = |grad u|_eps div(g grad u / |grad u|_eps), g the capped
  * smooth distance to the data from local RBF interpolants, on a sparse narrow band, coarse to fine.
  * Normals are optional: they are used when the point type has them (finite, non-zero), otherwise
  * PCA normals, consistent only inside each local patch, are enough.
  *
  * \code
  * pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  * lsp.setInputCloud (cloud);
  * pcl::PolygonMesh mesh;
  * lsp.reconstruct (mesh);       // empty mesh + PCL_ERROR on bad input
  * // lsp.getUsedResolution (): the cells the samples asked for (setResolution (n) fixes them)
  * \endcode
  * \note Based on Franchini, Morigi, Sgallari, "Implicit Shape Reconstruction of Unorganized Points
  * Using PDE-Based Deformable 3D Manifolds", Numer. Math. Theor. Meth. Appl. 3(4) (2010).
  */
template <typename PointT>
class LevelSetPDE : public SurfaceReconstruction<PointT>, public pcl_ext::ReconstructionOutput
{
public:
  using Ptr = shared_ptr<LevelSetPDE<PointT>>;
  using ConstPtr = shared_ptr<const LevelSetPDE<PointT>>;
  using Parameters = pcl_ext::numerics::LevelSetPDEParameters;
  using LevelStatistics = pcl_ext::numerics::LevelStatistics;
  using ProgressCallback = pcl_ext::numerics::ProgressCallback;

  using SurfaceReconstruction<PointT>::input_;
  using SurfaceReconstruction<PointT>::indices_;

  LevelSetPDE ();
  ~LevelSetPDE () override = default;

  /** \brief Run the reconstruction. Never throws: on bad input it reports with PCL_ERROR and
    * leaves \a output empty (no vertices, no polygons). */
  void reconstruct (pcl::PolygonMesh& output) override;
  using SurfaceReconstruction<PointT>::reconstruct;

  /** \brief Cells along the longest side of the bounding box at the finest level (like Poisson's
    * 2^depth), range [16, 1024]; 0 (the default): chosen from the samples' spacing and the
    * thinnest parts and gaps they show (pcl_ext::numerics::chooseResolution), within
    * [min(32, getMaxResolution ()), getMaxResolution ()]. The cells used are getUsedResolution (). */
  void setResolution (int n) { params_.resolution = n; }
  int getResolution () const { return params_.resolution; }
  /** \brief Upper bound of the automatic resolution (setResolution (0)). Default 640, [16, 1024]. */
  void setMaxResolution (int n) { params_.auto_resolution.max_resolution = n; }
  int getMaxResolution () const { return params_.auto_resolution.max_resolution; }
  /** \brief The finest resolution of the last run (0 before one, and after a failure unless it was
    * the automatic choice); getLastResult ().resolution_choice says why, when it was automatic. */
  int getUsedResolution () const { return result_.resolution > 0 ? result_.resolution : result_.resolution_choice.resolution; }

  /** \brief Coarse-to-fine levels. Default 2, range [1, 6]. */
  void setLevels (int n) { params_.levels = n; }
  int getLevels () const { return params_.levels; }

  /** \brief Resolution of a level over that of the next finer one. Default 0.625, range [0.25, 0.9]. */
  void setLevelRatio (double r) { params_.level_ratio = r; }
  double getLevelRatio () const { return params_.level_ratio; }

  /** \brief epsilon in |grad u|_eps (dimensionless). Default 0.05, range (0, 1]. */
  void setEpsilon (double eps) { params_.epsilon = eps; }
  double getEpsilon () const { return params_.epsilon; }

  /** \brief Time step in voxels of the current level. Default 1, range (0, 10]. */
  void setTimeStep (double tau) { params_.time_step = tau; }
  double getTimeStep () const { return params_.time_step; }

  /** \brief Step limits: at the coarsest level and at each finer level (defaults in Parameters). */
  void setMaxSteps (int coarse, int fine) { params_.max_steps_coarse = coarse; params_.max_steps_fine = fine; }
  int getMaxStepsCoarse () const { return params_.max_steps_coarse; }
  int getMaxStepsFine () const { return params_.max_steps_fine; }

  /** \brief Stop a level when u moves less than this near the surface per step (RMS, voxels). Default 0.02. */
  void setTolerance (double tol) { params_.tolerance = tol; }
  double getTolerance () const { return params_.tolerance; }

  /** \brief Relative residual of the inner PCG solve. Default 1e-4, range [1e-6, 1e-1] (float vectors). */
  void setSolverTolerance (double tol) { params_.solver_tolerance = tol; }
  double getSolverTolerance () const { return params_.solver_tolerance; }

  /** \brief Narrow-band half width in voxels at the coarsest level. Default 3, range [2, 8]. */
  void setBandWidth (double voxels) { params_.band_width = voxels; }
  double getBandWidth () const { return params_.band_width; }

  /** \brief Narrow-band half width in voxels at the finer levels. Default 2, range [2, 8]. */
  void setFineBandWidth (double voxels) { params_.fine_band_width = voxels; }
  double getFineBandWidth () const { return params_.fine_band_width; }

  /** \brief Cap of the edge weight in voxels (hole-fill cap d_max). Default 8, range [1, 20]. */
  void setMaxHoleFill (double voxels) { params_.max_hole_fill = voxels; }
  double getMaxHoleFill () const { return params_.max_hole_fill; }

  /** \brief Closing radius before the flood, in coarsest-level voxels; -1 = automatic (default). */
  void setClosingRadius (int voxels) { params_.fixed_closing_radius = voxels; }
  int getClosingRadius () const { return params_.fixed_closing_radius; }

  /** \brief Neighbours per local RBF patch. Default 12, range [4, 64]. */
  void setKNeighbors (int k) { params_.rbf.k_neighbors = k; }
  int getKNeighbors () const { return params_.rbf.k_neighbors; }

  /** \brief Use the point type's normals when it has them (default true). */
  void setUseNormals (bool use) { use_normals_ = use; }
  bool getUseNormals () const { return use_normals_; }

  /** \brief Smoothing of noisy input by PCL's MovingLeastSquares: -1 automatic (default), 0 off,
    * 1 always. */
  void setSmoothing (int mode) { params_.smoothing = mode; }
  int getSmoothing () const { return params_.smoothing; }
  /** \brief With the automatic smoothing: when the smoothed input's surface leaves more than 5 %
    * of the points off it, run the unsmoothed input too and keep it when its surface passes by
    * at least 95 % of them (getLastResult ().unsmoothed_retry; getLastSmoothed () is then false).
    * Default true. */
  void setUnsmoothedOnLostData (bool on) { params_.unsmoothed_on_lost_data = on; }
  bool getUnsmoothedOnLostData () const { return params_.unsmoothed_on_lost_data; }
  /** \brief Without usable oriented normals, estimate PCA normals and orient them by a coarse
    * field (pcl_ext::estimateOrientedNormals) to start from their winding number instead of the
    * tagging and closing (getLastResult ().normals_estimated). Default true. */
  void setOrientMissingNormals (bool on) { params_.orient_missing_normals = on; }
  bool getOrientMissingNormals () const { return params_.orient_missing_normals; }
  /** With an automatic resolution, raise it up to \a factor times the chosen when the normals'
    * winding number encloses no volume there (parts thinner than about 6 cells; <= 1: never;
    * default 1.5; Parameters::max_thin_raise). */
  void setMaxThinRaise (double factor) { params_.max_thin_raise = factor; }
  double getMaxThinRaise () const { return params_.max_thin_raise; }
  /** \brief Local refinement: after the finest level, \a n (0 or 1) levels of cells half as large
    * around the samples that level left off its surface, the mesh taken from the one fine grid
    * and kept only with no more components or handles (default 0; Parameters::refine_levels,
    * getLastResult ().refined_resolution; a warning says why it did not run or was not kept). */
  void setRefineLevels (int n) { params_.refine_levels = n; }
  int getRefineLevels () const { return params_.refine_levels; }
  /** A sample farther than \a voxels finest voxels from the surface asks for the refinement
    * (default 1; Parameters::refine_distance). */
  void setRefineDistance (double voxels) { params_.refine_distance = voxels; }
  double getRefineDistance () const { return params_.refine_distance; }
  /** \brief Let the flow from the winding number grow the inside only where a voxel touches one
    * part of it: it closes tunnels but does not fuse surfaces a sub-voxel gap apart (default true;
    * Parameters::grow_without_joining). */
  void setGrowWithoutJoining (bool on) { params_.grow_without_joining = on; }
  bool getGrowWithoutJoining () const { return params_.grow_without_joining; }
  /** \brief Whether the last run smoothed the input, and the noise it measured. */
  bool getLastSmoothed () const { return smoothed_; }
  const pcl_ext::numerics::NoiseEstimate& getLastNoise () const { return noise_; }

  /** \brief Curvature compensation (default true) and final projection (default true). */
  void setCurvatureCompensation (bool on) { params_.curvature_compensation = on; }
  bool getCurvatureCompensation () const { return params_.curvature_compensation; }
  /** \brief Keep the compensation on input smoothed because it is noisy. Default false. */
  void setCompensateSmoothedInput (bool on) { params_.compensate_smoothed_input = on; }
  bool getCompensateSmoothedInput () const { return params_.compensate_smoothed_input; }
  /** \brief Regularisation of the local RBF systems on input smoothed for noise. Default 10. */
  void setSmoothedRegularization (double r) { params_.smoothed_regularization = r; }
  double getSmoothedRegularization () const { return params_.smoothed_regularization; }
  void setProjectVertices (bool on) { params_.project_vertices = on; }
  bool getProjectVertices () const { return params_.project_vertices; }
  /** \brief Then move the vertices onto the samples' own surface (LevelSetPDEParameters::
    * data_projection): -1 (default) when the input has normals and was not smoothed for noise,
    * 0 never, 1 always. */
  void setDataProjection (int mode) { params_.data_projection = mode; }
  int getDataProjection () const { return params_.data_projection; }
  /** \brief Fair the surface far from the data (holes) bi-harmonically. Default true. */
  void setFairUnsupported (bool on) { params_.fair_unsupported = on; }
  bool getFairUnsupported () const { return params_.fair_unsupported; }
  /** \brief Put back what the winding-number level's later steps eroded from a thin lip or rim
    * where samples are left off the surface (LevelSetPDEParameters::restore_lost_samples).
    * Default true. */
  void setRestoreLostSamples (bool on) { params_.restore_lost_samples = on; }
  bool getRestoreLostSamples () const { return params_.restore_lost_samples; }
  /** \brief Drop outliers (isolated points and tiny clusters, pcl_ext::detail::findOutliers)
    * before the reconstruction; the count is getLastResult ().outliers_removed. Default true. */
  void setRemoveOutliers (bool on) { params_.remove_outliers = on; }
  bool getRemoveOutliers () const { return params_.remove_outliers; }

  /** \brief Memory the run may add, in bytes: the run estimates its peak at the chosen resolution
    * before the heavy work and, above this, refuses (PCL_ERROR with the estimate and the resolution
    * that would fit; getLastResult ().estimated_bytes). Default 0: what the system has available. */
  void setMaxMemory (std::size_t bytes) { params_.max_memory = bytes; }
  std::size_t getMaxMemory () const { return params_.max_memory; }

  /** \brief All parameters at once (the CLI reads its defaults from here). */
  void setParameters (const Parameters& p) { params_ = p; }
  const Parameters& getParameters () const { return params_; }

  /** \brief Called with (fraction, phase); returning false cancels (empty mesh, PCL_WARN). */
  void setProgressCallback (ProgressCallback cb) { progress_ = std::move (cb); }

  /** \brief Final implicit field of the last run: signedDistance(world point) in world units,
    * negative inside. Empty before a successful run. */
  const pcl_ext::numerics::ImplicitField& getImplicitField () const { return result_.field; }
  /** \brief Per-level statistics of the last run, coarsest first. */
  const std::vector<LevelStatistics>& getLevelStatistics () const { return result_.levels; }
  /** \brief Everything the last run produced: mesh (unit frame), field, statistics, phase times (s). */
  const pcl_ext::numerics::LevelSetPDEResult& getLastResult () const { return result_; }

protected:
  std::string getClassName () const override { return "LevelSetPDE"; }
  void performReconstruction (pcl::PolygonMesh& output) override;
  void performReconstruction (pcl::PointCloud<PointT>& points,
                              std::vector<pcl::Vertices>& polygons) override;

private:
  bool run (pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame);
  bool solve (const pcl_ext::detail::PreparedInput& in, const pcl_ext::numerics::NeighborSearch& search,
              std::chrono::steady_clock::time_point t0, pcl_ext::numerics::IndexedMesh& mesh,
              pcl_ext::numerics::Frame& frame, const std::vector<Eigen::Vector3d>& oriented_normals);
  void fail (const std::string& message);
  void warn (const std::string& message);

  Parameters params_;
  bool use_normals_ = true;
  ProgressCallback progress_;
  pcl_ext::numerics::LevelSetPDEResult result_;
  bool smoothed_ = false;
  bool normals_estimated_ = false; ///< the last run's normals came from estimateOrientedNormals
  pcl_ext::numerics::NoiseEstimate noise_;
};

} // namespace pcl

// PCL's pattern: the implementation is compiled once in the library for the point types below;
// user code parses only this header. For another point type, define PCL_NO_PRECOMPILE (or
// PCL_EXT_NO_PRECOMPILE) before including it, and the implementation is included here.
#if defined(PCL_NO_PRECOMPILE) || defined(PCL_EXT_NO_PRECOMPILE)
#include <pcl_ext/surface/impl/level_set_pde.hpp>
#else
extern template class pcl::LevelSetPDE<pcl::PointXYZ>;
extern template class pcl::LevelSetPDE<pcl::PointNormal>;
extern template class pcl::LevelSetPDE<pcl::PointXYZRGBNormal>;
#endif
