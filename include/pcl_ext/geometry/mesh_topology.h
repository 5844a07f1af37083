// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Combinatorial and volumetric summary of a triangle mesh. */
struct MeshTopology
{
  std::size_t vertices = 0;            ///< referenced vertices
  std::size_t edges = 0;               ///< undirected edges
  std::size_t faces = 0;               ///< triangles (degenerate index triples excluded)
  std::size_t boundary_edges = 0;      ///< edges with one incident triangle (0 = watertight)
  std::size_t non_manifold_edges = 0;  ///< edges with more than two incident triangles
  std::size_t non_manifold_vertices = 0; ///< vertices whose incident triangles form > 1 fan
  std::size_t inconsistent_edges = 0;  ///< interior edges traversed twice in the same direction
  std::size_t components = 0;          ///< connected components (through shared vertices)
  long euler = 0;                      ///< chi = V - E + F
  double signed_volume = 0.0;          ///< divergence theorem; > 0 for outward orientation
  double area = 0.0;

  bool closed () const { return boundary_edges == 0 && faces > 0; }
  bool manifold () const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
};

/** \brief Analyse \a mesh (vertex positions only matter for volume and area). */
MeshTopology analyzeMesh (const IndexedMesh& mesh);

/** \brief chi = V - E + F of the referenced vertices, the undirected edges and the non-degenerate
  * triangles: analyzeMesh's euler without its manifold and orientation checks (a sort of the edges
  * instead of a hash map and per-vertex face lists; the flow's topology decisions need only chi). */
long eulerCharacteristic (const IndexedMesh& mesh);

/** \brief Per-triangle component label (0-based) through shared vertices; returns the count. */
std::size_t labelComponents (const IndexedMesh& mesh, std::vector<int>& triangle_label);

/** \brief Remove the components k with drop[k] (labels from labelComponents) and the vertices no
  * triangle uses any more; returns the number of components removed. With \a removed_parts, the
  * removed triangles (and their vertices) are appended to it. */
std::size_t removeComponents (IndexedMesh& mesh, const std::vector<int>& triangle_label,
                              const std::vector<char>& drop, IndexedMesh* removed_parts = nullptr);

/** \brief Remove the components whose bounding box is smaller than \a extent along every axis,
  * and the vertices no triangle uses any more; returns the number of components removed (appended
  * to \a removed_parts when given). */
std::size_t removeSmallComponents (IndexedMesh& mesh, double extent, IndexedMesh* removed_parts = nullptr);

/** \brief The components and chi of \a mesh after removeSmallComponents (mesh, extent): the
  * numbers labelComponents and eulerCharacteristic give on its result, without building it (the
  * flow's start counts them on a mesh it then drops). */
std::pair<std::size_t, long> componentsAndEulerWithoutSmall (const IndexedMesh& mesh, double extent);

/** \brief Remove the thin cavities: components of an outward-oriented closed mesh with negative
  * signed volume V (a closed surface around a void, inside another component) whose mean
  * thickness 2 |V| / S (S their area: exact for a flat slab, a third of the diameter for a ball)
  * is under \a thickness. Removing one fills the void; returns the number removed. */
std::size_t removeThinCavities (IndexedMesh& mesh, double thickness);
/** \brief The thin cavities of removeThinCavities among the \a components labelled by
  * labelComponents (1: thin cavity). */
std::vector<char> thinCavities (const IndexedMesh& mesh, const std::vector<int>& triangle_label,
                                std::size_t components, double thickness);

/** \brief Length of the diagonal of the axis-aligned bounding box of the vertices that triangles
  * reference (0 without triangles): the length unit of the benchmark's metrics and of the
  * sampler's noise and hole sizes. */
double boundingBoxDiagonal (const IndexedMesh& mesh);

} // namespace numerics
} // namespace pcl_ext
