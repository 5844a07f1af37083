// SPDX-License-Identifier: BSD-3-Clause
// Controlled hole filling and trimming (issue 12): a sphere with a small and a large cap removed
// keeps the small hole closed and opens the large one; a half-open cylinder is opened at its open
// end only; without trimming the output stays watertight.
#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/mesh_trimming.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/common/io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <random>

using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;
namespace t = pcl_ext::test;

namespace {

constexpr int kPoints = 6000;
constexpr std::uint32_t kSeed = 3;
constexpr int kResolution = 64;
constexpr double kSmallCapZ = 0.95;   ///< samples above removed: a hole of diameter 2 sin(acos 0.95) = 0.62
constexpr double kLargeCapZ = -0.7;   ///< samples below removed: diameter 2 sin(acos 0.7) = 1.43
constexpr double kMaxHoleSize = 1.0;  ///< between the two
/** The cut runs where the distance to the last samples reaches the trim distance (4 median
  * spacings, ~0.07 here): the boundary lies within this band beyond the rim, along z. */
constexpr double kRimBand = 0.2;

struct Trimmed
{
  MeshTopology topo;
  pcl_ext::TrimResult result;
  double boundary_zmin = 1e9, boundary_zmax = -1e9, zmax = -1e9;
};

std::vector<Eigen::Vector3d>
pointsOf (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  std::vector<Eigen::Vector3d> p;
  for (const auto& q : cloud)
    p.emplace_back (q.x, q.y, q.z);
  return p;
}

pcl::PolygonMesh
reconstruct (const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (kResolution);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  EXPECT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
  return mesh;
}

Trimmed
trim (pcl::PolygonMesh mesh, const std::vector<Eigen::Vector3d>& samples, double max_hole_size)
{
  Trimmed out;
  pcl_ext::TrimOptions opt;
  opt.distance = pcl_ext::defaultTrimDistance (samples);
  opt.max_hole_size = max_hole_size;
  const std::size_t fields = mesh.cloud.fields.size ();
  const auto s = pcl_ext::trimMesh (samples, opt, mesh, &out.result);
  EXPECT_TRUE (s.ok) << s.message;
  EXPECT_EQ (mesh.cloud.fields.size (), fields) << "every vertex field kept";
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  out.topo = pcl_ext::numerics::analyzeMesh (m);
  // The z range of the boundary vertices.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& tri : m.triangles)
    for (int k = 0; k < 3; ++k)
      ++edges[std::minmax (tri[k], tri[(k + 1) % 3])];
  for (const auto& e : edges)
    if (e.second == 1)
      for (int v : {e.first.first, e.first.second})
      {
        out.boundary_zmin = std::min (out.boundary_zmin, m.vertices[v].z ());
        out.boundary_zmax = std::max (out.boundary_zmax, m.vertices[v].z ());
      }
  for (const auto& v : m.vertices)
    out.zmax = std::max (out.zmax, v.z ());
  std::cout << "V " << out.topo.vertices << " E " << out.topo.edges << " F " << out.topo.faces << " boundary "
            << out.topo.boundary_edges << " nm " << out.topo.non_manifold_edges << "/" << out.topo.non_manifold_vertices
            << " comps " << out.topo.components << " chi " << out.topo.euler << " loops " << out.result.boundary_loops << " mesh V " << m.vertices.size () << "\n";
  return out;
}

} // namespace

TEST (MeshTrimming, SmallHoleStaysClosedLargeHoleOpensWithOneCleanLoop)
{
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  const auto full = t::sphere ().sample (kPoints, kSeed);
  for (const auto& p : *full)
    if (p.z <= kSmallCapZ && p.z >= kLargeCapZ)
      cloud->push_back (p);
  const pcl::PolygonMesh closed = reconstruct (cloud);
  const std::vector<Eigen::Vector3d> samples = pointsOf (*cloud);

  // Default (no trimming): watertight.
  {
    IndexedMesh m;
    pcl_ext::fromPolygonMesh (closed, m);
    t::expectClosedManifold (pcl_ext::numerics::analyzeMesh (m), 0);
  }
  const Trimmed one = trim (closed, samples, kMaxHoleSize);
  EXPECT_GE (one.result.regions, 2u) << "the two patches over the holes (and gaps of the sampling)";
  EXPECT_EQ (one.result.opened, 1u);
  EXPECT_EQ (one.result.boundary_loops, 1u);
  EXPECT_TRUE (one.topo.manifold ());
  EXPECT_EQ (one.topo.inconsistent_edges, 0u);
  EXPECT_EQ (one.topo.components, 1u);
  EXPECT_EQ (one.topo.euler, 1) << "a disc: one boundary loop, genus 0";
  EXPECT_GT (one.zmax, 0.99) << "the small hole is still covered";
  EXPECT_LT (one.boundary_zmax, kLargeCapZ + 0.02) << "the boundary is beyond the last samples";
  std::cout << "boundary z in [" << one.boundary_zmin << ", " << one.boundary_zmax << "], rim at " << kLargeCapZ
            << "; " << one.result.regions << " regions beyond the distance\n";
  EXPECT_GT (one.boundary_zmin, kLargeCapZ - kRimBand);

  // A plain trim opens both; a larger limit keeps both closed.
  const Trimmed both = trim (closed, samples, 0.0);
  EXPECT_EQ (both.result.opened, 2u);
  EXPECT_EQ (both.result.boundary_loops, 2u);
  EXPECT_TRUE (both.topo.manifold ());
  EXPECT_EQ (both.topo.euler, 0) << "an annulus";
  const Trimmed none = trim (closed, samples, 10.0);
  EXPECT_EQ (none.result.opened, 0u);
  EXPECT_TRUE (none.topo.closed ());
}

TEST (MeshTrimming, HalfOpenCylinderStaysOpen)
{
  // Radius 0.5, z in [-1, 1]: the side and the bottom disc sampled, the top open.
  std::mt19937 rng (kSeed);
  const auto u = [&rng] { return (static_cast<double> (rng ()) + 0.5) / 4294967296.0; };
  const double pi = std::acos (-1.0);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  const auto add = [&cloud] (const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    pcl::PointNormal q;
    q.getVector3fMap () = p.cast<float> ();
    q.getNormalVector3fMap () = n.cast<float> ();
    q.curvature = 0.f;
    cloud->push_back (q);
  };
  for (int i = 0; i < kPoints; ++i)
  {
    const double phi = 2.0 * pi * u ();
    if (i % 9 == 0) // the disc's share of the area (0.785 of 7.07)
    {
      const double r = 0.5 * std::sqrt (u ());
      add ({r * std::cos (phi), r * std::sin (phi), -1.0}, {0.0, 0.0, -1.0});
    }
    else
      add ({0.5 * std::cos (phi), 0.5 * std::sin (phi), -1.0 + 2.0 * u ()}, {std::cos (phi), std::sin (phi), 0.0});
  }
  const pcl::PolygonMesh closed = reconstruct (cloud);
  const Trimmed open = trim (closed, pointsOf (*cloud), 0.0);
  EXPECT_EQ (open.result.opened, 1u);
  EXPECT_EQ (open.result.boundary_loops, 1u);
  EXPECT_TRUE (open.topo.manifold ());
  EXPECT_EQ (open.topo.euler, 1) << "a cup: a disc topologically";
  // The reconstruction rounds the closed-off end's rim within about a voxel (2 / 64).
  EXPECT_GT (open.boundary_zmin, 1.0 - 2.0 / kResolution) << "only the open end is cut";
}

TEST (MeshTrimming, BadOptionsLeaveTheMeshUntouched)
{
  const auto cloud = t::sphere ().sample (2000, kSeed);
  pcl::PolygonMesh mesh = reconstruct (cloud);
  const auto before = mesh.polygons.size ();
  const std::vector<Eigen::Vector3d> samples = pointsOf (*cloud);
  pcl_ext::TrimOptions opt;
  EXPECT_FALSE (pcl_ext::trimMesh (samples, opt, mesh).ok) << "distance 0";
  opt.distance = std::nan ("");
  EXPECT_FALSE (pcl_ext::trimMesh (samples, opt, mesh).ok);
  opt.distance = 0.1;
  opt.max_hole_size = -1.0;
  EXPECT_FALSE (pcl_ext::trimMesh (samples, opt, mesh).ok);
  opt.max_hole_size = 0.0;
  EXPECT_FALSE (pcl_ext::trimMesh ({}, opt, mesh).ok) << "no samples";
  // Samples far away: nothing is left, said so.
  const auto s = pcl_ext::trimMesh ({Eigen::Vector3d (100.0, 0.0, 0.0)}, opt, mesh);
  EXPECT_FALSE (s.ok);
  EXPECT_NE (s.message.find ("nothing is left"), std::string::npos) << s.message;
  EXPECT_EQ (mesh.polygons.size (), before);
  // A sampled sphere has nothing to trim.
  pcl_ext::TrimResult r;
  opt.distance = pcl_ext::defaultTrimDistance (samples);
  EXPECT_TRUE (pcl_ext::trimMesh (samples, opt, mesh, &r).ok);
  EXPECT_EQ (r.opened, 0u);
  EXPECT_EQ (mesh.polygons.size (), before);
}

TEST (MeshTrimming, TheClassesTrimTheirOutput)
{
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  const auto full = t::sphere ().sample (kPoints, kSeed);
  for (const auto& p : *full)
    if (p.z >= kLargeCapZ)
      cloud->push_back (p);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (kResolution);
  lsp.setTrim (0.0, kMaxHoleSize);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  const MeshTopology topo = pcl_ext::numerics::analyzeMesh (m);
  EXPECT_TRUE (topo.manifold ());
  EXPECT_EQ (topo.euler, 1) << "one opening";
  EXPECT_GT (topo.boundary_edges, 0u);
  EXPECT_GE (pcl::getFieldIndex (mesh.cloud, "sample_distance"), 0) << "the attributes survive the cut";

  lsp.setTrim (-1.0, 0.0);
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (lsp.getLastError ().find ("setTrim"), std::string::npos) << lsp.getLastError ();
}
