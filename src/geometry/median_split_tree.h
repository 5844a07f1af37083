// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file median_split_tree.h
  * \brief The one bounding-hierarchy builder of the geometry room (private): a binary tree over
  * items with a 3-D key each, split at the median of the key along the axis of largest key
  * extent. Median splits keep the depth below log2(n) + 1, so the queries' fixed stacks of 128
  * entries cannot overflow. Used by TriangleDistance (key: triangle centroid) and WindingNumber
  * (key: sample position); each keeps its own node payload.
  */

#include <Eigen/Core>

#include <algorithm>
#include <limits>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** \brief Append the subtree over order[first, first + count) to \a nodes in pre-order and return
  * its root's index.
  *
  * \a Node has int members left, right (children of an inner node) and first, count (the range of
  * a leaf, count > 0 only there). \a key (i) returns the 3-D key of item i. \a summarise (node,
  * first, count) fills the node's payload from order[first, first + count) before that range is
  * partitioned, i.e. in the order the parent's split left it. \a order is permuted so that every
  * node's items are contiguous. */
template <typename Node, typename Key, typename Summarise>
int
buildMedianSplitTree (std::vector<Node>& nodes, std::vector<int>& order, int first, int count, int leaf_size,
                      const Key& key, const Summarise& summarise)
{
  const int id = static_cast<int> (nodes.size ());
  nodes.emplace_back ();
  summarise (nodes[id], first, count);
  if (count <= leaf_size)
  {
    nodes[id].first = first;
    nodes[id].count = count;
    return id;
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
  Eigen::Vector3d hi = -lo;
  for (int i = first; i < first + count; ++i)
  {
    lo = lo.cwiseMin (key (order[i]));
    hi = hi.cwiseMax (key (order[i]));
  }
  int axis = 0;
  (hi - lo).maxCoeff (&axis);
  const int half = count / 2;
  std::nth_element (order.begin () + first, order.begin () + first + half, order.begin () + first + count,
                    [&] (int a, int b) { return key (a)[axis] < key (b)[axis]; });
  const int left = buildMedianSplitTree (nodes, order, first, half, leaf_size, key, summarise);
  const int right = buildMedianSplitTree (nodes, order, first + half, count - half, leaf_size, key, summarise);
  nodes[id].left = left;
  nodes[id].right = right;
  return id;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
