// SPDX-License-Identifier: BSD-3-Clause
// TVSpline's diagnostics of the result: unsupported components and the orientation check.
#include "tv_spline/diagnostics.h"

#include <pcl_ext/geometry/mesh_topology.h>

#include <pcl_ext/core/parallel.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pcl_ext {
namespace numerics {
namespace detail {

namespace {

/// Hash of a voxel coordinate, for std::unordered_map.
struct CoordHash
{
  std::size_t operator() (const openvdb::Coord& c) const
  {
    return static_cast<std::size_t> (c[0]) * 73856093u ^ static_cast<std::size_t> (c[1]) * 19349663u ^
           static_cast<std::size_t> (c[2]) * 83492791u;
  }
};

} // namespace

std::size_t
countUnsupported (const IndexedMesh& mesh, const std::vector<Eigen::Vector3d>& points, double distance,
                  std::size_t min_points, double min_fraction, std::vector<int>& label,
                  std::vector<char>& unsupported)
{
  const std::size_t n = labelComponents (mesh, label);
  std::vector<int> vertex_component (mesh.vertices.size (), -1);
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    for (int c = 0; c < 3; ++c)
      vertex_component[mesh.triangles[t][c]] = label[t];
  // Vertices hashed in cubes of side distance: a point's nearest vertex within distance lies in
  // the 27 cubes around it.
  auto key = [distance] (const Eigen::Vector3d& x) {
    return openvdb::Coord (static_cast<int> (std::floor (x.x () / distance)), static_cast<int> (std::floor (x.y () / distance)),
                           static_cast<int> (std::floor (x.z () / distance)));
  };
  std::unordered_map<openvdb::Coord, std::vector<int>, CoordHash> cells;
  for (std::size_t v = 0; v < mesh.vertices.size (); ++v)
    if (vertex_component[v] >= 0)
      cells[key (mesh.vertices[v])].push_back (static_cast<int> (v));
  std::vector<int> owner (points.size (), -1);
  const double near2 = distance * distance;
  detail::parallelFor (static_cast<long> (points.size ()), [&] (long i) {
    const openvdb::Coord c = key (points[i]);
    double best = near2;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const auto it = cells.find (c.offsetBy (dx, dy, dz));
          if (it == cells.end ())
            continue;
          for (int v : it->second)
          {
            const double d2 = (mesh.vertices[v] - points[i]).squaredNorm ();
            if (d2 <= best)
            {
              best = d2;
              owner[i] = vertex_component[v];
            }
          }
        }
  });
  std::vector<std::size_t> support (n, 0);
  for (int o : owner)
    if (o >= 0)
      ++support[static_cast<std::size_t> (o)];
  const std::size_t needed =
    std::max (min_points, static_cast<std::size_t> (std::ceil (min_fraction * static_cast<double> (points.size ()))));
  unsupported.assign (n, 0);
  for (std::size_t k = 0; k < n; ++k)
    unsupported[k] = support[k] < needed;
  return n;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
