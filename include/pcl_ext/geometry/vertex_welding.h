// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file vertex_welding.h
  * \brief Merging the duplicated vertices of triangle soups (PCL's MarchingCubes, STL files).
  * PCL-free. */

#include <pcl_ext/core/types.h>

#include <cstddef>

namespace pcl_ext {
namespace numerics {

/** \brief Merge vertices closer than \a tolerance (mesh units; 0 = bit-identical positions only).
  *
  * PCL's MarchingCubes returns a triangle soup, one vertex per corner, and interpolates a shared
  * cube edge from either end in the two cubes, so its copies of one vertex differ in the last bits.
  * Only vertices on boundary edges of \a mesh (edges with one triangle) are merged: a vertex
  * inside the connectivity is never a copy, and merging it with a close neighbour would collapse
  * an edge and could create non-manifold edges. Greedy in vertex order: a boundary vertex joins
  * the first kept boundary vertex within \a tolerance (grid hashing with cells of that size, so
  * the search is exact). \a merged counts removed vertices. */
IndexedMesh weldVertices (const IndexedMesh& mesh, double tolerance = 0.0, std::size_t* merged = nullptr);

} // namespace numerics
} // namespace pcl_ext
