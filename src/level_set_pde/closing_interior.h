// SPDX-License-Identifier: BSD-3-Clause
// LevelSetPDE's dense tagging with a morphological closing (private to the numerics library).
#pragma once

#include <pcl_ext/level_set_pde/solver.h>
#include <pcl_ext/level_set_pde/rbf_distance.h>

#include <openvdb/openvdb.h>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** Dense tagging on the coarsest level (the start without oriented normals, or when the winding
  * number is not decisive): flood the exterior over voxels farther than
  * (c + R) h from the data, grow it back by R (morphological closing of the data), and return the
  * interior as a mask. Picks the smallest R that leaves an interior with real volume if R < 0. */
openvdb::MaskGrid::Ptr
tagInterior (const RbfDistance& rbf, const LevelSetPDEParameters& p,
             const openvdb::math::Transform::Ptr& xform, int& radius_used);

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
