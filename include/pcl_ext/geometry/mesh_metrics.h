// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mesh_metrics.h
  * \brief Reconstruction-versus-ground-truth metrics of doc/QUALITY.md (the benchmark's scores;
  * PCL-free, for anyone who compares a mesh with a reference).
  *
  * Every distance is an exact point-to-triangle distance (geometry/triangle_distance.h). Surfaces
  * are sampled area-weighted with the library's sampler (geometry/mesh_sampling.h, fixed seed).
  * Vertices are welded with geometry/vertex_welding.h. All lengths in MeshMetrics are fractions of
  * the ground-truth bounding-box diagonal.
  */

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/geometry/triangle_distance.h>
#include <pcl_ext/geometry/vertex_welding.h>
#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Area-weighted samples of a mesh with their outward face normals. */
struct SurfaceSamples
{
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

/** \brief Area-weighted, fixed-seed samples through sampleMesh(); fails when the mesh has no area. */
Status sampleSurface (const IndexedMesh& mesh, std::size_t count, std::uint32_t seed, SurfaceSamples& out);

struct MetricParameters
{
  /** Samples per side. doc/QUALITY.md asks for >= 1e5. */
  std::size_t samples = 200000;
  std::uint32_t seed = 20240601;
  /** F-score thresholds (fractions of the diagonal). */
  std::vector<double> f_thresholds{0.002, 0.005, 0.01};
  /** Spurious / missing area threshold (fraction of the diagonal). */
  double area_threshold = 0.01;
  /** Vertices of the reconstruction closer than this (fraction of the diagonal) are merged
    * before the topology is counted (weldVertices). 1e-6 is below 1/500 of a voxel at 1024^3. */
  double weld_tolerance = 1e-6;
};

/** \brief Everything doc/QUALITY.md measures on a mesh (lengths: fractions of the GT diagonal). */
struct MeshMetrics
{
  bool valid = false;            ///< false: empty or area-less reconstruction
  std::string error;
  double chamfer_l1 = 0.0;       ///< (accuracy + completeness) / 2
  double accuracy = 0.0;         ///< mean rec -> GT distance
  double completeness = 0.0;     ///< mean GT -> rec distance
  double hausdorff = 0.0;        ///< max of both directed maxima over the samples
  std::vector<double> f_thresholds, precision, recall, fscore;
  double normal_consistency = 0.0; ///< mean |n_rec . n_gt(closest)| over both sample sets
  double spurious_area = 0.0;    ///< fraction of rec samples farther than area_threshold from GT
  double missing_area = 0.0;     ///< fraction of GT samples farther than area_threshold from rec
  std::size_t welded_vertices = 0; ///< vertices merged (weld_tolerance) before the topology count
  MeshTopology topology; ///< of the welded reconstruction
  MeshTopology topology_as_returned; ///< of the reconstruction's own indices (no weld)
};

/** \brief A ground-truth mesh with its distance structure and samples, built once. */
class GroundTruth
{
public:
  GroundTruth (IndexedMesh mesh, const MetricParameters& params = MetricParameters ());
  /** \brief Compare \a reconstruction (same coordinates as the ground truth) with it. */
  MeshMetrics compare (const IndexedMesh& reconstruction) const;
  double diagonal () const { return diagonal_; }
  const IndexedMesh& mesh () const { return mesh_; }
  bool ok () const { return error_.empty (); }
  const std::string& error () const { return error_; }

private:
  IndexedMesh mesh_;
  MetricParameters params_;
  double diagonal_ = 0.0;
  TriangleDistance distance_;
  SurfaceSamples samples_;
  std::string error_;
};

} // namespace numerics
} // namespace pcl_ext
