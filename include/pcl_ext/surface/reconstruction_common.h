// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file reconstruction_common.h
  * \brief What both PCL classes do the same way around their solver: error reporting (PCL_ERROR
  * and getLastError()), the reconstruct() guard and the two performReconstruction outputs
  * (private to the library: namespace detail). */

#include <pcl_ext/core/types.h>
#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/mesh_trimming.h>
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace pcl_ext {
namespace detail {

/** \brief A unit-frame mesh as PCL's (points, polygons) pair, in world coordinates (the second
  * performReconstruction overload of pcl::SurfaceReconstruction). */
template <typename PointT> void
toPointsAndPolygons (const numerics::IndexedMesh& mesh, const numerics::Frame& frame,
                     pcl::PointCloud<PointT>& points, std::vector<pcl::Vertices>& polygons)
{
  points.resize (mesh.vertices.size ());
  for (std::size_t i = 0; i < mesh.vertices.size (); ++i)
  {
    const Eigen::Vector3d w = frame.toWorld (mesh.vertices[i]);
    points[i].x = static_cast<float> (w.x ());
    points[i].y = static_cast<float> (w.y ());
    points[i].z = static_cast<float> (w.z ());
  }
  polygons.resize (mesh.triangles.size ());
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    polygons[t].vertices = {static_cast<pcl::index_t> (mesh.triangles[t][0]),
                            static_cast<pcl::index_t> (mesh.triangles[t][1]),
                            static_cast<pcl::index_t> (mesh.triangles[t][2])};
}

/** \brief Record \a message in \a last_error and report it once with PCL_ERROR. */
inline void
reportError (const std::string& class_name, const std::string& message, std::string& last_error)
{
  last_error = message;
  PCL_ERROR ("[pcl::%s::reconstruct] %s\n", class_name.c_str (), message.c_str ());
}

/** \brief Record \a message in \a warnings and report it with PCL_WARN: something about the
  * input or the result the caller should know although a mesh was made. */
inline void
reportWarning (const std::string& class_name, const std::string& message, std::vector<std::string>& warnings)
{
  warnings.push_back (message);
  PCL_WARN ("[pcl::%s::reconstruct] %s\n", class_name.c_str (), message.c_str ());
}

/** \brief The warnings about the prepared input both classes give: points of \a given skipped as
  * non-finite, repeated coordinates dropped, float coordinates too coarse for the cloud's size,
  * points dropped as outliers. */
inline void
reportInputWarnings (const std::string& class_name, const PreparedInput& in, std::size_t given,
                     std::vector<std::string>& warnings)
{
  const std::size_t used = in.points.size () + in.outliers + in.duplicates;
  if (given > used)
    reportWarning (class_name, std::to_string (given - used) + " of " + std::to_string (given) +
                                   " points have non-finite coordinates: skipped", warnings);
  // Float coordinates far from the origin for the cloud's size (issue 11: a LiDAR tile at 6e5 m):
  // the points arrived quantised, and the mesh's float vertices are as coarse.
  const double largest = in.frame.center.cwiseAbs ().maxCoeff () + 0.5 * in.frame.scale;
  const double step = numerics::floatStepAt (largest);
  if (in.frame.scale > 0.0 && step > numerics::kPrecisionWarningFraction * in.frame.scale)
  {
    std::ostringstream o;
    o.precision (3);
    o << "the coordinates reach about " << largest << " while the cloud spans " << in.frame.scale
      << ": float32 values are " << step << " apart there (" << step / in.frame.scale
      << " of the extent), so are the input and the mesh; translate the cloud near the origin first";
    reportWarning (class_name, o.str (), warnings);
  }
  if (in.duplicates > 0)
    reportWarning (class_name, std::to_string (in.duplicates) + " of " + std::to_string (given) +
                                   " points repeat an earlier point's coordinates: dropped (each position counts once)",
                   warnings);
  if (in.outliers > 0)
  {
    std::ostringstream o;
    o << in.outliers << " of " << given << " points dropped as outliers (";
    if (in.outliers > in.normal_outliers)
      o << in.outliers - in.normal_outliers << " isolated, or in clusters under " << kOutlierMinClusterFraction * 100.0
        << " % of the points" << (in.normal_outliers > 0 ? "; " : "");
    if (in.normal_outliers > 0)
      o << in.normal_outliers << " with a normal within " << std::lround (std::acos (kNormalOutlierMinCos) * 180.0 / M_PI)
        << " degrees of " << (kNormalOutlierMinAgreeing == 1 ? std::string ("none") : "fewer than " + std::to_string (kNormalOutlierMinAgreeing))
        << " of its " << kNormalOutlierK << " neighbours'";
    o << "; setRemoveOutliers (false) keeps them)";
    reportWarning (class_name, o.str (), warnings);
  }
}

/** \brief The input normals' orientation, checked the same way by both classes before they build
  * anything: orientationDisagreement over the prepared points; above
  * kOrientationDisagreementWarning a warning, above kOrientationDisagreementUnoriented the normals
  * are unoriented and the caller decides (TVSpline refuses them, LevelSetPDE ignores them) with
  * \a describe as the reason. \return the disagreement. */
inline double
checkInputOrientation (const std::string& class_name, const PreparedInput& in, const numerics::NeighborSearch& search,
                       std::vector<std::string>& warnings, std::string& describe)
{
  const double d = numerics::orientationDisagreement (in.points, in.normals, search);
  std::ostringstream o;
  o << "the input normals look " << (d > numerics::kOrientationDisagreementUnoriented ? "un" : "inconsistently ")
    << "oriented: " << std::lround (100.0 * d) << " % of the nearly parallel neighbour pairs point opposite ways"
    << " (random signs give about 50 %)";
  describe = o.str ();
  if (d > numerics::kOrientationDisagreementWarning && d <= numerics::kOrientationDisagreementUnoriented)
    reportWarning (class_name, describe + "; orient them (pcl_ext::orientNormals, pcd_to_mesh -orient_normals) or "
                                          "expect spurious sheets", warnings);
  return d;
}

/** \brief A failed solve: "cancelled" (PCL_WARN) when the progress callback asked for it, else
  * the solver's message (PCL_ERROR). */
inline void
reportSolveFailure (const std::string& class_name, bool cancelled, const std::string& message,
                    std::string& last_error)
{
  if (!cancelled)
    return reportError (class_name, message, last_error);
  last_error = "cancelled by the progress callback";
  PCL_WARN ("[pcl::%s::reconstruct] cancelled by the progress callback\n", class_name.c_str ());
}

/** \brief reconstruct (PolygonMesh&) of both classes around PCL's own (\a base_reconstruct):
  * no input or no result is an error, and a failed run leaves an empty mesh with the input's
  * header. \a last_error must have been cleared. */
template <typename CloudPtr, typename Base> void
guardedReconstruct (const CloudPtr& input, const std::string& class_name, std::string& last_error,
                    pcl::PolygonMesh& output, const Base& base_reconstruct)
{
  output = pcl::PolygonMesh ();
  if (!input)
    return reportError (class_name, "no input cloud was given", last_error);
  base_reconstruct (output);
  if (!last_error.empty () || output.polygons.empty ())
  {
    if (last_error.empty ())
      reportError (class_name, "the input cloud is empty", last_error);
    output = pcl::PolygonMesh ();
    output.header = input->header;
  }
}

/** \brief The two performReconstruction overloads of pcl::SurfaceReconstruction, shared by the
  * classes: \a run (mesh, frame) reconstructs in the unit frame and returns false on failure (it
  * has reported); the output is then empty (a PolygonMesh keeps its header). */
template <typename Run> void
emitPolygonMesh (const Run& run, pcl::PolygonMesh& output)
{
  numerics::IndexedMesh mesh;
  numerics::Frame frame;
  const auto header = output.header;
  output = pcl::PolygonMesh ();
  if (run (mesh, frame))
    toPolygonMesh (mesh, frame, output);
  output.header = header;
}

template <typename PointT, typename Run> void
emitPointsAndPolygons (const Run& run, pcl::PointCloud<PointT>& points, std::vector<pcl::Vertices>& polygons)
{
  numerics::IndexedMesh mesh;
  numerics::Frame frame;
  points.clear ();
  polygons.clear ();
  if (run (mesh, frame))
    toPointsAndPolygons (mesh, frame, points, polygons);
}

/** \brief The collapse check of both classes (vertex_attributes.h, kMinCoverage): "" when the
  * unit-frame \a mesh passes within kCoverageVoxels voxels of \a voxel of enough of the prepared
  * points, else the error message. */
inline std::string
collapseProblem (const PreparedInput& in, const numerics::IndexedMesh& mesh, double voxel, double* coverage = nullptr);

/** \brief The warning of both classes for a surface that passes by only \a coverage (under
  * kIncompleteCoverage) of the points within kCoverageVoxels voxels: "" at or above it. */
inline std::string incompleteWarning (double coverage);

/** \brief With an automatic resolution, a collapsed surface (collapseProblem) is reconstructed
  * again at half and at a quarter of the cells before the error is reported (issue 21: a surface
  * that sags between sparse samples holds at coarser cells; a single open sheet does not, at any). */
constexpr int kCollapseRetries = 2;

/** \brief What one collapse retry (retryAtCoarserCells) came to. */
enum class RetryOutcome { adopted, failed, cancelled };

/** \brief The collapse retries of both classes: \a attempt (r) reconstructs at r = first / 2, then
  * first / 4 (kCollapseRetries halvings, while \a allowed (r)) and keeps a surface that does not
  * collapse (adopted). On adoption \a collapsed is cleared and a warning added ("resolution
  * lowered ..."); a cancelled attempt is reported as the cancellation. Returns false when cancelled. */
template <typename Allowed, typename Attempt> bool
retryAtCoarserCells (const std::string& class_name, int first, const Allowed& allowed, const Attempt& attempt,
                     std::string& collapsed, std::vector<std::string>& warnings, std::string& last_error);

/** \brief The warning of an adopted retry: "resolution lowered from F to R: at F <why>". */
inline std::string
loweredResolutionWarning (int first, int resolution, const std::string& collapsed)
{
  return "resolution lowered from " + std::to_string (first) + " to " + std::to_string (resolution) + ": at " +
         std::to_string (first) + " " + collapsed;
}

template <typename Allowed, typename Attempt> bool
retryAtCoarserCells (const std::string& class_name, int first, const Allowed& allowed, const Attempt& attempt,
                     std::string& collapsed, std::vector<std::string>& warnings, std::string& last_error)
{
  for (int r = first / 2, k = 0; k < kCollapseRetries && allowed (r); r /= 2, ++k)
  {
    const RetryOutcome outcome = attempt (r);
    if (outcome == RetryOutcome::cancelled)
    {
      reportSolveFailure (class_name, true, "cancelled", last_error);
      return false;
    }
    if (outcome == RetryOutcome::adopted)
    {
      reportWarning (class_name, loweredResolutionWarning (first, r, collapsed), warnings);
      collapsed.clear ();
      return true;
    }
  }
  return true;
}

/// "passes within 3 voxels of only X % of the points" (both coverage messages).
inline std::string
coveragePhrase (double coverage)
{
  std::ostringstream o;
  o.precision (3);
  o << "passes within " << kCoverageVoxels << " voxels of only " << 100.0 * coverage << " % of the points";
  return o.str ();
}

inline std::string
collapseProblem (const PreparedInput& in, const numerics::IndexedMesh& mesh, double voxel, double* coverage_out)
{
  const double coverage = sampleCoverage (in.points, mesh.vertices, kCoverageVoxels * voxel);
  if (coverage_out)
    *coverage_out = coverage;
  if (coverage >= kMinCoverage)
    return "";
  return "the surface collapsed: it " + coveragePhrase (coverage) +
         " (an open surface such as a terrain, a facade or a single sheet encloses no volume; "
         "close it first, e.g. pcd_to_mesh -height_field for an airborne scan, then trim)";
}

inline std::string
incompleteWarning (double coverage)
{
  if (!(coverage < kIncompleteCoverage))
    return "";
  return "the surface " + coveragePhrase (coverage) +
         ": part of the data is not on it (a part thinner than the cells pinched off, handles the samples show "
         "were filled, a part was lost between sparse samples, or stray points)";
}

/** \brief What both classes do to their PolygonMesh after the reconstruction: the vertex
  * attributes (vertex_attributes.h) when \a attributes, then the trim (mesh_trimming.h) when
  * \a trim.distance > 0 or \a trim.max_hole_size > 0 (distance 0 then: defaultTrimDistance).
  * The samples are the points \a indices of \a input (those the reconstruction used), \a cell
  * the world length of the finest cell. Nothing on an empty mesh. A failed attribute pass is a
  * warning (the mesh stays as it is); a failed trim is an error (\a output emptied). */
template <typename PointT> bool
finishMesh (const std::string& class_name, const pcl::PointCloud<PointT>& input, const std::vector<int>& indices,
            double cell, bool attributes, const TrimOptions& trim, pcl::PolygonMesh& output,
            std::vector<std::string>& warnings, std::string& last_error)
{
  if (output.polygons.empty () || indices.empty ())
    return true;
  if (!std::isfinite (trim.distance) || !std::isfinite (trim.max_hole_size) || trim.distance < 0.0 ||
      trim.max_hole_size < 0.0)
  {
    reportError (class_name, "setTrim: the distance and the hole size must be zero or positive and finite", last_error);
    output.polygons.clear ();
    return false;
  }
  const AttributeSamples samples = attributeSamples (input, indices);
  if (attributes)
  {
    VertexAttributeOptions opt;
    opt.cell = cell;
    const numerics::Status s = addVertexAttributes (samples, opt, output);
    if (!s.ok)
      reportWarning (class_name, "no vertex attributes: " + s.message, warnings);
  }
  if (trim.distance > 0.0 || trim.max_hole_size > 0.0)
  {
    TrimOptions t = trim;
    if (!(t.distance > 0.0))
      t.distance = defaultTrimDistance (samples.points);
    const numerics::Status s = trimMesh (samples.points, t, output);
    if (!s.ok)
    {
      reportError (class_name, "trimming: " + s.message, last_error);
      const auto header = output.header;
      output = pcl::PolygonMesh ();
      output.header = header;
      return false;
    }
  }
  return true;
}

} // namespace detail
} // namespace pcl_ext
