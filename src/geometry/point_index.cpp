// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/point_index.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cstdint>
#include <utility>

namespace pcl_ext {
namespace numerics {

namespace {

struct Cloud
{
  const std::vector<Eigen::Vector3d>* points;
  std::size_t kdtree_get_point_count () const { return points->size (); }
  double kdtree_get_pt (std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<int> (dim)]; }
  template <class Box> bool kdtree_get_bbox (Box&) const { return false; }
};

using Kd = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3, std::uint32_t>;

} // namespace

struct PointIndex::Tree
{
  explicit Tree (const std::vector<Eigen::Vector3d>& p)
    : cloud {&p}, kd (3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams (10))
  {}
  Cloud cloud;
  Kd kd;
};

PointIndex::PointIndex (const std::vector<Eigen::Vector3d>& points)
  : points_ (points), tree_ (std::make_unique<Tree> (points))
{}

PointIndex::~PointIndex () = default;

void
PointIndex::knn (const Eigen::Vector3d& query, int k, std::vector<int>& indices, std::vector<double>& sq_dist) const
{
  indices.clear ();
  sq_dist.clear ();
  const std::size_t want = std::min<std::size_t> (k > 0 ? static_cast<std::size_t> (k) : 0, points_.size ());
  if (want == 0)
    return;
  thread_local std::vector<std::uint32_t> idx;
  idx.resize (want);
  sq_dist.resize (want);
  const std::size_t found = tree_->kd.knnSearch (query.data (), want, idx.data (), sq_dist.data ());
  sq_dist.resize (found);
  indices.assign (idx.begin (), idx.begin () + static_cast<long> (found));
}

void
PointIndex::radius (const Eigen::Vector3d& query, double radius, std::vector<int>& indices,
                    std::vector<double>& sq_dist) const
{
  indices.clear ();
  sq_dist.clear ();
  if (points_.empty () || !(radius > 0.0))
    return;
  thread_local std::vector<std::pair<std::uint32_t, double>> found;
  found.clear ();
  tree_->kd.radiusSearch (query.data (), radius * radius, found, nanoflann::SearchParams (32, 0.0f, false));
  indices.reserve (found.size ());
  sq_dist.reserve (found.size ());
  for (const auto& f : found)
  {
    indices.push_back (static_cast<int> (f.first));
    sq_dist.push_back (f.second);
  }
}

} // namespace numerics
} // namespace pcl_ext
