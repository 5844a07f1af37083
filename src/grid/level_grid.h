// SPDX-License-Identifier: BSD-3-Clause
// Small pieces shared by the LevelSetPDE solver's files (private to the numerics library).
#pragma once

#include <Eigen/Core>

#include <openvdb/openvdb.h>

namespace pcl_ext {
namespace numerics {
namespace detail {

/// Side, in voxels, of the cubes whose points share one neighbour query (RbfDistance::evaluateBatch).
constexpr double kBatchBlockVoxels = 4.0;

inline Eigen::Vector3d
centre (const openvdb::math::Transform& xform, const openvdb::Coord& c)
{
  const openvdb::Vec3d w = xform.indexToWorld (c);
  return {w.x (), w.y (), w.z ()};
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
