// SPDX-License-Identifier: BSD-3-Clause
// Cutting the handles a field grew through space its samples say is outside (handle_carving.h).
#include <pcl_ext/grid/handle_carving.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/grid/implicit_field.h>

#include "geometry/union_find.h"

#include <Eigen/Geometry>

#include <openvdb/tools/Morphology.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace pcl_ext {
namespace numerics {

namespace {

using openvdb::Coord;

/// A mesh vertex within this many voxels of a changed voxel (along every axis) may change.
constexpr double kAffectedVoxels = 2.0;
/// The region's box is remeshed with this margin: the affected vertices, the seam one cell
/// further and the ambiguity resolution of their cells stay clear of the box's faces.
constexpr int kBoxMarginVoxels = 6;
/// A region that cuts no handle (or fewer than it could) is tried grown by up to this many layers.
constexpr int kGrowLayers = 2;
/// eraseComponentsFromGrid leaves a component whose box holds more voxels than this.
constexpr std::int64_t kMaxEraseVoxels = 64 << 20;

std::uint64_t
key (const Coord& c)
{
  constexpr std::int64_t kOffset = 1 << 20;
  return (static_cast<std::uint64_t> (c[0] + kOffset) << 42) | (static_cast<std::uint64_t> (c[1] + kOffset) << 21) |
         static_cast<std::uint64_t> (c[2] + kOffset);
}

/// A vertex position as the three floats volumeToMesh computed (both meshes convert them alike).
struct PositionKey
{
  std::uint32_t x, y, z;
  bool operator== (const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash
{
  std::size_t operator() (const PositionKey& k) const
  {
    return (static_cast<std::size_t> (k.x) * 73856093u) ^ (static_cast<std::size_t> (k.y) * 19349663u) ^
           (static_cast<std::size_t> (k.z) * 83492791u);
  }
};
PositionKey
positionKey (const Eigen::Vector3d& p)
{
  PositionKey k;
  const float f[3] = {static_cast<float> (p.x ()), static_cast<float> (p.y ()), static_cast<float> (p.z ())};
  std::memcpy (&k.x, &f[0], 4);
  std::memcpy (&k.y, &f[1], 4);
  std::memcpy (&k.z, &f[2], 4);
  return k;
}

/// chi = V - E + F of a set of triangles (their vertices and undirected edges).
long
eulerOf (const std::vector<Eigen::Vector3i>& faces)
{
  std::vector<int> verts;
  std::vector<std::uint64_t> edges;
  long f = 0;
  for (const Eigen::Vector3i& t : faces)
  {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      continue;
    ++f;
    for (int a = 0; a < 3; ++a)
    {
      verts.push_back (t[a]);
      const auto u = static_cast<std::uint32_t> (t[a]), v = static_cast<std::uint32_t> (t[(a + 1) % 3]);
      edges.push_back ((static_cast<std::uint64_t> (std::min (u, v)) << 32) | std::max (u, v));
    }
  }
  std::sort (verts.begin (), verts.end ());
  std::sort (edges.begin (), edges.end ());
  const long v = std::unique (verts.begin (), verts.end ()) - verts.begin ();
  const long e = std::unique (edges.begin (), edges.end ()) - edges.begin ();
  return v - e + f;
}

/// The directed edges of \a faces used once (the set's boundary), sorted.
std::vector<std::pair<int, int>>
boundaryOf (const std::vector<Eigen::Vector3i>& faces)
{
  std::vector<std::pair<int, int>> directed;
  for (const Eigen::Vector3i& t : faces)
    for (int a = 0; a < 3; ++a)
      directed.emplace_back (t[a], t[(a + 1) % 3]);
  std::sort (directed.begin (), directed.end ());
  // An edge is interior when its reverse is in the set too.
  std::vector<std::pair<int, int>> boundary;
  for (const auto& e : directed)
    if (!std::binary_search (directed.begin (), directed.end (), std::make_pair (e.second, e.first)))
      boundary.push_back (e);
  return boundary;
}

/// Vertices by blocks of kBucket voxels and the triangles around each vertex (rebuilt after each
/// change of the mesh: changes are few).
struct MeshIndex
{
  static constexpr int kBucket = 8;
  std::unordered_map<std::uint64_t, std::vector<int>> buckets;
  std::vector<int> offsets, faces;

  void build (const IndexedMesh& mesh, const std::vector<char>& deleted, const openvdb::math::Transform& xf)
  {
    buckets.clear ();
    for (std::size_t i = 0; i < mesh.vertices.size (); ++i)
    {
      const Eigen::Vector3d& p = mesh.vertices[i];
      const Coord c = Coord::floor (xf.worldToIndex (openvdb::Vec3d (p.x (), p.y (), p.z ())) / kBucket);
      buckets[key (c)].push_back (static_cast<int> (i));
    }
    offsets.assign (mesh.vertices.size () + 1, 0);
    for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
      if (!deleted[t])
        for (int a = 0; a < 3; ++a)
          ++offsets[mesh.triangles[t][a] + 1];
    for (std::size_t i = 0; i < mesh.vertices.size (); ++i)
      offsets[i + 1] += offsets[i];
    faces.assign (offsets.back (), 0);
    std::vector<int> fill (offsets.begin (), offsets.end () - 1);
    for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
      if (!deleted[t])
        for (int a = 0; a < 3; ++a)
          faces[fill[mesh.triangles[t][a]]++] = static_cast<int> (t);
  }

  /// The vertices in the buckets that overlap the index box [lo, hi].
  template <typename F> void forVertices (const Coord& lo, const Coord& hi, const F& f) const
  {
    const Coord blo (lo[0] >> 3, lo[1] >> 3, lo[2] >> 3), bhi (hi[0] >> 3, hi[1] >> 3, hi[2] >> 3);
    static_assert (kBucket == 8, "the shifts above divide by kBucket");
    for (int x = blo[0]; x <= bhi[0]; ++x)
      for (int y = blo[1]; y <= bhi[1]; ++y)
        for (int z = blo[2]; z <= bhi[2]; ++z)
        {
          const auto it = buckets.find (key (Coord (x, y, z)));
          if (it != buckets.end ())
            for (int v : it->second)
              f (v);
        }
  }
};

/// Connected components (through shared vertices) of the mesh's faces not \a deleted and not in
/// \a replaced (sorted), plus \a added_faces (their new vertices numbered from mesh.vertices.size ()).
std::size_t
componentsAfter (const IndexedMesh& mesh, const std::vector<char>& deleted, const std::vector<int>& replaced,
                 const std::vector<Eigen::Vector3i>& added_faces, std::size_t added_vertices)
{
  const std::size_t n = mesh.vertices.size () + added_vertices;
  detail::UnionFind uf (n);
  std::vector<char> used (n, 0);
  auto take = [&] (const Eigen::Vector3i& t) {
    for (int a = 0; a < 3; ++a)
      used[t[a]] = 1;
    uf.unite (t[0], t[1]);
    uf.unite (t[0], t[2]);
  };
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    if (!deleted[t] && !std::binary_search (replaced.begin (), replaced.end (), static_cast<int> (t)))
      take (mesh.triangles[t]);
  for (const Eigen::Vector3i& t : added_faces)
    take (t);
  std::size_t count = 0;
  for (std::size_t v = 0; v < n; ++v)
    count += used[v] && uf.find (static_cast<int> (v)) == static_cast<int> (v);
  return count;
}

struct SavedVoxel
{
  Coord c;
  float value;
  bool on;
};

void
restore (openvdb::FloatGrid::Accessor& acc, const std::vector<SavedVoxel>& saved)
{
  for (auto it = saved.rbegin (); it != saved.rend (); ++it)
  {
    if (it->on)
      acc.setValueOn (it->c, it->value);
    else
      acc.setValueOff (it->c, it->value);
  }
}

} // namespace

std::size_t
eraseComponentsFromGrid (openvdb::FloatGrid& grid, const IndexedMesh& removed)
{
  if (removed.empty ())
    return 0;
  const openvdb::math::Transform& xf = grid.transform ();
  const float bg = grid.background ();
  std::vector<int> label;
  const std::size_t n = labelComponents (removed, label);
  std::vector<double> volume (n, 0.0);
  std::vector<std::vector<int>> faces (n);
  for (std::size_t t = 0; t < removed.triangles.size (); ++t)
  {
    const Eigen::Vector3i& f = removed.triangles[t];
    volume[label[t]] += removed.vertices[f[0]].dot (removed.vertices[f[1]].cross (removed.vertices[f[2]])) / 6.0;
    faces[label[t]].push_back (static_cast<int> (t));
  }
  std::vector<Eigen::Vector3d> index_vertices (removed.vertices.size ());
  for (std::size_t v = 0; v < removed.vertices.size (); ++v)
  {
    const openvdb::Vec3d q = xf.worldToIndex (openvdb::Vec3d (removed.vertices[v].x (), removed.vertices[v].y (), removed.vertices[v].z ()));
    index_vertices[v] = Eigen::Vector3d (q.x (), q.y (), q.z ());
  }
  std::unordered_set<std::uint64_t> removed_cells;
  for (const Eigen::Vector3d& q : index_vertices)
    removed_cells.insert (key (Coord::floor (openvdb::Vec3d (q.x (), q.y (), q.z ()))));
  // Vertical rays a hair off the voxel centres' lines (the mesh's vertices can lie on them).
  constexpr double kRayX = 1.37e-4, kRayY = 2.91e-4;
  openvdb::FloatGrid::Accessor acc = grid.getAccessor ();
  std::size_t erased = 0;
  for (std::size_t k = 0; k < n; ++k)
  {
    // Outward-oriented: a blob (positive volume) encloses inside voxels, a void outside ones.
    const bool blob = volume[k] > 0.0;
    Coord lo (std::numeric_limits<int>::max ()), hi (std::numeric_limits<int>::min ());
    for (int t : faces[k])
      for (int a = 0; a < 3; ++a)
      {
        const Eigen::Vector3d& q = index_vertices[removed.triangles[t][a]];
        lo.minComponent (Coord::floor (openvdb::Vec3d (q.x (), q.y (), q.z ())));
        hi.maxComponent (Coord::floor (openvdb::Vec3d (q.x (), q.y (), q.z ())).offsetBy (1));
      }
    const std::int64_t nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
    if (nx * ny * nz > kMaxEraseVoxels)
      continue;
    // Where each column's ray crosses the component (parity: inside the closed surface).
    std::vector<std::vector<double>> crossings (static_cast<std::size_t> (nx * ny));
    for (int t : faces[k])
    {
      const Eigen::Vector3d& p0 = index_vertices[removed.triangles[t][0]];
      const Eigen::Vector3d& p1 = index_vertices[removed.triangles[t][1]];
      const Eigen::Vector3d& p2 = index_vertices[removed.triangles[t][2]];
      const double det = (p1.x () - p0.x ()) * (p2.y () - p0.y ()) - (p2.x () - p0.x ()) * (p1.y () - p0.y ());
      if (det == 0.0)
        continue; // parallel to the rays
      const int x0 = static_cast<int> (std::ceil (std::min ({p0.x (), p1.x (), p2.x ()}) - kRayX));
      const int x1 = static_cast<int> (std::floor (std::max ({p0.x (), p1.x (), p2.x ()}) - kRayX));
      const int y0 = static_cast<int> (std::ceil (std::min ({p0.y (), p1.y (), p2.y ()}) - kRayY));
      const int y1 = static_cast<int> (std::floor (std::max ({p0.y (), p1.y (), p2.y ()}) - kRayY));
      for (int x = x0; x <= x1; ++x)
        for (int y = y0; y <= y1; ++y)
        {
          const double rx = x + kRayX - p0.x (), ry = y + kRayY - p0.y ();
          const double u = (rx * (p2.y () - p0.y ()) - ry * (p2.x () - p0.x ())) / det;
          const double v = (ry * (p1.x () - p0.x ()) - rx * (p1.y () - p0.y ())) / det;
          if (u < 0.0 || v < 0.0 || u + v > 1.0)
            continue;
          crossings[static_cast<std::size_t> ((x - lo[0]) * ny + (y - lo[1]))].push_back (p0.z () + u * (p1.z () - p0.z ()) + v * (p2.z () - p0.z ()));
        }
    }
    for (auto& c : crossings)
      std::sort (c.begin (), c.end ());
    auto within = [&] (const Coord& c) {
      if (c[0] < lo[0] || c[1] < lo[1] || c[2] < lo[2] || c[0] > hi[0] || c[1] > hi[1] || c[2] > hi[2])
        return false;
      const auto& z = crossings[static_cast<std::size_t> ((c[0] - lo[0]) * ny + (c[1] - lo[1]))];
      const auto above = z.end () - std::upper_bound (z.begin (), z.end (), static_cast<double> (c[2]));
      return (above & 1) != 0;
    };
    // The voxels of the enclosed sign inside the surface, 6-connected from those at its vertices'
    // cells.
    // (A voxel exactly on the surface, f = 0, is on its outer side by sign and on neither by parity.)
    auto enclosed = [&] (const Coord& c) {
      const float f = acc.getValue (c);
      return (f < 0.0f) == blob && (f == 0.0f || within (c));
    };
    std::vector<Coord> queue;
    std::unordered_set<std::uint64_t> seen;
    for (int t : faces[k])
      for (int a = 0; a < 3; ++a)
      {
        const Eigen::Vector3d& q = index_vertices[removed.triangles[t][a]];
        const Coord b = Coord::floor (openvdb::Vec3d (q.x (), q.y (), q.z ()));
        for (int d = 0; d < 8; ++d)
        {
          const Coord c = b.offsetBy (d >> 2, (d >> 1) & 1, d & 1);
          if (!seen.count (key (c)) && enclosed (c))
          {
            seen.insert (key (c));
            queue.push_back (c);
          }
        }
      }
    static const Coord kSteps[6] = {Coord (1, 0, 0), Coord (-1, 0, 0), Coord (0, 1, 0),
                                    Coord (0, -1, 0), Coord (0, 0, 1), Coord (0, 0, -1)};
    for (std::size_t q = 0; q < queue.size (); ++q)
      for (const Coord& step : kSteps)
      {
        const Coord d = queue[q] + step;
        if (!seen.count (key (d)) && enclosed (d))
        {
          seen.insert (key (d));
          queue.push_back (d);
        }
      }
    // A region a kept surface bounds too (the gap between a removed shell and the kept part it
    // surrounds) is left as it is. A sign change of the region is a removed surface's where one of
    // the four cells around the changing edge holds a removed vertex.
    bool foreign = false;
    for (std::size_t q = 0; q < queue.size () && !foreign; ++q)
      for (int axis = 0; axis < 3 && !foreign; ++axis)
        for (int dir = -1; dir <= 1 && !foreign; dir += 2)
        {
          Coord d = queue[q];
          d[axis] += dir;
          if ((acc.getValue (d) < 0.0f) == blob)
            continue; // no sign change
          Coord edge_lo = queue[q];
          edge_lo[axis] = std::min (queue[q][axis], d[axis]);
          const int u = (axis + 1) % 3, w = (axis + 2) % 3;
          bool own = false;
          for (int c = 0; c < 4 && !own; ++c)
          {
            Coord cell = edge_lo;
            cell[u] -= c & 1;
            cell[w] -= c >> 1;
            own = removed_cells.count (key (cell)) > 0;
          }
          foreign = !own;
        }
    if (queue.empty () || foreign)
      continue;
    for (const Coord& c : queue)
      acc.setValueOff (c, blob ? bg : -bg);
    ++erased;
  }
  return erased;
}

HandleCarvingResult
carveUnsupportedHandles (openvdb::FloatGrid& grid, IndexedMesh& mesh, const std::vector<Eigen::Vector3d>& points,
                         const std::vector<Eigen::Vector3d>& normals, const NeighborSearch& search,
                         const HandleCarvingParameters& prm)
{
  HandleCarvingResult out;
  out.carved_vertex.assign (mesh.vertices.size (), 0);
  if (mesh.empty () || points.empty () || normals.size () != points.size () || prm.neighbours < 1)
    return out;
  const openvdb::math::Transform& xf = grid.transform ();
  const double voxel = xf.voxelSize ()[0];
  const float bg = grid.background ();
  auto toIndex = [&] (const Eigen::Vector3d& p) { return xf.worldToIndex (openvdb::Vec3d (p.x (), p.y (), p.z ())); };
  auto centre = [&] (const Coord& c) {
    const openvdb::Vec3d w = xf.indexToWorld (c);
    return Eigen::Vector3d (w.x (), w.y (), w.z ());
  };

  // 1. Unsupported vertices: no sample in the cube of +-n voxels around the vertex's voxel.
  openvdb::MaskGrid::Ptr mask = openvdb::MaskGrid::create ();
  mask->setTransform (xf.copy ());
  {
    auto acc = mask->getAccessor ();
    for (const Eigen::Vector3d& p : points)
      acc.setValueOn (Coord::round (toIndex (p)));
  }
  const int n = std::max (0, static_cast<int> (std::lround (prm.unsupported_distance / voxel)));
  if (n > 0)
    openvdb::tools::dilateActiveValues (mask->tree (), n, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
  const long nv = static_cast<long> (mesh.vertices.size ());
  std::vector<char> unsupported (nv, 0);
  detail::parallelChunks (nv, 4096, [&] (long b, long e) {
    auto acc = mask->getConstAccessor ();
    for (long i = b; i < e; ++i)
      unsupported[i] = !acc.isValueOn (Coord::round (toIndex (mesh.vertices[i])));
  });
  out.unsupported_vertices = static_cast<std::size_t> (std::count (unsupported.begin (), unsupported.end (), 1));
  mask.reset ();
  if (out.unsupported_vertices == 0)
    return out;

  // 2. Seeds: the inside corners of the cells holding unsupported vertices.
  openvdb::FloatGrid::Accessor gacc = grid.getAccessor ();
  std::vector<Coord> seeds;
  {
    std::unordered_set<std::uint64_t> seen;
    for (long i = 0; i < nv; ++i)
      if (unsupported[i])
      {
        const Coord b = Coord::floor (toIndex (mesh.vertices[i]));
        for (int dx = 0; dx < 2; ++dx)
          for (int dy = 0; dy < 2; ++dy)
            for (int dz = 0; dz < 2; ++dz)
            {
              const Coord c = b.offsetBy (dx, dy, dz);
              if (gacc.getValue (c) < 0.0f && seen.insert (key (c)).second)
                seeds.push_back (c);
            }
      }
  }

  // The samples' side of a voxel: the mean signed distance to its nearest samples' tangent planes
  // (NaN: no sample within reach). Cached.
  std::unordered_map<std::uint64_t, float> side_cache;
  std::vector<int> idx;
  std::vector<double> sqd;
  std::size_t tested = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  auto side = [&] (const Coord& c) -> float {
    const auto it = side_cache.find (key (c));
    if (it != side_cache.end ())
      return it->second;
    ++tested;
    const Eigen::Vector3d x = centre (c);
    search.knn (x, prm.neighbours, idx, sqd);
    float s = nan;
    if (!idx.empty () && sqd[0] <= prm.reach * prm.reach)
    {
      double sum = 0.0;
      for (int j : idx)
        sum += (x - points[j]).dot (normals[j]);
      s = static_cast<float> (sum / idx.size ());
    }
    side_cache.emplace (key (c), s);
    return s;
  };
  auto passes = [&] (const Coord& c) { return gacc.getValue (c) < 0.0f && side (c) > prm.margin; };
  // A carved voxel's value: its distance outside by the samples, at least a quarter voxel (a grown
  // voxel's may be negative), at most the band.
  auto carvedValue = [&] (const Coord& c) {
    const float s = side (c);
    return std::min (bg, std::max (std::isnan (s) ? bg : s, static_cast<float> (0.25 * voxel)));
  };

  // 3. Regions: 26-connected voxels inside the field and outside by the samples, from the seeds
  // (a bridge one or two voxels thick can run diagonally: marching cubes joins such voxels).
  struct Region
  {
    std::vector<Coord> voxels;
    bool too_large = false;
  };
  std::vector<Region> regions;
  {
    std::unordered_set<std::uint64_t> taken;
    for (const Coord& s : seeds)
    {
      if (tested >= prm.max_tested_voxels)
        break;
      if (taken.count (key (s)) || !passes (s))
        continue;
      Region r;
      std::deque<Coord> queue {s};
      taken.insert (key (s));
      while (!queue.empty () && tested < prm.max_tested_voxels)
      {
        const Coord c = queue.front ();
        queue.pop_front ();
        r.voxels.push_back (c);
        if (r.voxels.size () > prm.max_region_voxels)
        {
          r.too_large = true;
          break;
        }
        for (int step = 0; step < 27; ++step)
        {
          if (step == 13)
            continue; // c itself
          const Coord d = c.offsetBy (step / 9 - 1, step / 3 % 3 - 1, step % 3 - 1);
          if (!taken.count (key (d)) && passes (d))
          {
            taken.insert (key (d));
            queue.push_back (d);
          }
        }
      }
      r.too_large = r.too_large || !queue.empty ();
      regions.push_back (std::move (r));
    }
  }
  out.regions = regions.size ();
  if (regions.empty ())
    return out;

  // 4. Each region carved, the mesh rebuilt around it, kept when chi rises.
  std::vector<char> deleted (mesh.triangles.size (), 0);
  MeshIndex index;
  index.build (mesh, deleted, xf);
  const std::size_t original_vertices = mesh.vertices.size ();
  const std::size_t components = componentsAfter (mesh, deleted, {}, {}, 0);
  // One trial: the voxels set outside, the mesh rebuilt around them, the grid put back.
  struct Attempt
  {
    bool ok = false;
    long gain = 0;
    std::vector<int> old_faces;               // replaced (old numbering)
    std::vector<Eigen::Vector3i> new_faces;   // old numbering, new vertices from mesh.vertices.size ()
    std::vector<Eigen::Vector3d> added;       // the new vertices, in that order
  };
  auto attempt = [&] (const std::vector<Coord>& voxels, Attempt& at) {
    at = Attempt ();
    Coord lo = voxels.front (), hi = lo;
    std::unordered_set<std::uint64_t> carved;
    for (const Coord& c : voxels)
    {
      lo.minComponent (c);
      hi.maxComponent (c);
      carved.insert (key (c));
    }
    std::vector<SavedVoxel> saved;
    saved.reserve (voxels.size ());
    for (const Coord& c : voxels)
    {
      float v;
      const bool on = gacc.probeValue (c, v);
      saved.push_back ({c, v, on});
      gacc.setValueOn (c, carvedValue (c));
    }
    // A vertex is affected when a carved voxel is a corner of its cell or of a cell next to it
    // (within two voxels along every axis, with slack: volumeToMesh resolves an ambiguous face of
    // a cell by its neighbour's signs): elsewhere both meshings agree.
    auto affected = [&] (const Eigen::Vector3d& p) {
      const openvdb::Vec3d q = toIndex (p);
      int a0[3], a1[3];
      for (int a = 0; a < 3; ++a)
      {
        a0[a] = static_cast<int> (std::ceil (q[a] - kAffectedVoxels - 1e-6));
        a1[a] = static_cast<int> (std::floor (q[a] + kAffectedVoxels + 1e-6));
      }
      for (int x = a0[0]; x <= a1[0]; ++x)
        for (int y = a0[1]; y <= a1[1]; ++y)
          for (int z = a0[2]; z <= a1[2]; ++z)
            if (carved.count (key (Coord (x, y, z))))
              return true;
      return false;
    };
    // The new mesh of the region's box, far enough out that the box's own faces (background
    // outside it) change no face that an affected vertex or the seam uses.
    const Coord blo = lo.offsetBy (-kBoxMarginVoxels), bhi = hi.offsetBy (kBoxMarginVoxels);
    openvdb::FloatGrid::Ptr sub = openvdb::FloatGrid::create (bg);
    sub->setTransform (xf.copy ());
    sub->setGridClass (openvdb::GRID_LEVEL_SET);
    {
      auto sacc = sub->getAccessor ();
      for (int x = blo[0]; x <= bhi[0]; ++x)
        for (int y = blo[1]; y <= bhi[1]; ++y)
          for (int z = blo[2]; z <= bhi[2]; ++z)
          {
            const Coord c (x, y, z);
            float v;
            if (gacc.probeValue (c, v))
              sacc.setValueOn (c, v);
            else if (v != bg)
              sacc.setValueOff (c, v);
          }
    }
    restore (gacc, saved);
    IndexedMesh local;
    meshNarrowBand (*sub, local);
    std::vector<char> local_affected (local.vertices.size ());
    for (std::size_t i = 0; i < local.vertices.size (); ++i)
      local_affected[i] = affected (local.vertices[i]);
    // The old mesh's faces there, and its vertices by position for the seam.
    std::unordered_map<PositionKey, int, PositionHash> old_at;
    index.forVertices (blo, bhi, [&] (int v) {
      old_at.emplace (positionKey (mesh.vertices[v]), v);
      if (affected (mesh.vertices[v]))
        for (int k = index.offsets[v]; k < index.offsets[v + 1]; ++k)
          at.old_faces.push_back (index.faces[k]);
    });
    std::sort (at.old_faces.begin (), at.old_faces.end ());
    at.old_faces.erase (std::unique (at.old_faces.begin (), at.old_faces.end ()), at.old_faces.end ());
    std::vector<Eigen::Vector3i> old_set;
    old_set.reserve (at.old_faces.size ());
    for (int t : at.old_faces)
      old_set.push_back (mesh.triangles[t]);
    // The new mesh's unaffected vertices are the old mesh's (same cells, same values, same
    // position), except on the parts the old mesh had removed (small bubbles, unsupported
    // sheets): a component of the new mesh with no vertex in the old one is such a part (or a
    // new bubble the carve left), dropped when it is small, otherwise the trial fails.
    std::vector<int> map (local.vertices.size (), -1);
    for (std::size_t i = 0; i < local.vertices.size (); ++i)
      if (!local_affected[i])
      {
        const auto it = old_at.find (positionKey (local.vertices[i]));
        if (it != old_at.end ())
          map[i] = it->second;
      }
    std::vector<int> label;
    const std::size_t parts = labelComponents (local, label);
    std::vector<char> attached (parts, 0);
    std::vector<Eigen::Vector3d> part_lo (parts, Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ())),
        part_hi (parts, Eigen::Vector3d::Constant (-std::numeric_limits<double>::infinity ()));
    for (std::size_t t = 0; t < local.triangles.size (); ++t)
      for (int a = 0; a < 3; ++a)
      {
        const int v = local.triangles[t][a];
        attached[label[t]] = attached[label[t]] || map[v] >= 0;
        part_lo[label[t]] = part_lo[label[t]].cwiseMin (local.vertices[v]);
        part_hi[label[t]] = part_hi[label[t]].cwiseMax (local.vertices[v]);
      }
    bool ok = true;
    int next = static_cast<int> (mesh.vertices.size ());
    for (std::size_t t = 0; t < local.triangles.size () && ok; ++t)
    {
      Eigen::Vector3i f = local.triangles[t];
      if (!(local_affected[f[0]] || local_affected[f[1]] || local_affected[f[2]]))
        continue;
      if (!attached[label[t]])
      {
        ok = (part_hi[label[t]] - part_lo[label[t]]).maxCoeff () < prm.small_extent;
        continue;
      }
      for (int a = 0; a < 3 && ok; ++a)
      {
        int& m = map[f[a]];
        if (m < 0)
        {
          if (local_affected[f[a]])
          {
            m = next++;
            at.added.push_back (local.vertices[f[a]]);
          }
          else
            ok = false; // the seam is not the old mesh's
        }
        f[a] = m;
      }
      at.new_faces.push_back (f);
    }
    // Usable when the rebuilt part closes onto the same seam (same boundary edges, same
    // direction: watertight, oriented); it cuts handles when chi rises.
    at.ok = ok && boundaryOf (old_set) == boundaryOf (at.new_faces);
    at.gain = at.ok ? eulerOf (at.new_faces) - eulerOf (old_set) : 0;
  };
  for (const Region& r : regions)
  {
    if (r.too_large || r.voxels.empty ())
      continue;
    // The region, then grown by up to kGrowLayers layers of inside voxels the samples put at most
    // grow_tolerance inside (where a bridge meets a wall the tangent planes of both sides
    // disagree): the first trial that cuts more handles than the one before is taken.
    std::vector<Coord> voxels = r.voxels, best_voxels;
    Attempt best, trial;
    std::unordered_set<std::uint64_t> in;
    for (const Coord& c : voxels)
      in.insert (key (c));
    for (int layer = 0; layer <= kGrowLayers; ++layer)
    {
      if (layer > 0)
      {
        const std::size_t before = voxels.size ();
        for (std::size_t i = 0; i < before; ++i)
          for (int step = 0; step < 27; ++step)
          {
            const Coord d = voxels[i].offsetBy (step / 9 - 1, step / 3 % 3 - 1, step % 3 - 1);
            if (in.count (key (d)) || !(gacc.getValue (d) < 0.0f))
              continue;
            const float sd = side (d);
            if (sd > -prm.grow_tolerance)
            {
              in.insert (key (d));
              voxels.push_back (d);
            }
          }
        if (voxels.size () == before || voxels.size () > prm.max_region_voxels)
          break;
      }
      attempt (voxels, trial);
      if (!(trial.ok && trial.gain >= 2 && trial.gain > best.gain))
        continue;
      // A cut that splits a component off is not a handle's (a bridge between two parts, or a
      // part cut off at both ends): refused.
      if (componentsAfter (mesh, deleted, trial.old_faces, trial.new_faces, trial.added.size ()) > components)
      {
        ++out.split_refused;
        continue;
      }
      best = std::move (trial);
      best_voxels = voxels;
    }
    if (best.gain < 2)
      continue;
    // Applied: the voxels set outside for good, the faces replaced.
    for (const Coord& c : best_voxels)
      gacc.setValueOn (c, carvedValue (c));
    for (const Eigen::Vector3d& v : best.added)
    {
      mesh.vertices.push_back (v);
      out.carved_vertex.push_back (1);
    }
    for (int t : best.old_faces)
      deleted[t] = 1;
    for (const Eigen::Vector3i& t : best.new_faces)
    {
      mesh.triangles.push_back (t);
      deleted.push_back (0);
    }
    ++out.carved_regions;
    out.handles_removed += best.gain / 2;
    out.carved_voxels += best_voxels.size ();
    index.build (mesh, deleted, xf);
  }
  if (out.carved_regions == 0)
    return out;

  // 5. The mesh without the replaced faces and the vertices no face uses any more.
  {
    std::vector<int> remap (mesh.vertices.size (), -1);
    std::vector<Eigen::Vector3i> triangles;
    triangles.reserve (mesh.triangles.size ());
    for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
      if (!deleted[t])
        triangles.push_back (mesh.triangles[t]);
    std::vector<Eigen::Vector3d> vertices;
    std::vector<char> carved_vertex;
    for (Eigen::Vector3i& t : triangles)
      for (int a = 0; a < 3; ++a)
      {
        int& m = remap[t[a]];
        if (m < 0)
        {
          m = static_cast<int> (vertices.size ());
          vertices.push_back (mesh.vertices[t[a]]);
          carved_vertex.push_back (static_cast<std::size_t> (t[a]) >= original_vertices ? 1 : 0);
        }
        t[a] = m;
      }
    mesh.vertices.swap (vertices);
    mesh.triangles.swap (triangles);
    out.carved_vertex.swap (carved_vertex);
  }
  return out;
}

} // namespace numerics
} // namespace pcl_ext
