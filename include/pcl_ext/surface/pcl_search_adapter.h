// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file pcl_search_adapter.h
  * \brief The user's pcl::search object as the numerics' NeighborSearch (private to the library:
  * namespace detail). */

#include <pcl_ext/core/types.h>
#include <pcl_ext/surface/input_preparation.h>

#include <pcl/point_cloud.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/search.h>

#include <memory>
#include <vector>

namespace pcl_ext {
namespace detail {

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

} // namespace detail
} // namespace pcl_ext
