// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/mesh_topology.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "geometry/union_find.h"

#include <tbb/parallel_sort.h>

namespace pcl_ext {
namespace numerics {

namespace {

using detail::UnionFind;

bool
degenerate (const Eigen::Vector3i& t)
{
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

} // namespace

std::size_t
labelComponents (const IndexedMesh& mesh, std::vector<int>& label)
{
  UnionFind uf (mesh.vertices.size ());
  for (const auto& t : mesh.triangles)
  {
    uf.unite (t[0], t[1]);
    uf.unite (t[1], t[2]);
  }
  // Labels by first appearance of each root (a vector per vertex, not a hash map per triangle).
  std::vector<int> root_label (mesh.vertices.size (), -1);
  int count = 0;
  label.assign (mesh.triangles.size (), -1);
  for (std::size_t i = 0; i < mesh.triangles.size (); ++i)
  {
    int& l = root_label[uf.find (mesh.triangles[i][0])];
    if (l < 0)
      l = count++;
    label[i] = l;
  }
  return static_cast<std::size_t> (count);
}

namespace {

/// chi of the triangles of \a mesh whose component (\a label) is not dropped (all without \a drop).
long
eulerOfKept (const IndexedMesh& mesh, const std::vector<int>* label, const std::vector<char>* drop)
{
  // Each undirected edge once, as (min, max) in 64 bits: sorted, the distinct keys are E.
  std::vector<std::uint64_t> keys;
  keys.reserve (3 * mesh.triangles.size ());
  std::vector<char> used (mesh.vertices.size (), 0);
  long faces = 0;
  for (std::size_t i = 0; i < mesh.triangles.size (); ++i)
  {
    const auto& t = mesh.triangles[i];
    if (degenerate (t) || (drop && (*drop)[(*label)[i]]))
      continue;
    ++faces;
    for (int k = 0; k < 3; ++k)
    {
      const int a = t[k], b = t[(k + 1) % 3];
      used[a] = 1;
      keys.push_back ((static_cast<std::uint64_t> (std::min (a, b)) << 32) | static_cast<std::uint32_t> (std::max (a, b)));
    }
  }
  tbb::parallel_sort (keys.begin (), keys.end ());
  const long edges = static_cast<long> (std::unique (keys.begin (), keys.end ()) - keys.begin ());
  const long vertices = static_cast<long> (std::count (used.begin (), used.end (), 1));
  return vertices - edges + faces;
}

/// Per component (labelComponents' labels, \a n of them): its bounding box is smaller than
/// \a extent along every axis.
std::vector<char>
smallComponents (const IndexedMesh& mesh, const std::vector<int>& label, std::size_t n, double extent)
{
  const double inf = std::numeric_limits<double>::infinity ();
  std::vector<Eigen::Vector3d> lo (n, Eigen::Vector3d::Constant (inf)), hi (n, Eigen::Vector3d::Constant (-inf));
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    for (int c = 0; c < 3; ++c)
    {
      const Eigen::Vector3d& v = mesh.vertices[mesh.triangles[t][c]];
      lo[label[t]] = lo[label[t]].cwiseMin (v);
      hi[label[t]] = hi[label[t]].cwiseMax (v);
    }
  std::vector<char> drop (n, 0);
  for (std::size_t k = 0; k < n; ++k)
    drop[k] = (hi[k] - lo[k]).maxCoeff () < extent;
  return drop;
}

} // namespace

long
eulerCharacteristic (const IndexedMesh& mesh)
{
  return eulerOfKept (mesh, nullptr, nullptr);
}

std::pair<std::size_t, long>
componentsAndEulerWithoutSmall (const IndexedMesh& mesh, double extent)
{
  std::vector<int> label;
  const std::size_t n = labelComponents (mesh, label);
  if (n <= 1) // removeSmallComponents keeps a single component, however small
    return {n, eulerOfKept (mesh, nullptr, nullptr)};
  const std::vector<char> drop = smallComponents (mesh, label, n, extent);
  const std::size_t kept = static_cast<std::size_t> (std::count (drop.begin (), drop.end (), 0));
  return {kept, eulerOfKept (mesh, &label, &drop)};
}

MeshTopology
analyzeMesh (const IndexedMesh& mesh)
{
  MeshTopology topo;
  const std::size_t nv = mesh.vertices.size ();
  // Directed half-edge counts keyed by (min, max) with orientation sign.
  struct EdgeUse { int forward = 0; int backward = 0; };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve (mesh.triangles.size () * 2);
  std::vector<char> used (nv, 0);
  std::vector<std::vector<int>> vertex_faces (nv);
  for (std::size_t f = 0; f < mesh.triangles.size (); ++f)
  {
    const auto& t = mesh.triangles[f];
    if (degenerate (t))
      continue;
    ++topo.faces;
    for (int k = 0; k < 3; ++k)
    {
      const int a = t[k], b = t[(k + 1) % 3];
      used[a] = 1;
      vertex_faces[a].push_back (static_cast<int> (f));
      const std::uint64_t key = (static_cast<std::uint64_t> (std::min (a, b)) << 32) |
                                static_cast<std::uint32_t> (std::max (a, b));
      auto& e = edges[key];
      (a < b ? e.forward : e.backward)++;
    }
    const Eigen::Vector3d& p0 = mesh.vertices[t[0]];
    const Eigen::Vector3d& p1 = mesh.vertices[t[1]];
    const Eigen::Vector3d& p2 = mesh.vertices[t[2]];
    topo.signed_volume += p0.dot (p1.cross (p2)) / 6.0;
    topo.area += 0.5 * (p1 - p0).cross (p2 - p0).norm ();
  }
  topo.edges = edges.size ();
  for (const auto& kv : edges)
  {
    const int n = kv.second.forward + kv.second.backward;
    if (n == 1)
      ++topo.boundary_edges;
    else if (n > 2)
      ++topo.non_manifold_edges;
    else if (kv.second.forward != 1)
      ++topo.inconsistent_edges;
  }
  // A vertex is manifold when its incident faces form a single fan: connect faces that share an
  // edge through the vertex and count the groups.
  for (std::size_t v = 0; v < nv; ++v)
  {
    if (!used[v])
      continue;
    ++topo.vertices;
    const auto& faces = vertex_faces[v];
    if (faces.size () < 2)
      continue;
    UnionFind uf (faces.size ());
    for (std::size_t i = 0; i < faces.size (); ++i)
      for (std::size_t j = i + 1; j < faces.size (); ++j)
      {
        const auto& ti = mesh.triangles[faces[i]];
        const auto& tj = mesh.triangles[faces[j]];
        int shared = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            if (ti[a] == tj[b] && ti[a] != static_cast<int> (v))
              ++shared;
        if (shared > 0)
          uf.unite (static_cast<int> (i), static_cast<int> (j));
      }
    int groups = 0;
    for (std::size_t i = 0; i < faces.size (); ++i)
      if (uf.find (static_cast<int> (i)) == static_cast<int> (i))
        ++groups;
    if (groups > 1)
      ++topo.non_manifold_vertices;
  }
  std::vector<int> label;
  IndexedMesh clean;
  clean.vertices = mesh.vertices;
  for (const auto& t : mesh.triangles)
    if (!degenerate (t))
      clean.triangles.push_back (t);
  topo.components = labelComponents (clean, label);
  topo.euler = static_cast<long> (topo.vertices) - static_cast<long> (topo.edges) +
               static_cast<long> (topo.faces);
  return topo;
}

std::size_t
removeComponents (IndexedMesh& mesh, const std::vector<int>& triangle_label, const std::vector<char>& drop,
                  IndexedMesh* removed_parts)
{
  std::size_t removed = 0;
  for (char d : drop)
    removed += d != 0;
  if (removed == 0 || triangle_label.size () != mesh.triangles.size ())
    return 0;
  std::vector<int> remap (mesh.vertices.size (), -1), removed_remap;
  if (removed_parts)
    removed_remap.assign (mesh.vertices.size (), -1);
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
  {
    if (drop[triangle_label[t]])
    {
      if (removed_parts)
      {
        Eigen::Vector3i tri;
        for (int c = 0; c < 3; ++c)
        {
          int& r = removed_remap[mesh.triangles[t][c]];
          if (r < 0)
          {
            r = static_cast<int> (removed_parts->vertices.size ());
            removed_parts->vertices.push_back (mesh.vertices[mesh.triangles[t][c]]);
          }
          tri[c] = r;
        }
        removed_parts->triangles.push_back (tri);
      }
      continue;
    }
    Eigen::Vector3i tri;
    for (int c = 0; c < 3; ++c)
    {
      int& r = remap[mesh.triangles[t][c]];
      if (r < 0)
      {
        r = static_cast<int> (vertices.size ());
        vertices.push_back (mesh.vertices[mesh.triangles[t][c]]);
      }
      tri[c] = r;
    }
    triangles.push_back (tri);
  }
  mesh.vertices = std::move (vertices);
  mesh.triangles = std::move (triangles);
  return removed;
}

namespace {

/// Remove the components \a select (label, count) -> drop flags picks, when there are several.
template <typename Select>
std::size_t
removeSelected (IndexedMesh& mesh, const Select& select, IndexedMesh* removed_parts = nullptr)
{
  std::vector<int> label;
  const std::size_t n = labelComponents (mesh, label);
  return n <= 1 ? 0 : removeComponents (mesh, label, select (label, n), removed_parts);
}

} // namespace

std::size_t
removeSmallComponents (IndexedMesh& mesh, double extent, IndexedMesh* removed_parts)
{
  return removeSelected (
      mesh, [&] (const std::vector<int>& label, std::size_t n) { return smallComponents (mesh, label, n, extent); },
      removed_parts);
}

std::vector<char>
thinCavities (const IndexedMesh& mesh, const std::vector<int>& triangle_label, std::size_t components, double thickness)
{
  std::vector<double> volume (components, 0.0), area (components, 0.0);
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
  {
    const Eigen::Vector3d& a = mesh.vertices[mesh.triangles[t][0]];
    const Eigen::Vector3d& b = mesh.vertices[mesh.triangles[t][1]];
    const Eigen::Vector3d& c = mesh.vertices[mesh.triangles[t][2]];
    volume[triangle_label[t]] += a.dot (b.cross (c)) / 6.0;
    area[triangle_label[t]] += 0.5 * (b - a).cross (c - a).norm ();
  }
  // A slab of thickness t between two faces of area A: V = A t, S = 2 A (plus its rim).
  std::vector<char> thin (components, 0);
  for (std::size_t k = 0; k < components; ++k)
    thin[k] = volume[k] < 0.0 && -2.0 * volume[k] < thickness * area[k];
  return thin;
}

std::size_t
removeThinCavities (IndexedMesh& mesh, double thickness)
{
  return removeSelected (mesh, [&] (const std::vector<int>& label, std::size_t n) {
    return thinCavities (mesh, label, n, thickness);
  });
}

double
boundingBoxDiagonal (const IndexedMesh& mesh)
{
  Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
  Eigen::Vector3d hi = -lo;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
    {
      lo = lo.cwiseMin (mesh.vertices[t[k]]);
      hi = hi.cwiseMax (mesh.vertices[t[k]]);
    }
  return mesh.triangles.empty () ? 0.0 : (hi - lo).norm ();
}

} // namespace numerics
} // namespace pcl_ext
