// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file field_boolean.h
  * \brief Boolean operations between implicit fields (numerics layer, no PCL).
  *
  * Implicit CSG (doc/LEVEL_SET_PDE.md section 5), u negative inside: A u B = min (u_A, u_B),
  * A n B = max (u_A, u_B), A \ B = max (u_A, -u_B). The two fields usually live on different grids
  * (each reconstruction normalises its own cloud): the field with the finer voxel keeps its lattice,
  * the other is resampled onto it (trilinear, openvdb::tools::GridTransformer, then a signed flood
  * fill), in a frame covering both; then openvdb::tools::csgUnion / csgIntersection /
  * csgDifference, then volumeToMesh.
  */

#include <pcl_ext/core/types.h>
#include <pcl_ext/grid/implicit_field.h>

#include <string>

namespace pcl_ext {
namespace numerics {

enum class BooleanOperation
{
  Union,        ///< inside A or inside B
  Intersection, ///< inside A and inside B
  Difference    ///< inside A and not inside B
};

/** \brief "union", "intersection", "difference". */
const char* toString (BooleanOperation op);

/** \brief Cells along the longest side of the combined box above which the voxel is coarsened
  * (two small objects far apart; OpenVDB's coordinates are 32-bit, the band stays sparse). */
constexpr double kMaxBooleanCells = 1 << 20;

struct BooleanResult
{
  IndexedMesh mesh;    ///< in the unit frame of \a field's frame, outward oriented
  ImplicitField field; ///< the combined field (level set, world distances through its frame)
  double voxel = 0.0;  ///< voxel of the combined grid, world units
  int components = 0;  ///< connected components of the mesh
};

/** \brief Combine \a a and \a b by \a op and mesh the result.
  * \param[in] voxel_size voxel of the combined grid in world units; <= 0: the finer of the two
  *            fields' voxels.
  * \return a failure with a one-line message when a field is empty, or the result is empty
  *         ("the intersection of the two surfaces is empty: they do not overlap", "A \ B is empty:
  *         the first surface lies inside the second"). */
Status combineFields (const ImplicitField& a, const ImplicitField& b, BooleanOperation op, double voxel_size,
                      BooleanResult& out);

} // namespace numerics
} // namespace pcl_ext
