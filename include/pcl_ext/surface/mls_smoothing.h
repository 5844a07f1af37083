// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mls_smoothing.h
  * \brief LevelSetPDE's optional smoothing of noisy input by PCL's MovingLeastSquares, on the
  * points' coordinates only (private to the library: namespace detail). One non-template entry
  * point, so that PCL's MLS implementation is compiled once, in src/surface/mls_smoothing.cpp, for
  * every point type of the class (and not loaded from libpcl_surface: CMakeLists.txt says why). */

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/types.h>

namespace pcl_ext {
namespace detail {

/** \brief pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointNormal> over the points \a indices of
  * \a cloud (their world coordinates): polynomial order 2, normals computed, neighbours within
  * \a radius, PCL's own kd-tree. \a corresponding receives, per output point, the index into
  * \a cloud of the point it came from (MovingLeastSquares::getCorrespondingIndices; empty when
  * MLS did not report them). */
void smoothByMLS (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const pcl::Indices& indices,
                  double radius, pcl::PointCloud<pcl::PointNormal>& out, pcl::Indices& corresponding);

} // namespace detail
} // namespace pcl_ext
