// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file pcl_search_adapter.h
  * \brief The reconstruction classes' pcl::search tree on the finite input points (private to the
  * library: namespace detail). It serves PCL's own algorithms (the MLS smoothing); the methods'
  * neighbour queries use numerics::PointIndex (geometry/point_index.h). */

#include <pcl_ext/core/types.h>
#include <pcl_ext/surface/input_preparation.h>

#include <pcl/point_cloud.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/search.h>

#include <memory>
#include <vector>

namespace pcl_ext {
namespace detail {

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
