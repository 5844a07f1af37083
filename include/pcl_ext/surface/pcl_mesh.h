// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

#include <pcl/PolygonMesh.h>

namespace pcl_ext {

/** \brief Convert an indexed mesh in the unit frame to a pcl::PolygonMesh in world coordinates
  * (cloud of pcl::PointXYZ plus per-vertex normals as pcl::PointNormal fields when \a with_normals). */
void toPolygonMesh (const numerics::IndexedMesh& mesh, const numerics::Frame& frame,
                    pcl::PolygonMesh& output, bool with_normals = true);

/** \brief Read the vertices and triangles of a pcl::PolygonMesh (polygons with more than three
  * vertices are fan-triangulated). */
void fromPolygonMesh (const pcl::PolygonMesh& input, numerics::IndexedMesh& mesh);

} // namespace pcl_ext
