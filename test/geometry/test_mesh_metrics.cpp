// SPDX-License-Identifier: BSD-3-Clause
// The metric code (the benchmark's scores) checked on analytic shapes (no data files): exactness of the
// point-to-triangle distance and of the hierarchy, a mesh against itself, a mesh against a copy
// scaled about its centre (distance known in closed form up to the faceting), a half mesh
// (missing area, boundary), triangle soups and degenerate triangles.

#include <pcl_ext/geometry/mesh_metrics.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <utility>

namespace {

using pcl_ext::numerics::GroundTruth;
using Mesh = pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshMetrics;
using pcl_ext::numerics::MetricParameters;
using pcl_ext::numerics::TriangleDistance;

constexpr double kRoundoff = 1e-12;  // relative, double arithmetic on O(1) coordinates
constexpr double kSampleFloat = 1e-6; // samples are stored as float by the sampler (relative)

/** Icosahedron subdivided \a levels times, vertices on the sphere (center, radius); outward. */
Mesh
icosphere (int levels, const Eigen::Vector3d& center, double radius)
{
  const double t = (1.0 + std::sqrt (5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v)
    p.normalize ();
  for (int l = 0; l < levels; ++l)
  {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&] (int a, int b) {
      const auto key = std::make_pair (std::min (a, b), std::max (a, b));
      auto it = mid.find (key);
      if (it != mid.end ())
        return it->second;
      v.push_back ((v[a] + v[b]).normalized ());
      return mid[key] = static_cast<int> (v.size ()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f)
    {
      const int a = midpoint (tri[0], tri[1]), b = midpoint (tri[1], tri[2]), c = midpoint (tri[2], tri[0]);
      g.insert (g.end (), {{tri[0], a, c}, {tri[1], b, a}, {tri[2], c, b}, {a, b, c}});
    }
    f.swap (g);
  }
  Mesh m;
  for (const auto& p : v)
    m.vertices.push_back (center + radius * p);
  m.triangles = f;
  return m;
}

/** Independent reference: plane projection if inside, else the nearest of the three edges. */
Eigen::Vector3d
referenceClosest (const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  const Eigen::Vector3d& c)
{
  auto segment = [&p] (const Eigen::Vector3d& s, const Eigen::Vector3d& e) -> Eigen::Vector3d {
    const Eigen::Vector3d d = e - s;
    const double l2 = d.squaredNorm ();
    const double u = l2 > 0 ? std::min (1.0, std::max (0.0, (p - s).dot (d) / l2)) : 0.0;
    return s + u * d;
  };
  Eigen::Vector3d best = segment (a, b);
  for (const Eigen::Vector3d& q : {segment (b, c), segment (c, a)})
    if ((q - p).squaredNorm () < (best - p).squaredNorm ())
      best = q;
  const Eigen::Vector3d n = (b - a).cross (c - a);
  if (n.squaredNorm () > 0)
  {
    const Eigen::Vector3d q = p - n * ((p - a).dot (n) / n.squaredNorm ());
    // Inside when q is on the inner side of all three edges.
    if (n.dot ((b - a).cross (q - a)) >= 0 && n.dot ((c - b).cross (q - b)) >= 0 &&
        n.dot ((a - c).cross (q - c)) >= 0)
      best = q;
  }
  return best;
}

struct Shapes : public ::testing::Test
{
  static const Mesh& sphere ()
  {
    static const Mesh m = icosphere (4, Eigen::Vector3d (3.0, -2.0, 1.5), 2.0);
    return m;
  }
  static MetricParameters params (std::size_t samples)
  {
    MetricParameters p;
    p.samples = samples;
    return p;
  }
  static Mesh transformed (const Mesh& m, double scale)
  {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero ();
    for (const auto& v : m.vertices)
      centroid += v;
    centroid /= static_cast<double> (m.vertices.size ());
    Mesh out = m;
    for (auto& v : out.vertices)
      v = centroid + scale * (v - centroid);
    return out;
  }
};

TEST (ClosestPoint, HandPickedRegions)
{
  const Eigen::Vector3d a (0, 0, 0), b (1, 0, 0), c (0, 1, 0);
  using pcl_ext::numerics::closestPointOnTriangle;
  EXPECT_TRUE (closestPointOnTriangle ({0.2, 0.3, 5.0}, a, b, c).isApprox (Eigen::Vector3d (0.2, 0.3, 0)));
  EXPECT_TRUE (closestPointOnTriangle ({-1, -1, 1}, a, b, c).isApprox (a));
  EXPECT_TRUE (closestPointOnTriangle ({3, -0.5, 0}, a, b, c).isApprox (b));
  EXPECT_TRUE (closestPointOnTriangle ({0.5, -2, 0}, a, b, c).isApprox (Eigen::Vector3d (0.5, 0, 0)));
  EXPECT_TRUE (closestPointOnTriangle ({1, 1, -1}, a, b, c).isApprox (Eigen::Vector3d (0.5, 0.5, 0)));
  // Degenerate triangles: a segment and a point.
  EXPECT_TRUE (closestPointOnTriangle ({0.5, 1, 0}, a, b, b).isApprox (Eigen::Vector3d (0.5, 0, 0)));
  EXPECT_TRUE (closestPointOnTriangle ({0.5, 1, 0}, c, c, c).isApprox (c));
}

TEST (ClosestPoint, MatchesIndependentReference)
{
  std::mt19937 rng (7);
  std::uniform_real_distribution<double> u (-1.0, 1.0);
  auto rnd = [&] { return Eigen::Vector3d (u (rng), u (rng), u (rng)); };
  for (int i = 0; i < 200000; ++i)
  {
    const Eigen::Vector3d a = rnd (), b = rnd ();
    // Every 4th triangle is a sliver (c close to the line ab).
    const Eigen::Vector3d c = i % 4 ? rnd () : Eigen::Vector3d (a + 0.7 * (b - a) + 1e-7 * rnd ());
    const Eigen::Vector3d p = 2.0 * rnd ();
    const double d = (pcl_ext::numerics::closestPointOnTriangle (p, a, b, c) - p).norm ();
    const double r = (referenceClosest (p, a, b, c) - p).norm ();
    ASSERT_NEAR (d, r, 1e-9) << "triangle " << i;
  }
}

TEST_F (Shapes, HierarchyIsExact)
{
  const Mesh& m = sphere ();
  const TriangleDistance tree (m);
  std::mt19937 rng (11);
  std::uniform_real_distribution<double> u (-6.0, 6.0);
  for (int i = 0; i < 3000; ++i)
  {
    // Queries inside, near and far from the surface.
    const Eigen::Vector3d q = Eigen::Vector3d (3.0, -2.0, 1.5) + (i % 3 + 1) / 3.0 *
                              Eigen::Vector3d (u (rng), u (rng), u (rng));
    double brute = std::numeric_limits<double>::infinity ();
    for (const auto& t : m.triangles)
      brute = std::min (brute, (pcl_ext::numerics::closestPointOnTriangle (q, m.vertices[t[0]], m.vertices[t[1]],
                                                                       m.vertices[t[2]]) - q).norm ());
    const TriangleDistance::Hit hit = tree.closest (q);
    ASSERT_NEAR (hit.distance, brute, kRoundoff * 10.0) << "query " << i;
    ASSERT_NEAR ((hit.point - q).norm (), hit.distance, kRoundoff * 10.0);
  }
}

TEST_F (Shapes, MeshAgainstItself)
{
  const Mesh& m = sphere ();
  const GroundTruth gt (m, params (100000));
  ASSERT_TRUE (gt.ok ()) << gt.error ();
  const MeshMetrics r = gt.compare (m);
  ASSERT_TRUE (r.valid) << r.error;
  EXPECT_LT (r.chamfer_l1, kSampleFloat);
  EXPECT_LT (r.hausdorff, 10 * kSampleFloat);
  for (double f : r.fscore)
    EXPECT_DOUBLE_EQ (f, 1.0);
  EXPECT_GT (r.normal_consistency, 1.0 - 1e-6);
  EXPECT_EQ (r.spurious_area, 0.0);
  EXPECT_EQ (r.missing_area, 0.0);
  EXPECT_EQ (r.topology.components, 1u);
  EXPECT_EQ (r.topology.boundary_edges, 0u);
  EXPECT_EQ (r.topology.non_manifold_edges, 0u);
  EXPECT_EQ (r.topology.euler, 2);
  EXPECT_EQ (r.welded_vertices, 0u);
}

TEST_F (Shapes, ScaledByOnePercent)
{
  // For a convex polyhedron K scaled by s about its centre, every directed distance lies between
  // (s - 1) h and (s - 1) R: h = the smallest facet-plane distance from the centre, R = the
  // vertex radius (doc/QUALITY.md's "GT scaled by 1.01" check, with its bounds in closed form).
  const Mesh& m = sphere ();
  const double s = 1.01;
  const GroundTruth gt (m, params (100000));
  const MeshMetrics r = gt.compare (transformed (m, s));
  ASSERT_TRUE (r.valid) << r.error;
  const Eigen::Vector3d centre (3.0, -2.0, 1.5);
  double h_min = std::numeric_limits<double>::infinity ();
  for (const auto& t : m.triangles)
  {
    const Eigen::Vector3d n = (m.vertices[t[1]] - m.vertices[t[0]]).cross (m.vertices[t[2]] - m.vertices[t[0]]).normalized ();
    h_min = std::min (h_min, (m.vertices[t[0]] - centre).dot (n));
  }
  const double radius = 2.0, diag = gt.diagonal ();
  const double lo = (s - 1.0) * h_min / diag, hi = (s - 1.0) * radius / diag;
  EXPECT_GT (h_min, 0.99 * radius); // the bounds are tight: within 1 % of each other
  for (double v : {r.accuracy, r.completeness, r.chamfer_l1})
  {
    EXPECT_GT (v, lo * (1.0 - 1e-3));
    EXPECT_LT (v, hi * (1.0 + 1e-3));
  }
  // 0.01 R / diag ~ 0.29 % of the diagonal: outside 0.2 %, inside 0.5 % and 1 %.
  ASSERT_EQ (r.fscore.size (), 3u);
  EXPECT_GT (hi, 0.002);
  EXPECT_LT (hi, 0.005);
  EXPECT_LT (r.fscore[0], 0.01);
  EXPECT_DOUBLE_EQ (r.fscore[1], 1.0);
  EXPECT_DOUBLE_EQ (r.fscore[2], 1.0);
  EXPECT_EQ (r.spurious_area, 0.0);
  EXPECT_EQ (r.missing_area, 0.0);
  EXPECT_GT (r.normal_consistency, 0.999);
  EXPECT_LE (r.hausdorff, hi * (1.0 + 1e-3));
}

TEST_F (Shapes, HalfSphereMissesHalf)
{
  // Keep the triangles whose centroid lies above the equator: an open disk (chi = 1). GT points
  // on the lower half farther than tau = 1 % of the diagonal from the rim are missing:
  // fraction (1 - sin theta0) / 2 with 2 R sin(theta0 / 2) = tau, up to the jagged rim.
  const Mesh& m = sphere ();
  Mesh half;
  half.vertices = m.vertices;
  for (const auto& t : m.triangles)
    if ((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]).z () / 3.0 > 1.5)
      half.triangles.push_back (t);
  const GroundTruth gt (m, params (100000));
  const MeshMetrics r = gt.compare (half);
  ASSERT_TRUE (r.valid) << r.error;
  const double tau = 0.01 * gt.diagonal ();
  const double theta0 = 2.0 * std::asin (tau / (2.0 * 2.0));
  EXPECT_NEAR (r.missing_area, 0.5 * (1.0 - std::sin (theta0)), 0.01);
  EXPECT_EQ (r.spurious_area, 0.0);
  for (double p : r.precision)
    EXPECT_DOUBLE_EQ (p, 1.0);
  EXPECT_EQ (r.topology.components, 1u);
  EXPECT_GT (r.topology.boundary_edges, 0u);
  EXPECT_EQ (r.topology.euler, 1);
}

TEST_F (Shapes, TriangleSoupIsWeldedAndDegenerateTrianglesIgnored)
{
  // Each corner its own vertex, jittered by 1e-9 (what a float marching cubes does to the copies
  // of one edge vertex), far below the weld tolerance (1e-6 of the diagonal ~ 7e-6 here).
  const Mesh& m = sphere ();
  Mesh soup;
  std::mt19937 rng (3);
  std::uniform_real_distribution<double> jitter (-1e-9, 1e-9);
  for (const auto& t : m.triangles)
  {
    const int base = static_cast<int> (soup.vertices.size ());
    for (int k = 0; k < 3; ++k)
      soup.vertices.push_back (m.vertices[t[k]] + Eigen::Vector3d (jitter (rng), jitter (rng), jitter (rng)));
    soup.triangles.emplace_back (base, base + 1, base + 2);
  }
  soup.triangles.emplace_back (0, 0, 1);   // index repeat
  soup.triangles.emplace_back (0, 1, 0);
  const GroundTruth gt (m, params (20000));
  const MeshMetrics r = gt.compare (soup);
  ASSERT_TRUE (r.valid) << r.error;
  EXPECT_EQ (r.welded_vertices, soup.vertices.size () - m.vertices.size ());
  EXPECT_EQ (r.topology.components, 1u);
  EXPECT_EQ (r.topology.boundary_edges, 0u);
  EXPECT_EQ (r.topology.euler, 2);
  EXPECT_LT (r.chamfer_l1, kSampleFloat);
}

TEST (Weld, ExactAndTolerance)
{
  Mesh m;
  // Three open triangles: every vertex is on a boundary edge, so every one may be merged.
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1e-9, 0, 0}, {1, 1e-9, 0}, {0, 1, 0}, {-0.0, 0, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 1, 2}};
  std::size_t merged = 0;
  const Mesh exact = pcl_ext::numerics::weldVertices (m, 0.0, &merged);
  EXPECT_EQ (merged, 2u); // the bit-identical (0, 1, 0) and -0 == +0
  const Mesh loose = pcl_ext::numerics::weldVertices (m, 1e-6, &merged);
  EXPECT_EQ (merged, 4u);
  EXPECT_EQ (loose.vertices.size (), 3u);
  for (const auto& t : loose.triangles)
    EXPECT_EQ (t, Eigen::Vector3i (0, 1, 2));
}

TEST_F (Shapes, WeldLeavesInteriorVerticesAlone)
{
  // A closed mesh with two vertices 1e-9 apart (a sliver, not a crack): merging them would
  // collapse their edge; the weld only touches boundary vertices, so the topology stays.
  Mesh m = sphere ();
  const Eigen::Vector3i t = m.triangles[0];
  m.vertices[t[1]] = m.vertices[t[0]] + 1e-9 * (m.vertices[t[1]] - m.vertices[t[0]]).normalized ();
  const GroundTruth gt (sphere (), params (20000));
  const MeshMetrics r = gt.compare (m);
  ASSERT_TRUE (r.valid) << r.error;
  EXPECT_EQ (r.welded_vertices, 0u);
  EXPECT_EQ (r.topology.boundary_edges, 0u);
  EXPECT_EQ (r.topology.non_manifold_edges, 0u);
  EXPECT_EQ (r.topology.euler, 2);
}

TEST_F (Shapes, TwoSpheresCountTwoComponentsAndSpuriousArea)
{
  // A second, far sphere is an extra sheet: half of the reconstruction's area is spurious.
  const Mesh& m = sphere ();
  Mesh two = m;
  const Mesh other = icosphere (4, Eigen::Vector3d (30.0, -2.0, 1.5), 2.0);
  const int offset = static_cast<int> (two.vertices.size ());
  two.vertices.insert (two.vertices.end (), other.vertices.begin (), other.vertices.end ());
  for (const auto& t : other.triangles)
    two.triangles.emplace_back (t + Eigen::Vector3i::Constant (offset));
  const GroundTruth gt (m, params (100000));
  const MeshMetrics r = gt.compare (two);
  ASSERT_TRUE (r.valid) << r.error;
  EXPECT_NEAR (r.spurious_area, 0.5, 0.01);
  EXPECT_EQ (r.missing_area, 0.0);
  EXPECT_EQ (r.topology.components, 2u);
  EXPECT_EQ (r.topology.euler, 4);
}

TEST_F (Shapes, EmptyReconstructionIsInvalid)
{
  const GroundTruth gt (sphere (), params (1000));
  EXPECT_FALSE (gt.compare (Mesh ()).valid);
}

} // namespace
