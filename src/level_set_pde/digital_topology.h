// SPDX-License-Identifier: BSD-3-Clause
// Simple points of a voxel set (private to the numerics library): the test that lets the
// level-set flow move its surface without changing the topology it started from.
#pragma once

#include <array>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** \brief The 3x3x3 neighbourhood of a voxel, index i + 3 j + 9 k for offsets (i, j, k) - 1; true
  * where the voxel is in the set (inside). Entry 13 is the voxel itself (ignored). */
using Neighbourhood = std::array<bool, 27>;

/** \brief Whether the centre voxel is a simple point of the set: adding it to the set or removing
  * it changes neither the number of components of the set (26-connected) nor of its complement
  * (6-connected), nor the number of tunnels. True iff exactly one 26-component of the set's voxels
  * among the 26 neighbours exists and exactly one 6-component of the complement's voxels among the
  * 18 face and edge neighbours is 6-adjacent to the centre (the topological numbers T26 = T6 = 1 of
  * Bertrand and Malandain, "A new characterization of three-dimensional simple points", Pattern
  * Recognition Letters 15, 1994). */
bool isSimplePoint (const Neighbourhood& inside);

/** \brief Whether adding the centre voxel to the set touches exactly one of its parts, read with
  * either connectivity (T26 = 1 of the set among the 26 neighbours and T6 = 1 among the 18, the
  * components 6-adjacent to the centre): it then neither merges two parts nor opens a tunnel nor
  * starts a new part, but may close a tunnel (the complement's topological number is not asked). */
bool joinsOnePart (const Neighbourhood& inside);

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
