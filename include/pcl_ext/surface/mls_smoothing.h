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

#include <pcl_ext/core/types.h>
#include <pcl_ext/geometry/point_statistics.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace detail {

/** \brief pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointNormal> over the points \a indices of
  * \a cloud (their world coordinates): polynomial order 2, normals computed, neighbours within
  * \a radius, PCL's own kd-tree. \a corresponding receives, per output point, the index into
  * \a cloud of the point it came from (MovingLeastSquares::getCorrespondingIndices; empty when
  * MLS did not report them). */
void smoothByMLS (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const pcl::Indices& indices,
                  double radius, pcl::PointCloud<pcl::PointNormal>& out, pcl::Indices& corresponding);

/** \brief Moving least squares on oriented samples, one sheet at a time: each point is projected
  * onto the weighted quadric (order 2, as PCL's MLS here; Gaussian weights exp(-d^2 / radius^2),
  * PCL's default) fitted to its neighbours within \a radius whose normals lie within
  * numerics::kSameSheetDegrees (point_statistics.h) of its own, heights along their weighted mean normal m; its normal becomes
  * the quadric's. PCL's MLS fits all neighbours: two sheets closer than its radius (a thin
  * blade's sides, the gap under a chin) are averaged into one, and the blade or gap is gone
  * before the reconstruction starts (issue 21). \a points and \a normals in the unit frame
  * (normals oriented, unit length), \a search over \a points. Fewer than kMinSameSheet such
  * neighbours: the point stays; a quadric fit conditioned worse than kMinConditioning (in the
  * basis scaled by the radius) or moving the point by a radius or more: their weighted plane. */
constexpr int kMinSameSheet = 3;
constexpr double kMinConditioning = 1e-6;
void smoothOrientedByMLS (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                          const numerics::NeighborSearch& search, double radius,
                          std::vector<Eigen::Vector3d>& smoothed, std::vector<Eigen::Vector3d>& smoothed_normals);

} // namespace detail
} // namespace pcl_ext
