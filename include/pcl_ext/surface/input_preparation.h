// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file input_preparation.h
  * \brief The input of both PCL classes as the numerics want it: finite points in the unit frame,
  * outliers dropped, degenerate geometry rejected (private to the library: namespace detail).
  * The neighbour queries: numerics::PointIndex (geometry/point_index.h); the reporting and the output
  * conversions of both classes: reconstruction_common.h. */

#include <pcl_ext/core/types.h>

#include <pcl/common/point_tests.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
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
  std::size_t outliers = 0;   ///< finite points dropped as outliers (both kinds)
  std::size_t normal_outliers = 0; ///< of them, dropped by findNormalOutliers (normal agrees with no neighbour's)
  std::size_t duplicates = 0; ///< finite points dropped for repeating an earlier point's coordinates
};

/** \brief Reject input that encloses no volume: fewer than \a min_points, all points coincident,
  * collinear or coplanar (relative thickness below 1e-6, in the unit frame); and input whose
  * world extent PCL's float search cannot resolve: a longest side under kMinWorldExtent (squared
  * neighbour distances underflow in float, so the tree returns arbitrary neighbours) or
  * coordinates beyond kMaxWorldCoordinate (their squares overflow). */
numerics::Status checkGeometry (const PreparedInput& in, std::size_t min_points);

constexpr double kMinWorldExtent = 1e-12;    ///< world units; float squares stay normal down to ~1e-19
constexpr double kMaxWorldCoordinate = 1e18; ///< world units; float squares overflow at ~1.8e19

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

/** \brief Outliers that findOutliers cannot see because they lie near the surface: points whose
  * given normal agrees (cosine above kNormalOutlierMinCos) with fewer than
  * kNormalOutlierMinAgreeing of the normals of their kNormalOutlierK nearest neighbours. A
  * surface sample agrees with the samples around it (its own side of a thin part, its own face of
  * a crease: face normals within 60 degrees); a stray return with a random normal next to the
  * surface agrees with none, and a fit that honours its normal grows a bump, a bubble or a handle
  * there (issue 21: 6 of the corpus' 16 outlier inputs got a handle from the ~120 of 1 000 outliers
  * that lie within the cluster link of the surface). Points with a zero normal are neither
  * flagged nor counted as agreeing. The normals themselves must be reliable: when more than
  * kNormalOutlierMaxOpposite of the nearly parallel (|cos| > kNormalOutlierParallelCos) neighbour
  * pairs point opposite ways (unoriented normals give about half; the orientation checks speak
  * then), or more than kNormalOutlierMaxShare of the points would be flagged (samples too sparse
  * for their neighbours to be on their side), nothing is flagged and 0 returned. Sets
  * \a flags[i] = 1 for the outliers and returns their count; nothing below 50 points. */
constexpr int kNormalOutlierK = 16;
constexpr int kNormalOutlierMinAgreeing = 1;
constexpr double kNormalOutlierMinCos = 0.5;
constexpr double kNormalOutlierParallelCos = 0.7;
constexpr double kNormalOutlierMaxOpposite = 0.1;
constexpr double kNormalOutlierMaxShare = 0.05;
std::size_t findNormalOutliers (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                std::vector<char>& flags);

/** \brief Drop the points of \a world whose coordinates equal an earlier point's (the first in
  * input order is kept; \a original and \a compact are updated). Repeated points add nothing to a
  * surface but weight: they would count twice in the spline fit, the point areas of the winding
  * number and the outlier clusters (and make an RBF patch singular). \return how many. */
/** \brief Remove the points j with \a flags[j] from \a world and \a original, and renumber
  * \a compact (-1 for every removed input index, the new position for the kept ones). */
void dropFlagged (const std::vector<char>& flags, std::vector<Eigen::Vector3d>& world, std::vector<int>& original,
                  std::vector<int>& compact);

std::size_t dropDuplicates (std::vector<Eigen::Vector3d>& world, std::vector<int>& original, std::vector<int>& compact);

/** \brief Reorder the prepared points (with their normals and original indices; compact follows)
  * along a Morton curve of their unit-frame positions, ties in input order. The methods' kd-tree
  * queries and RBF patches then touch neighbouring memory for neighbouring points whatever order
  * the file had: on the corpus bunny (random order) LevelSetPDE ran about 6 % faster. */
void spatialOrder (PreparedInput& in);

/** \brief Copy the finite points of \a cloud (restricted to \a indices) into the unit frame;
  * normals are copied when \a use_normals and the type has them (non-finite ones become zero,
  * which the numerics replace by PCA normals). Repeated coordinates are dropped (dropDuplicates,
  * counted in out.duplicates). With \a remove_outliers the points findOutliers
  * flags are dropped like non-finite ones (counted in out.outliers), before the frame is set.
  * The points come out in spatialOrder. */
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
  out.duplicates = dropDuplicates (world, out.original, out.compact);
  out.normal_outliers = 0;
  if (remove_outliers)
  {
    std::vector<char> flags;
    out.outliers = findOutliers (world, flags);
    if (out.outliers > 0)
      dropFlagged (flags, world, out.original, out.compact);
  }
  std::vector<Eigen::Vector3d> world_normals;
  if constexpr (pcl::traits::has_normal_v<PointT>)
  {
    if (use_normals)
    {
      world_normals.resize (world.size ());
      for (std::size_t i = 0; i < world.size (); ++i)
      {
        const PointT& p = cloud[out.original[i]];
        const Eigen::Vector3d n (p.normal_x, p.normal_y, p.normal_z);
        world_normals[i] = n.allFinite () ? n : Eigen::Vector3d::Zero ();
      }
      if (remove_outliers)
      {
        std::vector<char> flags;
        out.normal_outliers = findNormalOutliers (world, world_normals, flags);
        if (out.normal_outliers > 0)
        {
          std::size_t kept = 0;
          for (std::size_t i = 0; i < world_normals.size (); ++i)
            if (!flags[i])
              world_normals[kept++] = world_normals[i];
          world_normals.resize (kept);
          dropFlagged (flags, world, out.original, out.compact);
          out.outliers += out.normal_outliers;
        }
      }
    }
  }
  out.frame = numerics::Frame::fromBoundingBox (world);
  out.points.resize (world.size ());
  for (std::size_t i = 0; i < world.size (); ++i)
    out.points[i] = out.frame.toUnit (world[i]);
  out.normals = std::move (world_normals);
  spatialOrder (out);
}

} // namespace detail
} // namespace pcl_ext
