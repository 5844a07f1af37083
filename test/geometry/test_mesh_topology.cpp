// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/mesh_fairing.h>
#include <pcl_ext/geometry/mesh_topology.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <utility>

using namespace pcl_ext::numerics;

namespace {

constexpr double kExact = 1e-12;
constexpr double kSolve = 1e-9; ///< sparse Cholesky round-off on a few hundred unknowns

/// (n+1)^2 vertices on [-1, 1]^2 at height f(x, y), each square split along the same diagonal, so
/// every interior vertex has the six neighbours (+-1, 0), (0, +-1), +-(1, 1).
template <typename F> IndexedMesh
heightGrid (int n, const F& f)
{
  IndexedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
    {
      const double x = -1.0 + 2.0 * i / n, y = -1.0 + 2.0 * j / n;
      m.vertices.emplace_back (x, y, f (x, y));
    }
  auto id = [n] (int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
    {
      m.triangles.emplace_back (id (i, j), id (i + 1, j), id (i + 1, j + 1));
      m.triangles.emplace_back (id (i, j), id (i + 1, j + 1), id (i, j + 1));
    }
  return m;
}

IndexedMesh
tetrahedron (const Eigen::Vector3d& offset = Eigen::Vector3d::Zero ())
{
  IndexedMesh m;
  m.vertices = {offset, offset + Eigen::Vector3d (1, 0, 0), offset + Eigen::Vector3d (0, 1, 0),
                offset + Eigen::Vector3d (0, 0, 1)};
  // Counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

/// A closed box of half extents \a half, rotated by \a rot about its centre \a c; outward
/// (inward, around a void, with \a inward).
IndexedMesh
boxMesh (const Eigen::Vector3d& c, const Eigen::Vector3d& half, const Eigen::Matrix3d& rot, bool inward)
{
  IndexedMesh m;
  for (int i = 0; i < 8; ++i)
  {
    const Eigen::Vector3d s ((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    m.vertices.push_back (c + rot * s.cwiseProduct (half));
  }
  // Counter-clockwise seen from outside: faces -x, +x, -y, +y, -z, +z.
  m.triangles = {{0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}};
  if (inward)
    for (Eigen::Vector3i& t : m.triangles)
      std::swap (t[1], t[2]);
  return m;
}

/// A torus (radii 2 and 1) of n x n quads, two triangles each: chi 0.
IndexedMesh
quadTorus (int n)
{
  IndexedMesh torus;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
    {
      const double a = 2.0 * M_PI * i / n, b = 2.0 * M_PI * j / n;
      torus.vertices.emplace_back ((2.0 + std::cos (b)) * std::cos (a), (2.0 + std::cos (b)) * std::sin (a), std::sin (b));
      const int v00 = i * n + j, v10 = ((i + 1) % n) * n + j, v01 = i * n + (j + 1) % n, v11 = ((i + 1) % n) * n + (j + 1) % n;
      torus.triangles.emplace_back (v00, v10, v11);
      torus.triangles.emplace_back (v00, v11, v01);
    }
  return torus;
}

void
append (IndexedMesh& to, const IndexedMesh& from)
{
  const int base = static_cast<int> (to.vertices.size ());
  to.vertices.insert (to.vertices.end (), from.vertices.begin (), from.vertices.end ());
  for (const Eigen::Vector3i& t : from.triangles)
    to.triangles.push_back (t + Eigen::Vector3i::Constant (base));
}

} // namespace

TEST (MeshTopology, ClosedTetrahedron)
{
  const MeshTopology t = analyzeMesh (tetrahedron ());
  EXPECT_EQ (t.vertices, 4u);
  EXPECT_EQ (t.edges, 6u);
  EXPECT_EQ (t.faces, 4u);
  EXPECT_TRUE (t.closed ());
  EXPECT_TRUE (t.manifold ());
  EXPECT_EQ (t.inconsistent_edges, 0u);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.euler, 2);
  EXPECT_NEAR (t.signed_volume, 1.0 / 6.0, kExact);
}

TEST (MeshTopology, OpenFlippedAndSeparateParts)
{
  IndexedMesh open = tetrahedron ();
  open.triangles.pop_back ();
  EXPECT_EQ (analyzeMesh (open).boundary_edges, 3u);

  IndexedMesh flipped = tetrahedron ();
  std::swap (flipped.triangles[0][1], flipped.triangles[0][2]);
  EXPECT_EQ (analyzeMesh (flipped).inconsistent_edges, 3u);

  IndexedMesh two = tetrahedron ();
  const IndexedMesh other = tetrahedron (Eigen::Vector3d (5, 0, 0));
  for (const auto& t : other.triangles)
    two.triangles.emplace_back (t + Eigen::Vector3i::Constant (4));
  two.vertices.insert (two.vertices.end (), other.vertices.begin (), other.vertices.end ());
  const MeshTopology t = analyzeMesh (two);
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.euler, 4);
  EXPECT_NEAR (t.signed_volume, 2.0 / 6.0, kExact);
}

TEST (MeshTopology, NonManifoldEdgeAndVertex)
{
  // Three triangles on one edge.
  IndexedMesh fan;
  fan.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fan.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_EQ (analyzeMesh (fan).non_manifold_edges, 1u);

  // Two tetrahedra sharing only vertex 0: a pinched vertex.
  IndexedMesh pinch = tetrahedron ();
  const IndexedMesh other = tetrahedron (Eigen::Vector3d (-1, -1, -1));
  pinch.vertices.insert (pinch.vertices.end (), other.vertices.begin () + 1, other.vertices.end ());
  pinch.vertices[0] = Eigen::Vector3d::Zero ();
  for (auto t : other.triangles)
  {
    for (int k = 0; k < 3; ++k)
      t[k] = t[k] == 0 ? 0 : t[k] + 3;
    pinch.triangles.push_back (t);
  }
  const MeshTopology t = analyzeMesh (pinch);
  EXPECT_EQ (t.non_manifold_vertices, 1u);
  EXPECT_EQ (t.non_manifold_edges, 0u);
}

TEST (MeshTopology, EulerCharacteristicAgreesWithTheFullAnalysis)
{
  // Closed, open (one face gone: chi 1), two parts (4), a degenerate triangle and an unused vertex
  // (ignored), a torus of 4 x 4 quads (0), and a height field with a boundary (a disc: 1).
  std::vector<std::pair<IndexedMesh, long>> cases;
  cases.emplace_back (tetrahedron (), 2);
  IndexedMesh open = tetrahedron ();
  open.triangles.pop_back ();
  cases.emplace_back (open, 1);
  IndexedMesh two = tetrahedron ();
  for (const auto& t : tetrahedron ().triangles)
    two.triangles.emplace_back (t + Eigen::Vector3i::Constant (4));
  const IndexedMesh other = tetrahedron (Eigen::Vector3d (5, 0, 0));
  two.vertices.insert (two.vertices.end (), other.vertices.begin (), other.vertices.end ());
  cases.emplace_back (two, 4);
  IndexedMesh extra = tetrahedron ();
  extra.vertices.emplace_back (9, 9, 9);
  extra.triangles.emplace_back (0, 0, 1);
  cases.emplace_back (extra, 2);
  cases.emplace_back (quadTorus (4), 0);
  cases.emplace_back (heightGrid (6, [] (double x, double y) { return x * y; }), 1);
  for (const auto& [mesh, chi] : cases)
  {
    EXPECT_EQ (analyzeMesh (mesh).euler, chi);
    EXPECT_EQ (eulerCharacteristic (mesh), chi);
  }
}

TEST (MeshTopology, SmallComponentsAreRemovedAndVerticesCompacted)
{
  // A unit tetrahedron, a tetrahedron scaled to 0.1 far away, and an unused vertex.
  IndexedMesh m = tetrahedron ();
  IndexedMesh small = tetrahedron (Eigen::Vector3d (5, 5, 5));
  for (Eigen::Vector3d& v : small.vertices)
    v = Eigen::Vector3d (5, 5, 5) + 0.1 * (v - Eigen::Vector3d (5, 5, 5));
  const int base = static_cast<int> (m.vertices.size ());
  m.vertices.insert (m.vertices.end (), small.vertices.begin (), small.vertices.end ());
  for (const Eigen::Vector3i& t : small.triangles)
    m.triangles.push_back (t + Eigen::Vector3i::Constant (base));
  EXPECT_EQ (removeSmallComponents (m, 0.5), 1u);
  const MeshTopology t = analyzeMesh (m);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (m.vertices.size (), 4u);
  EXPECT_NEAR (t.signed_volume, 1.0 / 6.0, kExact);
  // Nothing under the threshold: unchanged.
  EXPECT_EQ (removeSmallComponents (m, 0.5), 0u);
  EXPECT_EQ (m.triangles.size (), 4u);
}

TEST (MeshTopology, ComponentsAndEulerWithoutSmallPartsMatchRemovingThem)
{
  // A torus of 4 x 4 quads (chi 0, about 6 across), two tetrahedra scaled to 0.1 (chi 2 each) and
  // a unit one (chi 2), a degenerate triangle: the counts after removeSmallComponents, without
  // building its mesh, at thresholds that drop nothing, the small parts, all but the torus, and
  // all (then nothing is left); a small part alone is kept, as removeSmallComponents keeps it.
  IndexedMesh m = quadTorus (4);
  auto add = [&m] (const Eigen::Vector3d& at, double scale) {
    IndexedMesh t = tetrahedron ();
    for (Eigen::Vector3d& v : t.vertices)
      v = at + scale * v;
    append (m, t);
  };
  add (Eigen::Vector3d (10, 0, 0), 0.1);
  add (Eigen::Vector3d (0, 10, 0), 0.1);
  add (Eigen::Vector3d (0, 0, 10), 1.0);
  m.triangles.emplace_back (0, 0, 1);
  struct Case { double extent; std::size_t parts; long chi; };
  for (const Case& c : {Case {0.01, 4, 6}, Case {0.5, 2, 2}, Case {2.0, 1, 0}, Case {100.0, 0, 0}})
  {
    IndexedMesh removed = m;
    removeSmallComponents (removed, c.extent);
    std::vector<int> label;
    const std::size_t parts = labelComponents (removed, label);
    const long chi = eulerCharacteristic (removed);
    EXPECT_EQ (parts, c.parts) << c.extent;
    EXPECT_EQ (chi, c.chi) << c.extent;
    const auto [fused_parts, fused_chi] = componentsAndEulerWithoutSmall (m, c.extent);
    EXPECT_EQ (fused_parts, parts) << c.extent;
    EXPECT_EQ (fused_chi, chi) << c.extent;
  }
  IndexedMesh lone;
  append (lone, tetrahedron ());
  for (Eigen::Vector3d& v : lone.vertices)
    v *= 0.1;
  EXPECT_EQ (componentsAndEulerWithoutSmall (lone, 0.5), (std::pair<std::size_t, long> (1, 2)));
}

TEST (MeshTopology, ThinCavitiesAreFilledThickOnesAndThinSolidsKept)
{
  // A box of half extent 2 holding a flat void 0.1 thick, tilted 30 degrees (its bounding box is
  // 1.1 thick: the test must use its own axes) and a void 0.5 thick; beside it a solid plate 0.1
  // thick. At a thickness of 0.2 only the flat void goes, and with it its 8 vertices.
  constexpr double kThickness = 0.2;
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd (0.5236, Eigen::Vector3d::UnitX ()).toRotationMatrix ();
  const Eigen::Matrix3d none = Eigen::Matrix3d::Identity ();
  IndexedMesh m = boxMesh (Eigen::Vector3d::Zero (), Eigen::Vector3d::Constant (2.0), none, false);
  append (m, boxMesh (Eigen::Vector3d (0, 0, 1), Eigen::Vector3d (1.0, 1.0, 0.05), tilt, true));
  append (m, boxMesh (Eigen::Vector3d (0, 0, -1), Eigen::Vector3d (0.5, 0.5, 0.25), none, true));
  append (m, boxMesh (Eigen::Vector3d (5, 0, 0), Eigen::Vector3d (1.0, 1.0, 0.05), none, false));
  const MeshTopology before = analyzeMesh (m);
  ASSERT_EQ (before.components, 4u);
  EXPECT_EQ (removeThinCavities (m, kThickness), 1u);
  const MeshTopology after = analyzeMesh (m);
  EXPECT_EQ (after.components, 3u);
  EXPECT_EQ (m.vertices.size (), 24u);
  EXPECT_TRUE (after.closed ());
  // The void filled adds its volume (2 x 2 x 0.1) back.
  EXPECT_NEAR (after.signed_volume - before.signed_volume, 0.4, 1e-9);
  EXPECT_EQ (removeThinCavities (m, kThickness), 0u);
}

TEST (MeshFairing, BiharmonicFairingRestoresAQuadraticOverAHole)
{
  // On this grid the umbrella Laplacian of a quadratic is constant, so L^2 vanishes on it: a
  // paraboloid is the exact solution over a hole, where a minimal surface would stay flat.
  auto f = [] (double x, double y) { return 0.5 * x * x + 0.3 * x * y + 0.25 * y * y; };
  const IndexedMesh exact = heightGrid (24, f);
  IndexedMesh m = exact;
  std::vector<char> movable (m.vertices.size (), 0);
  double worst_before = 0.0;
  for (std::size_t i = 0; i < m.vertices.size (); ++i)
    if (m.vertices[i].head<2> ().norm () < 0.5) // the hole, well inside the grid's boundary
    {
      movable[i] = 1;
      m.vertices[i] += Eigen::Vector3d (0.05, -0.03, -m.vertices[i].z ()); // flattened and shifted
      worst_before = std::max (worst_before, (m.vertices[i] - exact.vertices[i]).norm ());
    }
  ASSERT_GT (worst_before, 0.05);
  std::size_t moved = 0;
  ASSERT_TRUE (fairVertices (m, movable, moved).ok);
  EXPECT_GT (moved, 100u);
  double worst = 0.0;
  for (std::size_t i = 0; i < m.vertices.size (); ++i)
    worst = std::max (worst, (m.vertices[i] - exact.vertices[i]).norm ());
  EXPECT_LT (worst, kSolve);
  EXPECT_EQ (m.triangles, exact.triangles);
}

TEST (MeshFairing, ComponentWithoutFixedVertexIsLeftAlone)
{
  IndexedMesh m = tetrahedron ();
  const IndexedMesh other = tetrahedron (Eigen::Vector3d (5, 0, 0));
  m.vertices.insert (m.vertices.end (), other.vertices.begin (), other.vertices.end ());
  for (const Eigen::Vector3i& t : other.triangles)
    m.triangles.push_back (t + Eigen::Vector3i::Constant (4));
  // First tetrahedron: one vertex movable, three fixed. Second: all movable (no boundary condition).
  std::vector<char> movable = {0, 0, 0, 1, 1, 1, 1, 1};
  const IndexedMesh before = m;
  std::size_t moved = 0;
  ASSERT_TRUE (fairVertices (m, movable, moved).ok);
  EXPECT_EQ (moved, 1u);
  EXPECT_EQ (movable, (std::vector<char>{0, 0, 0, 1, 0, 0, 0, 0}));
  for (std::size_t i = 4; i < 8; ++i)
    EXPECT_EQ (m.vertices[i], before.vertices[i]);
  EXPECT_TRUE (m.vertices[3].allFinite ());
  std::vector<char> wrong_size (3, 1);
  EXPECT_FALSE (fairVertices (m, wrong_size, moved).ok);
}
