// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/tv_spline/solver.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/reconstruction_output.h>

#include <pcl/point_types.h>
#include <pcl/surface/reconstruction.h>

#include <string>
#include <vector>

namespace pcl {

/** \brief Surface reconstruction by a tricubic B-spline fitted to points and oriented normals with
  * a total-variation penalty that suppresses spurious sheets.
  *
  * Minimises (1/N) sum f(p_i)^2 + (alpha/N) sum |grad f(p_i) - n_i|^2 + (lambda/|Omega|) int |grad f|
  * over the coefficients of f by split Bregman, coarse to fine by exact uniform subdivision, and
  * meshes f = 0 (negative inside). The normals must be oriented outward and non-zero: a cloud with a
  * missing, zero or non-finite normal is rejected with PCL_ERROR (no silent garbage surface);
  * pcd_to_mesh estimates and orients them when the input has none.
  *
  * \code
  * pcl::TVSpline<pcl::PointNormal> tvs;
  * tvs.setInputCloud (cloud_with_normals);
  * tvs.setResolution (64);          // spline cells along the longest side at the finest level
  * pcl::PolygonMesh mesh;
  * tvs.reconstruct (mesh);          // empty mesh + PCL_ERROR on bad input
  * \endcode
  * \note Based on "Implicit surface reconstruction with total variation regularization",
  * Computer Aided Geometric Design 52-53 (2017) 135-153.
  */
template <typename PointNT>
class TVSpline : public SurfaceReconstruction<PointNT>, public pcl_ext::ReconstructionOutput
{
public:
  using Ptr = shared_ptr<TVSpline<PointNT>>;
  using ConstPtr = shared_ptr<const TVSpline<PointNT>>;
  using Parameters = pcl_ext::numerics::TVSplineParameters;
  using LevelStatistics = pcl_ext::numerics::TVSplineLevelStatistics;
  using ProgressCallback = pcl_ext::numerics::ProgressCallback;

  using SurfaceReconstruction<PointNT>::input_;
  using SurfaceReconstruction<PointNT>::indices_;

  TVSpline ();
  ~TVSpline () override = default;

  /** \brief Run the reconstruction. Never throws: on bad input it reports with PCL_ERROR and
    * leaves \a output empty. */
  void reconstruct (pcl::PolygonMesh& output) override;
  using SurfaceReconstruction<PointNT>::reconstruct;

  /** \brief Spline cells along the longest side of the bounding box at the finest level, range
    * [8, 1024]; 0 (the default): chosen from the samples' spacing and count
    * (pcl_ext::numerics::chooseResolution, TVSplineParameters::auto_resolution), within
    * [min(64, getMaxResolution ()), getMaxResolution ()], the minimum lowered for fewer than
    * 50 000 samples down to 32 (TVSplineParameters::auto_resolution). The cells used are getUsedResolution ().
    * The finer levels are stored near the data only, so memory follows the surface. */
  void setResolution (int n) { params_.resolution = n; }
  int getResolution () const { return params_.resolution; }
  /** \brief Upper bound of the automatic resolution (setResolution (0)). Default 512 (see TVSplineParameters::auto_resolution), [8, 1024]. */
  void setMaxResolution (int n) { params_.auto_resolution.max_resolution = n; }
  int getMaxResolution () const { return params_.auto_resolution.max_resolution; }
  /** \brief The finest resolution of the last run (0 before one); getLastResult ().resolution_choice
    * says why, when it was automatic. */
  int getUsedResolution () const { return result_.resolution; }
  /** \brief Levels of the subdivision hierarchy. Default 0: automatic (at least 3, the coarsest at
    * most 32 cells, 2 at 32 - 63 finest cells, 1 below; pcl_ext::numerics::levelsFor); range [1, 8] when given (coarsest >= 4 cells). */
  void setLevels (int n) { params_.levels = n; }
  int getLevels () const { return params_.levels; }
  /** \brief Local refinement after the uniform levels: up to \a n levels of cells half as large,
    * solved only around the samples the level below leaves farther than getRefineDistance () of its
    * cells from the surface (TVSplineParameters::refine_levels). Default 1; 0: uniform levels only. */
  void setRefineLevels (int n) { params_.refine_levels = n; }
  int getRefineLevels () const { return params_.refine_levels; }
  /** \brief The distance (in cells of the level below) from which a sample asks for refinement. Default 0.1. */
  void setRefineDistance (double cells) { params_.refine_distance = cells; }
  double getRefineDistance () const { return params_.refine_distance; }
  /** \brief Weight of the normal term; <= 0 automatic (see Parameters). Default -1. */
  void setAlpha (double a) { params_.alpha = a; }
  double getAlpha () const { return params_.alpha; }
  /** \brief Weight of the total variation; < 0 automatic (0.05 alpha: TVSplineParameters::lambda_ratio), 0 none. Default -1. */
  void setLambda (double l) { params_.lambda = l; }
  double getLambda () const { return params_.lambda; }
  /** \brief Split Bregman penalty mu as a multiple of lambda. Default 10, > 0. */
  void setMuFactor (double m) { params_.mu_factor = m; }
  double getMuFactor () const { return params_.mu_factor; }
  /** \brief Split Bregman iterations at the coarsest level and at each finer level. */
  void setIterations (int coarse, int fine) { params_.iterations_coarse = coarse; params_.iterations_fine = fine; }
  int getIterationsCoarse () const { return params_.iterations_coarse; }
  int getIterationsFine () const { return params_.iterations_fine; }
  /** \brief Move the mesh vertices onto the samples' own surface after the spline's
    * (TVSplineParameters::data_projection): -1 (default) when the samples are not noisy, 0 never,
    * 1 always. */
  void setDataProjection (int mode) { params_.data_projection = mode; }
  int getDataProjection () const { return params_.data_projection; }
  /** \brief Remove mesh components no input point supports (spurious sheets). Default true. */
  void setRemoveUnsupportedComponents (bool on) { params_.remove_unsupported = on; }
  bool getRemoveUnsupportedComponents () const { return params_.remove_unsupported; }
  /** \brief Fill closed cavities thinner on average than a spline cell (TVSplineParameters::
    * fill_thin_cavities: a gap sealed at its rim). Default true. */
  void setFillThinCavities (bool on) { params_.fill_thin_cavities = on; }
  bool getFillThinCavities () const { return params_.fill_thin_cavities; }
  /** \brief Cut handles grown through space the samples' normals say is outside (TVSplineParameters::
    * cut_unsupported_handles: a bridge across a gap under a cell wide). Default true. */
  void setCutUnsupportedHandles (bool on) { params_.cut_unsupported_handles = on; }
  bool getCutUnsupportedHandles () const { return params_.cut_unsupported_handles; }
  /** \brief Drop outliers (isolated points and tiny clusters, pcl_ext::detail::findOutliers)
    * before the fit; the count is getLastResult ().outliers_removed. Default true. */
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

  /** \brief f sampled on the narrow band of the last run: signedDistance(world point), world
    * units near the surface (|grad f| ~ 1 there), negative inside. */
  const pcl_ext::numerics::ImplicitField& getImplicitField () const { return result_.field; }
  /** \brief Per-level statistics of the last run, coarsest first. */
  const std::vector<LevelStatistics>& getLevelStatistics () const { return result_.levels; }
  /** \brief Everything the last run produced (spline and mesh in the unit frame, sheets, times). */
  const pcl_ext::numerics::TVSplineResult& getLastResult () const { return result_; }

protected:
  std::string getClassName () const override { return "TVSpline"; }
  void performReconstruction (pcl::PolygonMesh& output) override;
  void performReconstruction (pcl::PointCloud<PointNT>& points,
                              std::vector<pcl::Vertices>& polygons) override;

private:
  bool run (pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame);
  void fail (const std::string& message);
  void warn (const std::string& message);

  Parameters params_;
  ProgressCallback progress_;
  pcl_ext::numerics::TVSplineResult result_;
};

} // namespace pcl

// PCL's pattern: the implementation is compiled once in the library for the point types below;
// user code parses only this header. For another point type, define PCL_NO_PRECOMPILE (or
// PCL_EXT_NO_PRECOMPILE) before including it, and the implementation is included here.
#if defined(PCL_NO_PRECOMPILE) || defined(PCL_EXT_NO_PRECOMPILE)
#include <pcl_ext/surface/impl/tv_spline.hpp>
#else
extern template class pcl::TVSpline<pcl::PointNormal>;
extern template class pcl::TVSpline<pcl::PointXYZRGBNormal>;
#endif
