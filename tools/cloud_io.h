// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file cloud_io.h
  * \brief The point-cloud reader of the tools (pcd_to_mesh, mesh_viewer): .pcd, .ply, .xyz/.txt.
  */

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <stdexcept>
#include <string>

namespace pcl_ext {
namespace tools {

/** Every problem with the input file, as one line. */
struct InputError : std::runtime_error
{
  explicit InputError (const std::string& what) : std::runtime_error (what) {}
};

/** The input in the point type the reconstruction will use. */
struct LoadedCloud
{
  pcl::PointCloud<pcl::PointNormal>::Ptr with_normals; ///< set when usable normals were found
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz;             ///< set otherwise
  std::size_t points = 0, finite_points = 0, valid_normals = 0;
  bool normal_fields = false;
};

/** \brief Read a cloud: .pcd or .ply (PCL readers; their messages silenced), or .xyz/.txt text
  * ("x y z" or "x y z nx ny nz" per line, '#' comments, ',' allowed as a separator). With
  * \a use_normals and at least one valid normal the result is with_normals, else xyz.
  * \throws InputError with a one-line message. */
LoadedCloud loadCloud (const std::string& path, bool use_normals);

/** \brief The extension of \a path, lower case, with the dot (".pcd"). */
std::string lowerExtension (const std::string& path);

} // namespace tools
} // namespace pcl_ext
