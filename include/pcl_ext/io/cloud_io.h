// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file cloud_io.h
  * \brief Point clouds from and to files by extension: .pcd, .ply, .xyz/.txt (library
  * pcl_ext_io; used by pcd_to_mesh, mesh_viewer, sample_mesh and the benchmark). Errors: a
  * numerics::Status with a one-line message, like the rest of the library's free functions.
  */

#include <pcl_ext/core/types.h>
#include <pcl_ext/geometry/mesh_sampling.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ext {
namespace io {

/** The input in the point type the reconstruction will use. */
struct LoadedCloud
{
  pcl::PointCloud<pcl::PointNormal>::Ptr with_normals; ///< set when usable normals were found
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz;             ///< set otherwise
  std::size_t points = 0, finite_points = 0, valid_normals = 0;
  bool normal_fields = false;
  /** The clouds hold (file coordinates - origin), rounded to float only after the shift. The
    * origin is non-zero only when float coordinates would be too coarse for the object (largest
    * |coordinate| over 8 bounding-box diagonals, e.g. a LiDAR tile at 6e5 m): then it is the
    * per-axis median of the points, and the mesh must be shifted back (in double) when written. */
  Eigen::Vector3d origin = Eigen::Vector3d::Zero ();
  /** Colours per point (0x00RRGGBB, the order of the clouds) when the file has PCL's rgb / rgba
    * field or PLY's red green blue; empty otherwise. */
  std::vector<std::uint32_t> rgb;
  /** Intensity per point when the file has an intensity field (any numeric type); empty otherwise. */
  std::vector<float> intensity;
  /** Fields of the file other than x y z, the normals, the colours and intensity, ignored (e.g. "label"). */
  std::string ignored_fields;
  /** What the caller should tell the user about the file (one line each), e.g. float32
    * coordinates so far from the origin that the file itself has lost the detail. */
  std::vector<std::string> warnings;
};

/** \brief Read a cloud: .pcd or .ply (our readers: the header checked against the file, every count
  * against the bytes left; PLY's uchar red green blue become PCL's rgb field), or .xyz/.txt text
  * ("x y z" or "x y z nx ny nz" per line, '#' comments, ',' allowed as a separator). With
  * \a use_normals and at least one valid normal the result is with_normals, else xyz.
  * Every numeric field type is read (float32/64, signed and unsigned 8/16/32/64-bit integers;
  * PLY ASCII or binary of either byte order, PCD ascii/binary/binary_compressed), through double,
  * so that nothing is read as zero because its type is not float; other fields are ignored.
  * \return a failure with a one-line message (\a out is then empty) when the file is missing,
  * unreadable or malformed. */
numerics::Status loadCloud (const std::string& path, bool use_normals, LoadedCloud& out);

/** \brief Copy samples into PCL clouds (curvature = 0; the cloud is unorganised, dense). */
void toPointCloud (const numerics::SampledCloud& samples, pcl::PointCloud<pcl::PointNormal>& cloud);
void toPointCloud (const numerics::SampledCloud& samples, pcl::PointCloud<pcl::PointXYZ>& cloud);

/** \brief Write samples by extension of \a path: .pcd (binary), .ply (binary), .xyz / .txt
  * ("x y z [nx ny nz]" per line, 9 significant digits). Without \a with_normals the PCD/PLY hold
  * pcl::PointXYZ. Written through an AtomicOutput (mesh_io.h): a failed write leaves nothing. */
numerics::Status saveSamples (const std::string& path, const numerics::SampledCloud& samples,
                              bool with_normals);

} // namespace io
} // namespace pcl_ext
