// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: building the levels of the hierarchical B-spline and sampling its zero set (private to the numerics library).
#pragma once

#include <pcl_ext/tv_spline/solver.h>

#include <openvdb/openvdb.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** Store the bricks of \a s flagged in \a wanted (one flag per brick) that are not stored yet. */
void storeBricks (SplineLevel& s, const std::vector<char>& wanted);

/** The blocks of \a fine (reset, nothing stored) within \a margin fine cells of a cell holding a
  * point and covered by \a coarse; stores the bricks their coefficients reach. Returns how many. */
std::size_t chooseActiveBlocks (const SplineLevel& coarse, SplineLevel& fine,
                                const std::vector<Eigen::Vector3d>& points, int margin);

/** The coefficients of \a fine's blocks (every coefficient when it covers the whole box) from
  * \a coarse by exact subdivision; false when a coarse coefficient needed is not stored. */
bool subdivideInto (const SplineLevel& coarse, SplineLevel& fine);

/** f of \a spline (levels 0 .. top) at the voxels of side \a voxel within \a band of f = 0 and on
  * both sides of every sign change, sampled only in the cells whose coefficients change sign,
  * flood-filled; the box's faces are outside. */
openvdb::FloatGrid::Ptr sampleZeroSet (const HierarchicalBSpline& spline, int top, double voxel, double band);

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
