// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mesh_metrics.h
  * \brief Reconstruction-versus-ground-truth metrics of doc/QUALITY.md.
  *
  * Every distance is an exact point-to-triangle distance found through a bounding-volume
  * hierarchy (branch and bound on box distances, so no candidate is ever missed). Surfaces are
  * sampled area-weighted with the project's sampler (tools/mesh_sampling.h, fixed seed). All
  * lengths in MeshMetrics are fractions of the ground-truth bounding-box diagonal.
  */

#include <pcl_ext/numerics/mesh_topology.h>
#include <pcl_ext/numerics/types.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ext {
namespace bench {

using Mesh = numerics::IndexedMesh;

/** \brief Closest point to \a p on the closed triangle (a, b, c); exact up to rounding, also for
  * degenerate triangles (then the closest point on the three edges). */
Eigen::Vector3d closestPointOnTriangle (const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                        const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/** \brief Exact nearest-triangle queries on a fixed mesh.
  *
  * Triangles of zero area (index repeats or collinear corners) are left out: they have no area
  * and no normal, and in a mesh they lie on the edges of their neighbours.
  */
class TriangleDistance
{
public:
  struct Hit
  {
    double distance = 0.0;     ///< Euclidean distance, mesh units
    int triangle = -1;         ///< index into the mesh's triangles (-1: empty mesh)
    Eigen::Vector3d point = Eigen::Vector3d::Zero (); ///< closest point
  };

  explicit TriangleDistance (const Mesh& mesh);

  /** \brief Closest point of the mesh to \a q. */
  Hit closest (const Eigen::Vector3d& q) const;
  /** \brief Unit normal of triangle \a t (zero for a degenerate one). */
  const Eigen::Vector3d& normal (int t) const { return normals_[t]; }
  bool empty () const { return nodes_.empty (); }

private:
  struct Node
  {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1; ///< children (inner node)
    int first = 0, count = 0;  ///< range in order_ (leaf when count > 0)
  };
  int build (int first, int count, const std::vector<Eigen::Vector3d>& centroids);

  Mesh mesh_; // own copy: the hierarchy stays valid whatever happens to the caller's mesh
  std::vector<Eigen::Vector3d> normals_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

/** \brief Merge vertices closer than \a tolerance (mesh units; 0 = bit-identical positions only).
  *
  * PCL's MarchingCubes returns a triangle soup, one vertex per corner, and interpolates a shared
  * cube edge from either end in the two cubes, so its copies of one vertex differ in the last bits.
  * Only vertices on boundary edges of \a mesh (edges with one triangle) are merged: a vertex
  * inside the connectivity is never a copy, and merging it with a close neighbour would collapse
  * an edge and could create non-manifold edges. Greedy in vertex order: a boundary vertex joins
  * the first kept boundary vertex within \a tolerance (grid hashing with cells of that size, so
  * the search is exact). \a merged counts removed vertices. */
Mesh weldVertices (const Mesh& mesh, double tolerance = 0.0, std::size_t* merged = nullptr);

/** \brief Length of the bounding-box diagonal of the vertices referenced by triangles. */
double boundingBoxDiagonal (const Mesh& mesh);

/** \brief Area-weighted samples of a mesh with their outward face normals. */
struct SurfaceSamples
{
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

/** \brief Area-weighted, fixed-seed samples through pcl_ext::tools::sampleMesh.
  * \return false with a reason when the mesh has no area. */
bool sampleSurface (const Mesh& mesh, std::size_t count, std::uint32_t seed, SurfaceSamples& out,
                    std::string& error);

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
  numerics::MeshTopology topology; ///< of the welded reconstruction
  numerics::MeshTopology topology_as_returned; ///< of the reconstruction's own indices (no weld)
};

/** \brief A ground-truth mesh with its distance structure and samples, built once. */
class GroundTruth
{
public:
  GroundTruth (Mesh mesh, const MetricParameters& params = MetricParameters ());
  /** \brief Compare \a reconstruction (same coordinates as the ground truth) with it. */
  MeshMetrics compare (const Mesh& reconstruction) const;
  double diagonal () const { return diagonal_; }
  const Mesh& mesh () const { return mesh_; }
  bool ok () const { return error_.empty (); }
  const std::string& error () const { return error_; }

private:
  Mesh mesh_;
  MetricParameters params_;
  double diagonal_ = 0.0;
  TriangleDistance distance_;
  SurfaceSamples samples_;
  std::string error_;
};

/** \brief Read a mesh file through PCL (.ply, or .off through the project's OFF reader).
  * Polygons with more than three corners are fan-triangulated. */
bool loadMesh (const std::string& path, Mesh& mesh, std::string& error);

/** \brief \a text with the lines strictly between the line holding \a begin_marker and the next
  * line holding \a end_marker replaced by \a content (the marker lines kept). False, with \a error
  * set and \a out untouched, when either marker is missing, appears twice, or they are out of
  * order. (How bench_all -readme writes its tables into README.md.) */
bool replaceBetweenMarkers (const std::string& text, const std::string& begin_marker,
                            const std::string& end_marker, const std::string& content,
                            std::string& out, std::string& error);

} // namespace bench
} // namespace pcl_ext
