// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/vertex_welding.h>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <vector>

namespace pcl_ext {
namespace numerics {

IndexedMesh
weldVertices (const IndexedMesh& mesh, double tolerance, std::size_t* merged)
{
  IndexedMesh out;
  std::vector<int> remap (mesh.vertices.size ());
  // Boundary vertices: on an edge used by exactly one triangle (undirected count).
  std::vector<char> boundary (mesh.vertices.size (), 0);
  {
    std::unordered_map<std::uint64_t, int> uses;
    uses.reserve (3 * mesh.triangles.size ());
    auto key = [] (int a, int b) {
      return (static_cast<std::uint64_t> (std::min (a, b)) << 32) | static_cast<std::uint32_t> (std::max (a, b));
    };
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] != t[(k + 1) % 3])
          ++uses[key (t[k], t[(k + 1) % 3])];
    for (const auto& kv : uses)
      if (kv.second == 1)
        boundary[kv.first >> 32] = boundary[kv.first & 0xffffffffu] = 1;
  }
  auto keep = [&] (std::size_t v) {
    remap[v] = static_cast<int> (out.vertices.size ());
    out.vertices.push_back (mesh.vertices[v]);
  };
  if (!(tolerance > 0.0))
  {
    struct KeyHash
    {
      std::size_t operator() (const std::array<std::uint64_t, 3>& k) const
      {
        return static_cast<std::size_t> ((k[0] * 0x9E3779B97F4A7C15ull) ^ (k[1] * 0xC2B2AE3D27D4EB4Full) ^
                                         (k[2] * 0x165667B19E3779F9ull));
      }
    };
    std::unordered_map<std::array<std::uint64_t, 3>, int, KeyHash> index;
    index.reserve (mesh.vertices.size ());
    for (std::size_t v = 0; v < mesh.vertices.size (); ++v)
    {
      if (!boundary[v])
      {
        keep (v);
        continue;
      }
      std::array<std::uint64_t, 3> key;
      for (int k = 0; k < 3; ++k)
      {
        const double c = mesh.vertices[v][k] == 0.0 ? 0.0 : mesh.vertices[v][k]; // -0 == +0
        std::memcpy (&key[k], &c, sizeof (double));
      }
      auto it = index.emplace (key, static_cast<int> (out.vertices.size ()));
      if (it.second)
        out.vertices.push_back (mesh.vertices[v]);
      remap[v] = it.first->second;
    }
  }
  else
  {
    // Cells of side = tolerance: a kept vertex within tolerance is in one of the 27 cells around.
    struct CellHash
    {
      std::size_t operator() (const Eigen::Array3i& c) const
      {
        return static_cast<std::size_t> ((static_cast<std::uint64_t> (c[0]) * 73856093ull) ^
                                         (static_cast<std::uint64_t> (c[1]) * 19349663ull) ^
                                         (static_cast<std::uint64_t> (c[2]) * 83492791ull));
      }
    };
    struct CellEq
    {
      bool operator() (const Eigen::Array3i& a, const Eigen::Array3i& b) const { return (a == b).all (); }
    };
    Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
    for (const auto& p : mesh.vertices)
      lo = lo.cwiseMin (p);
    std::unordered_map<Eigen::Array3i, std::vector<int>, CellHash, CellEq> cells;
    cells.reserve (mesh.vertices.size ());
    const double t2 = tolerance * tolerance;
    for (std::size_t v = 0; v < mesh.vertices.size (); ++v)
    {
      if (!boundary[v])
      {
        keep (v);
        continue;
      }
      const Eigen::Vector3d& p = mesh.vertices[v];
      const Eigen::Array3i c = ((p - lo) / tolerance).array ().floor ().cast<int> ();
      int found = -1;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz)
          {
            auto it = cells.find (c + Eigen::Array3i (dx, dy, dz));
            if (it == cells.end ())
              continue;
            for (int k : it->second)
              if ((out.vertices[k] - p).squaredNorm () <= t2)
              {
                found = k;
                break;
              }
          }
      if (found < 0)
      {
        found = static_cast<int> (out.vertices.size ());
        out.vertices.push_back (p);
        cells[c].push_back (found);
      }
      remap[v] = found;
    }
  }
  out.triangles.reserve (mesh.triangles.size ());
  for (const auto& t : mesh.triangles)
    out.triangles.emplace_back (remap[t[0]], remap[t[1]], remap[t[2]]);
  if (merged)
    *merged = mesh.vertices.size () - out.vertices.size ();
  return out;
}

} // namespace numerics
} // namespace pcl_ext
