// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/search.h>
#include <pcl/point_types.h>
#include <pcl/Vertices.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace pcl_ext {
namespace detail {

/** \brief The finite input points in the unit frame, as the numerics want them.
  * points  #P unit-frame positions;  normals  #P normals or empty;  original  #P index into the
  * user's cloud;  compact  size of the cloud, index into points or -1 for dropped points. */
struct PreparedInput
{
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
  std::vector<int> original;
  std::vector<int> compact;
  numerics::Frame frame;
  std::size_t outliers = 0; ///< finite points dropped as outliers
};

/** \brief Reject input that encloses no volume: fewer than \a min_points, all points coincident,
  * collinear or coplanar (relative thickness below 1e-6). Points in the unit frame. */
numerics::Status checkGeometry (const std::vector<Eigen::Vector3d>& points, std::size_t min_points);

/** \brief Outliers of a point set: the points of the clusters with fewer than
  * max(kOutlierMinClusterPoints, kOutlierMinClusterFraction * n) points, the points being linked
  * when closer than kOutlierLinkFactor times the median distance to the kOutlierK-th nearest
  * neighbour. A surface sample has neighbours at about the spacing, so a scan stays one cluster
  * (or a few large ones), while strays, uniform outliers and tiny debris are isolated. Sets
  * \a flags[i] = 1 for the outliers and returns their count; sets nothing below 50 points.
  * (Uses pcl::search::KdTree on float coordinates taken relative to the mean.) */
constexpr int kOutlierK = 8;
constexpr double kOutlierLinkFactor = 3.0;
constexpr double kOutlierMinClusterFraction = 0.002;
constexpr std::size_t kOutlierMinClusterPoints = 10;
std::size_t findOutliers (const std::vector<Eigen::Vector3d>& points, std::vector<char>& flags);

/** \brief Copy the finite points of \a cloud (restricted to \a indices) into the unit frame;
  * normals are copied when \a use_normals and the type has them (non-finite ones become zero,
  * which the numerics replace by PCA normals). With \a remove_outliers the points findOutliers
  * flags are dropped like non-finite ones (counted in out.outliers), before the frame is set. */
template <typename PointT> void
prepareInput (const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices, bool use_normals,
              PreparedInput& out, bool remove_outliers = false)
{
  std::vector<Eigen::Vector3d> world;
  out.original.clear ();
  out.compact.assign (cloud.size (), -1);
  out.outliers = 0;
  world.reserve (indices.size ());
  for (const auto i : indices)
  {
    const PointT& p = cloud[i];
    if (!pcl::isXYZFinite (p))
      continue;
    out.compact[i] = static_cast<int> (world.size ());
    out.original.push_back (static_cast<int> (i));
    world.emplace_back (p.x, p.y, p.z);
  }
  if (remove_outliers)
  {
    std::vector<char> flags;
    out.outliers = findOutliers (world, flags);
    if (out.outliers > 0)
    {
      std::size_t kept = 0;
      for (std::size_t j = 0; j < world.size (); ++j)
      {
        const int i = out.original[j];
        if (flags[j])
        {
          out.compact[i] = -1;
          continue;
        }
        out.compact[i] = static_cast<int> (kept);
        out.original[kept] = i;
        world[kept++] = world[j];
      }
      world.resize (kept);
      out.original.resize (kept);
    }
  }
  out.frame = numerics::Frame::fromBoundingBox (world);
  out.points.resize (world.size ());
  for (std::size_t i = 0; i < world.size (); ++i)
    out.points[i] = out.frame.toUnit (world[i]);
  out.normals.clear ();
  if constexpr (pcl::traits::has_normal_v<PointT>)
  {
    if (use_normals)
    {
      out.normals.resize (world.size ());
      for (std::size_t i = 0; i < world.size (); ++i)
      {
        const PointT& p = cloud[out.original[i]];
        const Eigen::Vector3d n (p.normal_x, p.normal_y, p.normal_z);
        out.normals[i] = n.allFinite () ? n : Eigen::Vector3d::Zero ();
      }
    }
  }
}

/** \brief numerics::NeighborSearch on the user's pcl::search object (world coordinates). */
template <typename PointT>
class PclNeighborSearch : public numerics::NeighborSearch
{
public:
  PclNeighborSearch (const pcl::search::Search<PointT>& tree, const PreparedInput& input)
    : tree_ (tree), input_ (input)
  {}

  void knn (const Eigen::Vector3d& query, int k, std::vector<int>& indices,
            std::vector<double>& sq_dist) const override
  {
    thread_local pcl::Indices idx;
    thread_local std::vector<float> d2;
    idx.clear ();
    tree_.nearestKSearch (toPoint (query), k, idx, d2);
    toCompact (query, idx, indices, sq_dist);
  }

  void radius (const Eigen::Vector3d& query, double radius, std::vector<int>& indices,
               std::vector<double>& sq_dist) const override
  {
    thread_local pcl::Indices idx;
    thread_local std::vector<float> d2;
    idx.clear ();
    tree_.radiusSearch (toPoint (query), radius * input_.frame.scale, idx, d2);
    toCompact (query, idx, indices, sq_dist);
  }

private:
  /// Tree indices -> indices of the finite points; squared distances recomputed in double in the
  /// unit frame (the tree's float distances lose precision far from the origin). Order is kept.
  void toCompact (const Eigen::Vector3d& query, const pcl::Indices& idx, std::vector<int>& indices,
                  std::vector<double>& sq_dist) const
  {
    indices.clear ();
    sq_dist.clear ();
    for (const auto i : idx)
    {
      const int c = input_.compact[i];
      if (c < 0)
        continue;
      indices.push_back (c);
      sq_dist.push_back ((input_.points[c] - query).squaredNorm ());
    }
  }

  PointT toPoint (const Eigen::Vector3d& query) const
  {
    PointT q;
    const Eigen::Vector3d w = input_.frame.toWorld (query);
    q.x = static_cast<float> (w.x ());
    q.y = static_cast<float> (w.y ());
    q.z = static_cast<float> (w.z ());
    return q;
  }

  const pcl::search::Search<PointT>& tree_;
  const PreparedInput& input_;
};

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

/** \brief The search tree of a reconstruction class on the finite points of the input only (FLANN
  * must not see NaN coordinates); a KdTree when the user gave none. */
template <typename PointT> void
buildFiniteTree (typename pcl::search::Search<PointT>::Ptr& tree,
                 const typename pcl::PointCloud<PointT>::ConstPtr& input, const PreparedInput& in)
{
  if (!tree)
    tree.reset (new pcl::search::KdTree<PointT> (false));
  tree->setInputCloud (input, std::make_shared<pcl::Indices> (in.original.begin (), in.original.end ()));
}

/** \brief Record \a message in \a last_error and report it once with PCL_ERROR. */
inline void
reportError (const std::string& class_name, const std::string& message, std::string& last_error)
{
  last_error = message;
  PCL_ERROR ("[pcl::%s::reconstruct] %s\n", class_name.c_str (), message.c_str ());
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

} // namespace detail
} // namespace pcl_ext
