// SPDX-License-Identifier: BSD-3-Clause
// Holes the free flow punched through thin walls (private to the numerics library): found as the
// difference between the free flow and the flow through simple points, and put back.
#pragma once

#include <openvdb/openvdb.h>

#include <cstddef>
#include <functional>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** What restorePunchedWalls put back. */
struct RestoredWalls
{
  std::size_t plugs = 0;  ///< clusters put back
  std::size_t voxels = 0; ///< their voxels
  std::size_t candidates = 0; ///< clusters of the difference looked at
};

/** \brief Change of the Euler characteristic of a voxel set (the union of its closed unit cubes:
  * 26-connected) when the voxels of \a cluster are added to it: new vertices - new edges + new
  * faces - cubes, counting only the cells of the cluster's cubes that no cube of the set has.
  * \a in_set says whether a voxel is in the set (none of \a cluster is). Adding a cluster that
  * touches the set and closes t tunnels while opening o and merging m of its parts changes it by
  * t - o - m. */
long eulerChangeOfAdding (const std::vector<openvdb::Coord>& cluster,
                          const std::function<bool (const openvdb::Coord&)>& in_set);

/** \brief Put back the holes the free flow punched through thin walls of its start.
  *
  * The flow through simple points (\a simple) cannot erode through a thin wall; the free flow
  * (\a free) can, and also cuts the start's spurious bridges, which the other keeps. The voxels
  * inside \a simple and outside \a free (at \a simple's active voxels) fall into 26-connected
  * clusters; one that touches \a free's inside, whose adding back closes more tunnels than it
  * opens (eulerChangeOfAdding > 0: a plug of a punched hole; a bridge opens one) and whose voxel
  * centres lie on average within \a max_distance of the data (\a distance, world frame: a wall
  * the samples show on both faces, not a membrane across an opening, which lies away from them)
  * is written back into \a free as min(free, simple) over the cluster and its 26 neighbours. */
RestoredWalls restorePunchedWalls (openvdb::FloatGrid& free, const openvdb::FloatGrid& simple,
                                   const std::function<double (const openvdb::Vec3d&)>& distance,
                                   double max_distance);

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
