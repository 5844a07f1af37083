// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief What carveUnsupportedHandles looks for (lengths in the grid's world units). */
struct HandleCarvingParameters
{
  /** A mesh vertex is unsupported when no sample lies in the cube of +-round(this / voxel) voxels
    * around its voxel (the surface there is the field's, not the data's). */
  double unsupported_distance = 0.0;
  /** The samples' side of a voxel is read only where its nearest sample is within this. */
  double reach = 0.0;
  /** A voxel is outside by the samples when the mean of (x - s) . n_s over its \a neighbours
    * nearest samples s (oriented normals n_s) is above this. */
  double margin = 0.0;
  int neighbours = 8;
  /** A region is tried grown by inside voxels the samples put at most this far inside (where a
    * bridge meets a wall, the tangent planes of the two sides disagree). */
  double grow_tolerance = 0.0;
  /** Parts of the rebuilt mesh that touch nothing of \a mesh (the bubbles it had removed, or one
    * the carve leaves) are dropped when their box is under this along every axis; a larger one
    * refuses the region. */
  double small_extent = 0.0;
  /** A region of more voxels is not a bridge: left as it is. */
  std::size_t max_region_voxels = 20000;
  /** At most this many voxels are tested in all (the cost stays bounded on any input). */
  std::size_t max_tested_voxels = 2000000;
};

/** \brief What carveUnsupportedHandles did. */
struct HandleCarvingResult
{
  std::size_t unsupported_vertices = 0; ///< mesh vertices with no sample near them
  std::size_t regions = 0;              ///< inside the field, outside by the samples, touching those
  std::size_t carved_regions = 0;       ///< of them carved out (each removed at least one handle)
  long handles_removed = 0;             ///< the mesh's chi rose by twice this
  std::size_t carved_voxels = 0;
  /** Trials refused because they would have split a component (a bridge between two parts). */
  std::size_t split_refused = 0;
  /** Per vertex of the output mesh: 1 on the surface of a carved region (placed by the samples'
    * side, not by the field's zero: projections onto f = 0 should leave it). */
  std::vector<char> carved_vertex;
};

/** \brief Make \a grid agree with a mesh of its zero set from which the closed components
  * \a removed were taken (removeComponents' removed_parts): the region each encloses (its voxels of
  * the enclosed sign inside it by ray parity, 6-connected) gets the sign around it -- a blob's inside
  * voxels set outside, a void's outside voxels set inside -- so that a remesh of the grid, or its
  * field, does not bring it back. A region a kept surface bounds too (a sign change of the region
  * with no removed vertex in the cells around it: the gap between a removed shell and the kept
  * part inside it) is left. Returns how many regions were erased. */
std::size_t eraseComponentsFromGrid (openvdb::FloatGrid& grid, const IndexedMesh& removed);

/** \brief Cut the handles a field grew through space its samples say is outside.
  *
  * A field fitted to samples can join two walls a gap under a cell wide separates (two fingers
  * close together): a bridge whose surface no sample supports, making a handle. Where the mesh of
  * \a grid's zero set (\a mesh, as meshNarrowBand made it; components removed from it must have been
  * erased from \a grid by eraseComponentsFromGrid, or regions next to them are refused) has such
  * unsupported vertices, the voxels inside the field (value < 0) next to them are tested against
  * the samples' own side (the mean signed distance to the tangent planes of the nearest samples,
  * oriented \a normals); the 26-connected regions of voxels inside the field and outside by the
  * samples are, one at a time, set outside (grown by up to two layers of voxels the samples put at
  * most grow_tolerance inside, where that cuts more), the mesh is rebuilt around them only
  * (volumeToMesh of the region's box, spliced in where a cell touches a changed voxel, so the mesh
  * stays watertight and manifold and is unchanged elsewhere), and a region is kept only when that
  * raises the mesh's chi (a handle cut) without adding a component; otherwise it is put back.
  * \a grid keeps the kept regions' values: field and mesh agree. */
HandleCarvingResult carveUnsupportedHandles (openvdb::FloatGrid& grid, IndexedMesh& mesh,
                                             const std::vector<Eigen::Vector3d>& points,
                                             const std::vector<Eigen::Vector3d>& normals,
                                             const NeighborSearch& search, const HandleCarvingParameters& params);

} // namespace numerics
} // namespace pcl_ext
