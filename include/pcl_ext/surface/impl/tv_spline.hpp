// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/geometry/point_index.h>
#include <pcl_ext/surface/reconstruction_common.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/tv_spline.h>

#include <pcl/console/print.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <sstream>

template <typename PointNT>
pcl::TVSpline<PointNT>::TVSpline ()
{
  // The tree is (re)built in run() on the finite points only.
  this->check_tree_ = false;
}

template <typename PointNT> void
pcl::TVSpline<PointNT>::fail (const std::string& message)
{
  pcl_ext::detail::reportError (getClassName (), message, last_error_);
}

template <typename PointNT> void
pcl::TVSpline<PointNT>::warn (const std::string& message)
{
  pcl_ext::detail::reportWarning (getClassName (), message, last_warnings_);
}

template <typename PointNT> void
pcl::TVSpline<PointNT>::reconstruct (pcl::PolygonMesh& output)
{
  result_ = pcl_ext::numerics::TVSplineResult ();
  last_error_.clear ();
  last_warnings_.clear ();
  pcl_ext::detail::guardedReconstruct (input_, getClassName (), last_error_, output, [this] (pcl::PolygonMesh& out) {
    SurfaceReconstruction<PointNT>::reconstruct (out);
  });
}

template <typename PointNT> bool
pcl::TVSpline<PointNT>::run (pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame)
{
  attribute_cell_ = 0.0;
  if (pcl_ext::numerics::Status s = pcl_ext::numerics::validate (params_); !s.ok)
  {
    fail (s.message);
    return false;
  }
  pcl_ext::detail::PreparedInput in;
  pcl_ext::detail::prepareInput (*input_, *indices_, true, in, params_.remove_outliers);
  attribute_indices_ = in.original;
  if (pcl_ext::numerics::Status s = pcl_ext::detail::checkGeometry (in, 10); !s.ok)
  {
    fail (s.message);
    return false;
  }
  pcl_ext::detail::reportInputWarnings (getClassName (), in, indices_->size (), last_warnings_);
  std::size_t bad = 0;
  for (Eigen::Vector3d& n : in.normals)
  {
    const double len = n.norm ();
    if (!(len > 1e-12) || !std::isfinite (len))
      ++bad;
    else
      n /= len;
  }
  if (bad > 0 || in.normals.size () != in.points.size ())
  {
    fail (std::to_string (bad) + " of " + std::to_string (in.points.size ()) +
          " points have a zero or non-finite normal; TVSpline needs oriented normals (estimate and "
          "orient them first, as pcd_to_mesh does)");
    return false;
  }
  // The neighbour queries: a kd-tree on the prepared points (point_index.h).
  const pcl_ext::numerics::PointIndex search (in.points);
  // Random signs would fit a field of random sign (issue 11: chi -1796): refused, with the way out.
  std::string orientation;
  const double disagreement = pcl_ext::detail::checkInputOrientation (getClassName (), in, search, last_warnings_, orientation);
  if (disagreement > pcl_ext::numerics::kOrientationDisagreementUnoriented)
  {
    fail (orientation + "; orient them first (pcl_ext::orientNormals, pcd_to_mesh -orient_normals)");
    result_.orientation_disagreement = disagreement;
    return false;
  }
  if (pcl_ext::numerics::Status s =
        pcl_ext::numerics::solveTVSpline (in.points, in.normals, search, params_, result_, progress_);
      !s.ok)
  {
    pcl_ext::detail::reportSolveFailure (getClassName (), result_.cancelled, s.message, last_error_);
    return false;
  }
  result_.orientation_disagreement = disagreement;
  if (std::string collapsed = pcl_ext::detail::collapseProblem (in, result_.mesh, 1.0 / result_.resolution);
      !collapsed.empty ())
  {
    // An automatic resolution tries coarser cells first (as LevelSetPDE does; issue 21).
    if (params_.resolution == 0)
    {
      using pcl_ext::detail::RetryOutcome;
      const pcl_ext::numerics::ResolutionChoice choice = result_.resolution_choice;
      const int first = result_.resolution;
      pcl_ext::numerics::TVSplineParameters params = params_;
      const bool going = pcl_ext::detail::retryAtCoarserCells (
        getClassName (), first, [&params] (int r) { return r >= 8 && (r >> (pcl_ext::numerics::levelsFor (params, r) - 1)) >= 4; }, [&] (int r) {
          params.resolution = r;
          pcl_ext::numerics::TVSplineResult alt;
          const pcl_ext::numerics::Status t = pcl_ext::numerics::solveTVSpline (in.points, in.normals, search, params, alt, progress_);
          if (alt.cancelled)
          {
            result_.cancelled = true;
            return RetryOutcome::cancelled;
          }
          if (!t.ok || !pcl_ext::detail::collapseProblem (in, alt.mesh, 1.0 / alt.resolution).empty ())
            return RetryOutcome::failed;
          alt.resolution_choice = choice;
          result_ = std::move (alt);
          result_.orientation_disagreement = disagreement;
          return RetryOutcome::adopted;
        }, collapsed, last_warnings_, last_error_);
      if (!going)
        return false;
    }
    if (!collapsed.empty ())
    {
      fail (collapsed);
      return false;
    }
  }
  if (result_.normals_inward)
    warn ("the normals point inward: the surface was fitted to the reversed normals (the mesh faces outward)");
  if (result_.thin_cavities > 0)
    warn ("filled " + std::to_string (result_.thin_cavities) + " closed " +
          (result_.thin_cavities == 1 ? "cavity" : "cavities") +
          " thinner on average than a spline cell (a gap between close walls, sealed at its rim)");
  if (result_.refinement_skipped_bytes > 0.0)
    warn ("the local refinement was skipped: it needed about " +
          std::to_string (static_cast<long long> (std::ceil (result_.refinement_skipped_bytes / 1e6))) +
          " MB more than the memory limit allows; the surface is the uniform levels' fit");
  // The share of the points the mesh passes by, at its own voxel (the collapse test above is at
  // 3 spline cells, several mesh voxels).
  result_.sample_coverage = pcl_ext::sampleCoverage (
    in.points, result_.mesh.vertices, pcl_ext::kCoverageVoxels / (static_cast<double> (result_.resolution) * params_.sampling));
  if (const std::string incomplete = pcl_ext::detail::incompleteWarning (result_.sample_coverage); !incomplete.empty ())
    warn (incomplete);
  result_.field.setFrame (in.frame);
  result_.outliers_removed = in.outliers;
  mesh = result_.mesh;
  frame = in.frame;
  attribute_cell_ = in.frame.scale / result_.resolution;
  return true;
}

template <typename PointNT> void
pcl::TVSpline<PointNT>::performReconstruction (pcl::PolygonMesh& output)
{
  attribute_indices_.clear ();
  pcl_ext::detail::emitPolygonMesh ([this] (auto& mesh, auto& frame) { return run (mesh, frame); }, output);
  pcl_ext::detail::finishMesh (getClassName (), *input_, attribute_indices_, attribute_cell_, vertex_attributes_, trim_,
                               output, last_warnings_, last_error_);
  attribute_indices_.clear ();
}

template <typename PointNT> void
pcl::TVSpline<PointNT>::performReconstruction (pcl::PointCloud<PointNT>& points, std::vector<pcl::Vertices>& polygons)
{
  pcl_ext::detail::emitPointsAndPolygons ([this] (auto& mesh, auto& frame) { return run (mesh, frame); }, points,
                                          polygons);
}
