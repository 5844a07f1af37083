// SPDX-License-Identifier: BSD-3-Clause
// Inside/outside of oriented samples on one level's voxels by the generalised winding number,
// on a sparse octree of cells instead of a dense box (private to the numerics library).
#pragma once

#include <pcl_ext/core/types.h>
#include <pcl_ext/geometry/winding_number.h>

#include <openvdb/openvdb.h>

#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

struct WindingInterior
{
  /** Interior voxels (active), null when the winding number was not accepted. */
  openvdb::MaskGrid::Ptr mask;
  /** Share of the volume away from the data (farther than shell + 1 voxels from every sample,
    * inside the padded box of the samples) where |w| < 1/4 or > 3/4. */
  double decisive = 0.0;
  long shell_voxels = 0;         ///< voxels within shell of a sample (always interior)
  double free_interior = 0.0;    ///< interior voxels decided by |w| >= 1/2 (beyond the plane layer)
  long evaluations = 0;          ///< winding-number evaluations
  bool encloses = false;         ///< free_interior >= 2 % of the shell
};

/** \brief The interior of oriented samples on the voxels of \a xform (voxel centres at integer
  * index coordinates, linear transform of voxel size h): every voxel within \a shell voxels of a
  * sample, the voxels within 3 voxels of a sample behind the tangent planes of most of their 8
  * nearest samples (\a normals: unit, outward) when those planes agree (at most one voter on one
  * side), and the other voxels - farther, or where the planes split - where |w| >= 1/2.
  *
  * Cells of an octree over the samples' box (padded by \a pad voxels) are visited coarse to fine,
  * level by level in parallel: a cell farther from every sample than its radius plus shell + 1
  * voxels is decided whole by |w| at its centre when |w| < 1/4 or > 3/4 (w is harmonic and
  * smooth away from the samples), otherwise split; cells near the samples are split down to
  * voxels. The work follows the surface (and the caps over holes), not the box.
  * The mask is returned when at least \a min_decisive of the volume away from the data is
  * decisive (consistently oriented normals) and w encloses real volume (voxels beyond the layer
  * the planes decide, at least 2 % of the shell); otherwise mask is null and the caller falls back to another tagging.
  *
  * With \a within (a mask on the voxels of \a xform, whole 8^3 leaves), only the voxels of its
  * leaves are decided (the octree spans its box and splits no cell that touches none of its
  * leaves), and the mask is returned whatever the statistics say (local refinement: the caller
  * already trusts the winding number). */
WindingInterior windingInterior (const WindingNumber& winding, const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<Eigen::Vector3d>& normals, const NeighborSearch& search,
                                 const openvdb::math::Transform& xform, double shell, int pad,
                                 double min_decisive, const openvdb::MaskGrid* within = nullptr);

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
