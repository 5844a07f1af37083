// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file point_readers.h
  * \brief The bodies of PCD and PLY files read by pcl_ext itself (private to pcl_ext_io).
  *
  * PCL 1.13's PCDReader and PLYReader crash on crafted files that pass every header check
  * (fuzzing: heap corruption after a PCD input, a segfault in
  * PLYReader::vertexListPropertyContentCallback on a list property in the vertex element), so the
  * bodies are read here from the layout that format_checks parsed, with every count checked
  * against the bytes that are left before anything is allocated or read.
  *
  * The result is a pcl::PCLPointCloud2 as PCL's readers build it: one field per PCD field or PLY
  * scalar vertex property, in the header's order, packed (no padding), host byte order; PLY's
  * nx ny nz are named normal_x normal_y normal_z, and uchar red green blue (alpha) are packed into
  * PCL's "rgb" (FLOAT32) or "rgba" (UINT32) field, blue in the lowest byte.
  */

#include "io/format_checks.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/Vertices.h>

#include <string>
#include <vector>

namespace pcl_ext {
namespace io {
namespace detail {

/** \brief Read the body of the PCD file \a path whose header checkPcdFile parsed into \a layout.
  * \return "" or why the body is not what the header declares. */
std::string readPcdBody (const std::string& path, const PcdLayout& layout, pcl::PCLPointCloud2& blob);

/** \brief Read the elements of the PLY file \a path whose header checkPlyFile parsed into
  * \a layout: the "vertex" element into \a vertices, and, when \a polygons is not null, the
  * vertex_indices (or vertex_index) lists of the "face" element, each index checked against the
  * vertex count. Other elements and list properties of the vertex element are skipped.
  * \return "" or why the body is not what the header declares. */
std::string readPlyBody (const std::string& path, const PlyLayout& layout, pcl::PCLPointCloud2& vertices,
                         std::vector<pcl::Vertices>* polygons);

} // namespace detail
} // namespace io
} // namespace pcl_ext
