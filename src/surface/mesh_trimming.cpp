// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/mesh_trimming.h>

#include <pcl_ext/core/parallel.h>

#include "geometry/union_find.h"
#include <pcl_ext/geometry/point_index.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <utility>

namespace pcl_ext {

namespace {

using numerics::detail::UnionFind;


/** The record of a vertex on the edge (a, b) at t in [0, 1] from a: FLOAT32 / FLOAT64 fields
  * interpolated (PCL's packed rgb / rgba per channel), other types taken from the nearer end. */
void
interpolateRecord (const pcl::PCLPointCloud2& cloud, const std::uint8_t* a, const std::uint8_t* b, double t,
                   std::uint8_t* out)
{
  std::memcpy (out, t < 0.5 ? a : b, cloud.point_step);
  for (const auto& f : cloud.fields)
  {
    if (f.count != 1 || static_cast<std::size_t> (f.offset) + pcl::getFieldSize (f.datatype) > cloud.point_step)
      continue;
    if ((f.name == "rgb" || f.name == "rgba") && pcl::getFieldSize (f.datatype) == 4)
    {
      std::uint32_t pa, pb, r = 0;
      std::memcpy (&pa, a + f.offset, 4);
      std::memcpy (&pb, b + f.offset, 4);
      for (int s = 24; s >= 0; s -= 8)
        r = (r << 8) | static_cast<std::uint32_t> (std::lround ((1.0 - t) * ((pa >> s) & 0xffu) + t * ((pb >> s) & 0xffu)));
      std::memcpy (out + f.offset, &r, 4);
    }
    else if (f.datatype == pcl::PCLPointField::FLOAT32)
    {
      float va, vb;
      std::memcpy (&va, a + f.offset, 4);
      std::memcpy (&vb, b + f.offset, 4);
      const float v = static_cast<float> ((1.0 - t) * va + t * vb);
      std::memcpy (out + f.offset, &v, 4);
    }
    else if (f.datatype == pcl::PCLPointField::FLOAT64)
    {
      double va, vb;
      std::memcpy (&va, a + f.offset, 8);
      std::memcpy (&vb, b + f.offset, 8);
      const double v = (1.0 - t) * va + t * vb;
      std::memcpy (out + f.offset, &v, 8);
    }
  }
}

} // namespace

double
defaultTrimDistance (const std::vector<Eigen::Vector3d>& samples)
{
  if (samples.size () < 2)
    return 0.0;
  const numerics::PointIndex tree (samples);
  std::vector<double> nn (samples.size ());
  numerics::detail::parallelFor (static_cast<long> (samples.size ()), [&] (long i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    tree.knn (samples[i], 2, idx, d2);
    nn[i] = d2.size () == 2 ? std::sqrt (d2[1]) : 0.0;
  });
  // Repeated points are no spacing.
  nn.erase (std::remove_if (nn.begin (), nn.end (), [] (double d) { return !(d > 0.0); }), nn.end ());
  if (nn.empty ())
    return 0.0;
  auto mid = nn.begin () + static_cast<std::ptrdiff_t> (nn.size () / 2);
  std::nth_element (nn.begin (), mid, nn.end ());
  return kTrimSpacings * *mid;
}

numerics::Status
trimMesh (const std::vector<Eigen::Vector3d>& samples, const TrimOptions& opt, pcl::PolygonMesh& mesh, TrimResult* result)
{
  using numerics::Status;
  TrimResult res;
  if (samples.empty ())
    return Status::failure ("no samples to measure the distance to the data from");
  if (!std::isfinite (opt.distance) || !(opt.distance > 0.0))
    return Status::failure ("the trim distance must be positive and finite");
  if (!std::isfinite (opt.max_hole_size) || opt.max_hole_size < 0.0)
    return Status::failure ("the largest hole to close must be zero or positive and finite");
  const pcl::PCLPointCloud2& cloud = mesh.cloud;
  const std::size_t nv = static_cast<std::size_t> (cloud.width) * cloud.height;
  if (nv == 0 || mesh.polygons.empty ())
    return Status::success ();
  if (cloud.height != 1 || cloud.data.size () < nv * cloud.point_step)
    return Status::failure ("the mesh cloud is not a list of vertices");
  for (const auto& p : mesh.polygons)
  {
    if (p.vertices.size () != 3)
      return Status::failure ("the mesh has polygons that are not triangles");
    for (const auto v : p.vertices)
      if (static_cast<std::size_t> (v) >= nv)
        return Status::failure ("a triangle refers to a vertex that does not exist");
  }
  for (const char* name : {"x", "y", "z"})
  {
    const int fi = pcl::getFieldIndex (cloud, name);
    if (fi < 0 || cloud.fields[fi].datatype != pcl::PCLPointField::FLOAT32)
      return Status::failure (std::string ("the mesh cloud has no float32 '") + name + "' field");
  }
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (cloud, v);

  // Distance of every vertex to the data.
  const numerics::PointIndex tree (samples);
  std::vector<double> f (nv);
  numerics::detail::parallelFor (static_cast<long> (nv), [&] (long i) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    tree.knn (v[i].getVector3fMap ().cast<double> (), 1, idx, d2);
    f[i] = d2.size () == 1 ? std::sqrt (d2[0]) : 0.0;
  });

  // Regions beyond the distance (vertices linked by the mesh's edges), their largest distance.
  const double D = opt.distance;
  UnionFind uf (nv);
  for (const auto& p : mesh.polygons)
    for (int k = 0; k < 3; ++k)
    {
      const int a = static_cast<int> (p.vertices[k]), b = static_cast<int> (p.vertices[(k + 1) % 3]);
      if (f[a] > D && f[b] > D)
        uf.unite (a, b);
    }
  std::map<int, double> region_max;
  for (std::size_t i = 0; i < nv; ++i)
    if (f[i] > D)
    {
      double& m = region_max[uf.find (static_cast<int> (i))];
      m = std::max (m, f[i]);
    }
  res.regions = region_max.size ();
  // Regions that reach the points to remove open whatever their size.
  std::map<int, bool> region_forced;
  if (!opt.remove.empty ())
  {
    const numerics::PointIndex remove_tree (opt.remove);
    std::vector<char> near_removed (nv, 0);
    numerics::detail::parallelFor (static_cast<long> (nv), [&] (long i) {
      if (!(f[i] > D))
        return;
      thread_local std::vector<int> idx;
      thread_local std::vector<double> d2;
      remove_tree.knn (v[i].getVector3fMap ().cast<double> (), 1, idx, d2);
      near_removed[i] = d2.size () == 1 && std::sqrt (d2[0]) < f[i];
    });
    for (std::size_t i = 0; i < nv; ++i)
      if (near_removed[i])
        region_forced[uf.find (static_cast<int> (i))] = true;
  }
  // A region opens when it is a hole (deeper than the sampling's own gaps) larger than the limit.
  const auto opens = [&] (int region, double depth) {
    return region_forced.count (region) > 0 ||
           (depth > kMinHoleDepth * D && !(opt.max_hole_size > 0.0 && 2.0 * depth <= opt.max_hole_size));
  };
  // g: the distance where the surface may be opened, 0 where it stays (closed holes, gaps).
  std::vector<double> g (nv);
  for (std::size_t i = 0; i < nv; ++i)
  {
    const int r = f[i] > D ? uf.find (static_cast<int> (i)) : -1;
    g[i] = r >= 0 && !opens (r, region_max[r]) ? 0.0 : f[i];
  }
  for (const auto& r : region_max)
    res.opened += opens (r.first, r.second);
  if (res.opened == 0)
  {
    if (result)
      *result = res;
    return Status::success ();
  }

  // Cut along g = D: kept vertices (g <= D) keep their index, cut points are added per edge.
  pcl::PCLPointCloud2 out_cloud = cloud;
  out_cloud.data.assign (cloud.data.begin (), cloud.data.begin () + static_cast<std::ptrdiff_t> (nv * cloud.point_step));
  std::map<std::pair<int, int>, int> cut;
  std::size_t count = nv;
  const auto cutPoint = [&] (int a, int b) {
    const std::pair<int, int> key (std::min (a, b), std::max (a, b));
    auto it = cut.find ({key.first, key.second});
    if (it != cut.end ())
      return it->second;
    // Interpolated from the kept end (a) towards the removed one (b), the same for both triangles.
    const int in = g[key.first] <= D ? key.first : key.second, outv = in == key.first ? key.second : key.first;
    const double t = std::clamp ((D - g[in]) / (g[outv] - g[in]), 0.0, 1.0);
    out_cloud.data.resize ((count + 1) * cloud.point_step);
    interpolateRecord (cloud, cloud.data.data () + static_cast<std::size_t> (in) * cloud.point_step,
                       cloud.data.data () + static_cast<std::size_t> (outv) * cloud.point_step, t,
                       out_cloud.data.data () + count * cloud.point_step);
    const int index = static_cast<int> (count++);
    cut.emplace (std::make_pair (key.first, key.second), index);
    return index;
  };
  std::vector<pcl::Vertices> polygons;
  polygons.reserve (mesh.polygons.size ());
  for (const auto& p : mesh.polygons)
  {
    int tri[3];
    bool in[3];
    int inside = 0;
    for (int k = 0; k < 3; ++k)
    {
      tri[k] = static_cast<int> (p.vertices[k]);
      in[k] = g[tri[k]] <= D;
      inside += in[k];
    }
    if (inside == 3)
    {
      polygons.push_back (p);
      continue;
    }
    if (inside == 0)
    {
      ++res.removed_triangles;
      continue;
    }
    // The kept part, in the triangle's order (orientation preserved): 3 or 4 corners.
    std::vector<int> poly;
    for (int k = 0; k < 3; ++k)
    {
      const int a = tri[k], b = tri[(k + 1) % 3];
      if (in[k])
        poly.push_back (a);
      if (in[k] != in[(k + 1) % 3])
        poly.push_back (cutPoint (a, b));
    }
    for (std::size_t k = 1; k + 1 < poly.size (); ++k)
    {
      pcl::Vertices t;
      t.vertices = {static_cast<pcl::index_t> (poly[0]), static_cast<pcl::index_t> (poly[k]),
                    static_cast<pcl::index_t> (poly[k + 1])};
      polygons.push_back (t);
    }
  }
  if (polygons.empty ())
    return Status::failure ("nothing is left: the whole surface is farther than the trim distance from the data");

  // Drop the vertices no triangle uses any more.
  std::vector<int> remap (count, -1);
  int used = 0;
  for (auto& p : polygons)
    for (auto& idx : p.vertices)
    {
      if (remap[idx] < 0)
        remap[idx] = used++;
      idx = static_cast<pcl::index_t> (remap[idx]);
    }
  pcl::PCLPointCloud2 compact = out_cloud;
  compact.data.assign (static_cast<std::size_t> (used) * cloud.point_step, 0);
  for (std::size_t i = 0; i < count; ++i)
    if (remap[i] >= 0)
      std::memcpy (compact.data.data () + static_cast<std::size_t> (remap[i]) * cloud.point_step,
                   out_cloud.data.data () + i * cloud.point_step, cloud.point_step);
  compact.width = static_cast<std::uint32_t> (used);
  compact.height = 1;
  compact.row_step = compact.width * compact.point_step;

  // Boundary loops: edges used once, linked at their vertices.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& p : polygons)
    for (int k = 0; k < 3; ++k)
    {
      const int a = static_cast<int> (p.vertices[k]), b = static_cast<int> (p.vertices[(k + 1) % 3]);
      ++edges[{std::min (a, b), std::max (a, b)}];
    }
  UnionFind loops (static_cast<std::size_t> (used));
  std::vector<char> on_boundary (static_cast<std::size_t> (used), 0);
  for (const auto& e : edges)
    if (e.second == 1)
    {
      loops.unite (e.first.first, e.first.second);
      on_boundary[e.first.first] = on_boundary[e.first.second] = 1;
    }
  for (int i = 0; i < used; ++i)
    res.boundary_loops += on_boundary[i] && loops.find (i) == i;

  mesh.cloud = std::move (compact);
  mesh.polygons = std::move (polygons);
  if (result)
    *result = res;
  return Status::success ();
}

} // namespace pcl_ext
