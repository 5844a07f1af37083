// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace pcl_ext {
namespace detail {

/** A kd-tree over \a points (as float; nearest-neighbour queries of the attribute, coverage and
  * trim passes). */
inline std::shared_ptr<pcl::KdTreeFLANN<pcl::PointXYZ>>
sampleTree (const std::vector<Eigen::Vector3d>& points)
{
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  cloud->resize (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
    (*cloud)[i].getVector3fMap () = points[i].cast<float> ();
  auto tree = std::make_shared<pcl::KdTreeFLANN<pcl::PointXYZ>> (false);
  tree->setInputCloud (cloud);
  return tree;
}

} // namespace detail
} // namespace pcl_ext
