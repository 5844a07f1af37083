// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file point_index.h
  * \brief The kd-tree of the methods' neighbour queries: nanoflann (header-only, libnanoflann-dev)
  * over the samples in double precision. PCL's KdTreeFLANN opens an OpenMP parallel region for
  * every single query (FLANN's knnSearch), which from the methods' TBB threads cost as much as
  * the search itself (perf on the 50 000-point corpus bunny: a third of LevelSetPDE's CPU time in
  * kNN queries, half of it in GOMP_parallel and the futex calls under it); its float world
  * coordinates also lose precision far from the origin. */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Exact k-nearest and radius queries on a fixed set of points (kept by reference: they
  * must outlive the index and not change). Thread safe for queries. */
class PointIndex : public NeighborSearch
{
public:
  explicit PointIndex (const std::vector<Eigen::Vector3d>& points);
  ~PointIndex () override;
  PointIndex (const PointIndex&) = delete;
  PointIndex& operator= (const PointIndex&) = delete;

  /** \brief The min(k, size) nearest points, nearest first (ties in the tree's order). */
  void knn (const Eigen::Vector3d& query, int k, std::vector<int>& indices,
            std::vector<double>& sq_dist) const override;
  /** \brief Every point strictly nearer than \a radius, in no particular order. */
  void radius (const Eigen::Vector3d& query, double radius, std::vector<int>& indices,
               std::vector<double>& sq_dist) const override;

  std::size_t size () const { return points_.size (); }

private:
  struct Tree;
  const std::vector<Eigen::Vector3d>& points_;
  std::unique_ptr<Tree> tree_;
};

} // namespace numerics
} // namespace pcl_ext
