// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file vertex_attributes.h
  * \brief Per-vertex attributes of a reconstructed mesh, from the samples it was made of: colour
  * and intensity interpolated from the nearest samples, and the confidence of each vertex (how far
  * the nearest sample is, and how densely the samples lie around it).
  *
  * Both classes call addVertexAttributes on their output (colours when the point type has rgb,
  * intensity when it has intensity, the confidence always unless switched off); it is public so
  * that a mesh made otherwise (a Boolean of two clouds, a TVSpline run on a copy with estimated
  * normals) gets the attributes of the original samples. The mesh cloud becomes x y z, the
  * fields it had (x y z, the normals, ...), then those added: rgb (PCL's packed float, as in
  * pcl::PointXYZRGBNormal), intensity, sample_distance and sample_density, all FLOAT32; a field of
  * the same name is replaced, so that a second call adds the colours to the confidence of the
  * first.
  */

#include <pcl_ext/core/types.h>
#include <pcl_ext/geometry/sample_coverage.h>

#include <pcl/PolygonMesh.h>
#include <pcl/common/point_tests.h>
#include <pcl/point_cloud.h>
#include <pcl/type_traits.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <vector>

namespace pcl_ext {

/** \brief Field names of the confidence in the mesh cloud (and in PLY / VTK files). */
constexpr const char* kSampleDistanceField = "sample_distance"; ///< nearest sample, in cells
constexpr const char* kSampleDensityField = "sample_density";   ///< samples per square cell

/** \brief The samples the attributes come from, in the mesh's coordinates. */
struct AttributeSamples
{
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint32_t> rgb;   ///< 0x00RRGGBB per point, or empty (no colours)
  std::vector<float> intensity;     ///< per point, or empty
};

struct VertexAttributeOptions
{
  /** Nearest samples a vertex's colour and intensity are interpolated from (weights 1 / d^2) and
    * its density measured over (k / (pi r_k^2)). Default 8, range [1, 64]. */
  int k = 8;
  /** World length of a cell: sample_distance is in cells, sample_density per square cell. <= 0:
    * world units. */
  double cell = 0.0;
  bool colours = true;    ///< rgb when the samples have it
  bool intensity = true;  ///< intensity when the samples have it
  bool confidence = true; ///< sample_distance and sample_density
};

/** \brief The finite points \a indices of \a cloud (all when empty) as AttributeSamples, with
  * their colour when PointT has rgb and their intensity when it has intensity. */
template <typename PointT> AttributeSamples
attributeSamples (const pcl::PointCloud<PointT>& cloud, const std::vector<int>& indices = {})
{
  AttributeSamples s;
  const std::size_t n = indices.empty () ? cloud.size () : indices.size ();
  s.points.reserve (n);
  for (std::size_t j = 0; j < n; ++j)
  {
    const PointT& p = cloud[indices.empty () ? j : static_cast<std::size_t> (indices[j])];
    if (!pcl::isXYZFinite (p))
      continue;
    s.points.emplace_back (p.x, p.y, p.z);
    if constexpr (pcl::traits::has_color_v<PointT>)
      s.rgb.push_back (p.rgba & 0x00ffffffu);
    if constexpr (pcl::traits::has_intensity_v<PointT>)
      s.intensity.push_back (p.intensity);
  }
  return s;
}

/** \brief \a from appended to \a to: the points, and the colours (the intensity) only when both
  * have them (an empty \a to takes \a from's): a part without colours would take those of the
  * nearest coloured samples, however far. */
void appendSamples (const AttributeSamples& from, AttributeSamples& to);

/** \brief Rewrite \a mesh's cloud with the attributes of \a samples (see the file comment). A
  * mesh without vertices is left as it is. \return a failure when there are no samples, the
  * colour or intensity arrays do not match the points, or \a opt is out of range. */
numerics::Status addVertexAttributes (const AttributeSamples& samples, const VertexAttributeOptions& opt,
                                      pcl::PolygonMesh& mesh);

/** sampleCoverage, kCoverageVoxels, kCoverageNeighbours and kCoverageQueries live in the
  * PCL-free geometry/sample_coverage.h (LevelSetPDE's solver measures coverage too). */
using numerics::sampleCoverage;
using numerics::kCoverageVoxels;
using numerics::kCoverageNeighbours;
using numerics::kCoverageQueries;

/** \brief A reconstruction that passes within kCoverageVoxels finest voxels of fewer than
  * kMinCoverage of its input points has collapsed (an open surface such as a terrain encloses no
  * volume: the flow shrinks it to a few cells) and is an error, not a mesh. A good reconstruction
  * passes by nearly all of them; noise of 2.5 voxels (1 % of the diagonal at 256) leaves 77 %
  * within 3 voxels point by point (sampleCoverage averages it down). Chosen by reasoning, not tuned
  * on the corpus. */
constexpr double kMinCoverage = 0.25;
/** \brief A surface that is not collapsed but passes within kCoverageVoxels voxels of its mesh
  * (LevelSetPDE's finest cell, TVSpline's mesh voxel) of fewer than kIncompleteCoverage of its
  * input points leaves part of the data off it (a thin part pinched off, handles the samples show
  * filled, a part lost between sparse samples): the classes keep the mesh and warn, with the share
  * (getLastResult ().sample_coverage). Chosen on the corpus (doc/TUNING.md "kIncompleteCoverage"). */
constexpr double kIncompleteCoverage = 0.95;

} // namespace pcl_ext
