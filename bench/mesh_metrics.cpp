// SPDX-License-Identifier: BSD-3-Clause
#include "mesh_metrics.h"

#include "cloud_io.h"

#include "mesh_sampling.h"

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace pcl_ext {
namespace bench {

namespace {

Eigen::Vector3d
closestOnSegment (const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm ();
  if (!(l2 > 0.0))
    return a;
  const double t = std::min (1.0, std::max (0.0, (p - a).dot (ab) / l2));
  return a + t * ab;
}

double
squaredBoxDistance (const Eigen::Vector3d& q, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
{
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k)
  {
    const double e = q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0);
    d2 += e * e;
  }
  return d2;
}

} // namespace

Eigen::Vector3d
closestPointOnTriangle (const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
  // Voronoi regions of the corners, then of the edges, else the interior; the tests use the
  // barycentric numerators of p's projection, so the interior case needs one division only.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot (ap), d2 = ac.dot (ap);
  if (d1 <= 0.0 && d2 <= 0.0)
    return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot (bp), d4 = ac.dot (bp);
  if (d3 >= 0.0 && d4 <= d3)
    return b;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot (cp), d6 = ac.dot (cp);
  if (d6 >= 0.0 && d5 <= d6)
    return c;
  const double vc = d1 * d4 - d3 * d2;
  const double vb = d5 * d2 - d1 * d6;
  const double va = d3 * d6 - d5 * d4;
  const double denom = va + vb + vc; // = |ab x ac|^2 in exact arithmetic
  if (!(denom > 0.0) || !std::isfinite (denom))
  {
    // (Nearly) degenerate: the closest point lies on an edge.
    const Eigen::Vector3d e[3] = {closestOnSegment (p, a, b), closestOnSegment (p, b, c),
                                  closestOnSegment (p, c, a)};
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if ((p - e[k]).squaredNorm () < (p - e[best]).squaredNorm ())
        best = k;
    return e[best];
  }
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return a + (d1 / (d1 - d3)) * ab;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return a + (d2 / (d2 - d6)) * ac;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  return a + ab * (vb / denom) + ac * (vc / denom);
}

// ---------------------------------------------------------------------------------------------
TriangleDistance::TriangleDistance (const Mesh& mesh) : mesh_ (mesh)
{
  const std::size_t nt = mesh_.triangles.size ();
  normals_.assign (nt, Eigen::Vector3d::Zero ());
  std::vector<Eigen::Vector3d> centroids (nt);
  for (std::size_t t = 0; t < nt; ++t)
  {
    const Eigen::Vector3i& f = mesh_.triangles[t];
    const Eigen::Vector3d& a = mesh_.vertices[f[0]];
    const Eigen::Vector3d& b = mesh_.vertices[f[1]];
    const Eigen::Vector3d& c = mesh_.vertices[f[2]];
    const Eigen::Vector3d n = (b - a).cross (c - a);
    const double len = n.norm ();
    if (!(len > 0.0) || !std::isfinite (len))
      continue;
    normals_[t] = n / len;
    centroids[t] = (a + b + c) / 3.0;
    order_.push_back (static_cast<int> (t));
  }
  if (order_.empty ())
    return;
  nodes_.reserve (2 * order_.size () / 4 + 2);
  build (0, static_cast<int> (order_.size ()), centroids);
}

int
TriangleDistance::build (int first, int count, const std::vector<Eigen::Vector3d>& centroids)
{
  constexpr int kLeafSize = 4;
  const int id = static_cast<int> (nodes_.size ());
  nodes_.emplace_back ();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
  Eigen::Vector3d hi = -lo;
  Eigen::Vector3d clo = lo, chi = hi;
  for (int i = first; i < first + count; ++i)
  {
    const Eigen::Vector3i& f = mesh_.triangles[order_[i]];
    for (int k = 0; k < 3; ++k)
    {
      lo = lo.cwiseMin (mesh_.vertices[f[k]]);
      hi = hi.cwiseMax (mesh_.vertices[f[k]]);
    }
    clo = clo.cwiseMin (centroids[order_[i]]);
    chi = chi.cwiseMax (centroids[order_[i]]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  if (count <= kLeafSize)
  {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  (chi - clo).maxCoeff (&axis);
  const int half = count / 2;
  std::nth_element (order_.begin () + first, order_.begin () + first + half,
                    order_.begin () + first + count, [&] (int x, int y) {
                      return centroids[x][axis] < centroids[y][axis];
                    });
  const int left = build (first, half, centroids);
  const int right = build (first + half, count - half, centroids);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

TriangleDistance::Hit
TriangleDistance::closest (const Eigen::Vector3d& q) const
{
  Hit hit;
  if (nodes_.empty ())
  {
    hit.distance = std::numeric_limits<double>::infinity ();
    return hit;
  }
  double best = std::numeric_limits<double>::infinity ();
  // Median splits keep the depth below log2(#T) + 1, and depth-first search holds at most one
  // pending sibling per level.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0)
  {
    const Node& node = nodes_[stack[--top]];
    if (squaredBoxDistance (q, node.lo, node.hi) >= best)
      continue; // the box bounds every triangle inside from below: nothing closer there
    if (node.count > 0)
    {
      for (int i = node.first; i < node.first + node.count; ++i)
      {
        const Eigen::Vector3i& f = mesh_.triangles[order_[i]];
        const Eigen::Vector3d p = closestPointOnTriangle (q, mesh_.vertices[f[0]],
                                                          mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
        const double d2 = (p - q).squaredNorm ();
        if (d2 < best)
        {
          best = d2;
          hit.triangle = order_[i];
          hit.point = p;
        }
      }
      continue;
    }
    const Node& l = nodes_[node.left];
    const Node& r = nodes_[node.right];
    const double dl = squaredBoxDistance (q, l.lo, l.hi);
    const double dr = squaredBoxDistance (q, r.lo, r.hi);
    // Nearer child on top, so it is searched first and tightens the bound.
    if (dl < dr)
    {
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
    else
    {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  hit.distance = std::sqrt (best);
  return hit;
}

// ---------------------------------------------------------------------------------------------
Mesh
weldVertices (const Mesh& mesh, double tolerance, std::size_t* merged)
{
  Mesh out;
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

double
boundingBoxDiagonal (const Mesh& mesh)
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

bool
sampleSurface (const Mesh& mesh, std::size_t count, std::uint32_t seed, SurfaceSamples& out,
               std::string& error)
{
  tools::TriangleMesh tm;
  tm.vertices = mesh.vertices;
  tm.triangles = mesh.triangles;
  tools::SamplingOptions options;
  options.num_points = count;
  options.seed = seed;
  tools::SampledCloud cloud;
  if (!tools::sampleMesh (tm, options, cloud, error))
    return false;
  out.points.resize (cloud.points.size ());
  out.normals.resize (cloud.points.size ());
  for (std::size_t i = 0; i < cloud.points.size (); ++i)
  {
    out.points[i] = cloud.points[i].cast<double> ();
    out.normals[i] = cloud.normals[i].cast<double> ();
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
GroundTruth::GroundTruth (Mesh mesh, const MetricParameters& params)
  : mesh_ (std::move (mesh)), params_ (params), diagonal_ (boundingBoxDiagonal (mesh_)),
    distance_ (mesh_)
{
  if (!(diagonal_ > 0.0))
    error_ = "ground truth has no extent";
  else if (!sampleSurface (mesh_, params_.samples, params_.seed, samples_, error_))
    error_ = "ground truth: " + error_;
}

namespace {

/** Distances (and normal agreement) from \a samples to the surface behind \a target. */
void
directedDistances (const SurfaceSamples& samples, const TriangleDistance& target,
                   std::vector<double>& distance, std::vector<double>& normal_dot)
{
  const long n = static_cast<long> (samples.points.size ());
  distance.resize (n);
  normal_dot.resize (n);
#pragma omp parallel for schedule(dynamic, 1024)
  for (long i = 0; i < n; ++i)
  {
    const TriangleDistance::Hit hit = target.closest (samples.points[i]);
    distance[i] = hit.distance;
    normal_dot[i] = std::abs (samples.normals[i].dot (target.normal (hit.triangle)));
  }
}

} // namespace

MeshMetrics
GroundTruth::compare (const Mesh& reconstruction) const
{
  MeshMetrics m;
  if (!ok ())
  {
    m.error = error_;
    return m;
  }
  for (const auto& t : reconstruction.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= static_cast<int> (reconstruction.vertices.size ()))
      {
        m.error = "reconstruction has a vertex index out of range";
        return m;
      }
  const Mesh welded = weldVertices (reconstruction, params_.weld_tolerance * diagonal_, &m.welded_vertices);
  m.topology = numerics::analyzeMesh (welded);
  m.topology_as_returned = numerics::analyzeMesh (reconstruction);
  if (welded.triangles.empty ())
  {
    m.error = "empty reconstruction";
    return m;
  }
  SurfaceSamples rec_samples;
  std::string error;
  if (!sampleSurface (welded, params_.samples, params_.seed + 1u, rec_samples, error))
  {
    m.error = "reconstruction: " + error;
    return m;
  }
  const TriangleDistance rec_distance (welded);

  std::vector<double> d_rec, n_rec, d_gt, n_gt;
  directedDistances (rec_samples, distance_, d_rec, n_rec); // precision side
  directedDistances (samples_, rec_distance, d_gt, n_gt);   // recall side

  const double inv = 1.0 / diagonal_;
  auto mean = [] (const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v)
      s += x;
    return v.empty () ? 0.0 : s / static_cast<double> (v.size ());
  };
  auto fraction = [] (const std::vector<double>& v, double limit, bool within) {
    std::size_t c = 0;
    for (double x : v)
      c += within ? (x <= limit) : (x > limit);
    return v.empty () ? 0.0 : static_cast<double> (c) / static_cast<double> (v.size ());
  };
  m.accuracy = mean (d_rec) * inv;
  m.completeness = mean (d_gt) * inv;
  m.chamfer_l1 = 0.5 * (m.accuracy + m.completeness);
  m.hausdorff = std::max (*std::max_element (d_rec.begin (), d_rec.end ()),
                          *std::max_element (d_gt.begin (), d_gt.end ())) * inv;
  m.normal_consistency = 0.5 * (mean (n_rec) + mean (n_gt));
  for (double tau : params_.f_thresholds)
  {
    const double p = fraction (d_rec, tau * diagonal_, true);
    const double r = fraction (d_gt, tau * diagonal_, true);
    m.f_thresholds.push_back (tau);
    m.precision.push_back (p);
    m.recall.push_back (r);
    m.fscore.push_back (p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0);
  }
  m.spurious_area = fraction (d_rec, params_.area_threshold * diagonal_, false);
  m.missing_area = fraction (d_gt, params_.area_threshold * diagonal_, false);
  m.valid = true;
  return m;
}

// ---------------------------------------------------------------------------------------------
bool
loadMesh (const std::string& path, Mesh& mesh, std::string& error)
{
  mesh.clear ();
  const std::string ext = tools::lowerExtension (path);
  if (ext == ".off")
  {
    return tools::readOFF (path, mesh, error);
  }
  if (ext != ".ply")
  {
    error = "unsupported mesh format '" + path + "' (.ply or .off)";
    return false;
  }
  pcl::PolygonMesh pm;
  if (pcl::io::loadPLYFile (path, pm) < 0)
  {
    error = "cannot read '" + path + "'";
    return false;
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (pm.cloud, cloud);
  mesh.vertices.reserve (cloud.size ());
  for (const auto& p : cloud)
    mesh.vertices.emplace_back (p.x, p.y, p.z);
  for (const auto& poly : pm.polygons)
  {
    const auto& v = poly.vertices;
    for (std::size_t k = 1; k + 1 < v.size (); ++k)
    {
      const Eigen::Vector3i t (static_cast<int> (v[0]), static_cast<int> (v[k]),
                               static_cast<int> (v[k + 1]));
      if ((t.array () < 0).any () || (t.array () >= static_cast<int> (cloud.size ())).any ())
      {
        error = "'" + path + "' has a vertex index out of range";
        return false;
      }
      mesh.triangles.push_back (t);
    }
  }
  return true;
}

bool
replaceBetweenMarkers (const std::string& text, const std::string& begin_marker, const std::string& end_marker,
                       const std::string& content, std::string& out, std::string& error)
{
  const std::size_t b = text.find (begin_marker);
  const std::size_t e = text.find (end_marker);
  if (b == std::string::npos || e == std::string::npos)
  {
    error = "marker '" + (b == std::string::npos ? begin_marker : end_marker) + "' not found";
    return false;
  }
  if (text.find (begin_marker, b + 1) != std::string::npos || text.find (end_marker, e + 1) != std::string::npos)
  {
    error = "a marker appears more than once";
    return false;
  }
  const std::size_t body = text.find ('\n', b);   // the line after the begin marker
  const std::size_t end_line = text.rfind ('\n', e); // the end of the line before the end marker
  if (e < b || body == std::string::npos || end_line == std::string::npos || end_line < body)
  {
    error = "the markers are out of order or not on lines of their own";
    return false;
  }
  out = text.substr (0, body + 1) + content;
  if (!content.empty () && content.back () != '\n')
    out += '\n';
  out += text.substr (end_line + 1);
  return true;
}

} // namespace bench
} // namespace pcl_ext
