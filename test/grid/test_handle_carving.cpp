// SPDX-License-Identifier: BSD-3-Clause
// carveUnsupportedHandles: a handle through space the samples say is outside is cut, the mesh stays
// closed and manifold and equals a remesh of the changed field; a bridge between two parts and a
// handle the samples support are kept. eraseComponentsFromGrid: the grid meshes to the mesh
// without its removed components.
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/geometry/point_index.h>
#include <pcl_ext/grid/handle_carving.h>
#include <pcl_ext/grid/implicit_field.h>

#include "shapes.h"

#include <openvdb/tools/SignedFloodFill.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

namespace {

using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;

constexpr double kVoxel = 0.02;
constexpr double kBand = 3.0 * kVoxel;
/// The carve leaves stubs where the rod met the wall (the samples' tangent planes put the voxels
/// there less than the margin outside): every vertex stays this close to the torus (0.75 voxels
/// measured).
constexpr double kStubVoxels = 1.0;

using Sdf = std::function<double (const Eigen::Vector3d&)>;

double
capsule (const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r)
{
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp ((x - a).dot (ab) / ab.squaredNorm (), 0.0, 1.0);
  return (x - (a + t * ab)).norm () - r;
}

openvdb::FloatGrid::Ptr
gridOf (const Sdf& sdf, double extent)
{
  openvdb::initialize ();
  openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create (static_cast<float> (kBand));
  g->setTransform (openvdb::math::Transform::createLinearTransform (kVoxel));
  g->setGridClass (openvdb::GRID_LEVEL_SET);
  auto acc = g->getAccessor ();
  const int n = static_cast<int> (std::ceil (extent / kVoxel));
  for (int x = -n; x <= n; ++x)
    for (int y = -n; y <= n; ++y)
      for (int z = -n; z <= n; ++z)
      {
        const double d = sdf (Eigen::Vector3d (x, y, z) * kVoxel);
        if (std::abs (d) < kBand)
          acc.setValue (openvdb::Coord (x, y, z), static_cast<float> (d));
      }
  openvdb::tools::signedFloodFill (g->tree ());
  return g;
}

struct Samples
{
  std::vector<Eigen::Vector3d> points, normals;
  void add (const pcl::PointCloud<pcl::PointNormal>& cloud)
  {
    for (const auto& p : cloud)
    {
      points.emplace_back (p.x, p.y, p.z);
      normals.emplace_back (p.normal_x, p.normal_y, p.normal_z);
    }
  }
};

pcl_ext::numerics::HandleCarvingParameters
parameters ()
{
  pcl_ext::numerics::HandleCarvingParameters p;
  p.unsupported_distance = 3.0 * kVoxel;
  p.reach = 1.0; // the rods below are up to 0.6 from the nearest sample
  p.margin = 0.5 * kVoxel;
  p.grow_tolerance = 1.5 * kVoxel;
  p.small_extent = 5.0 * kVoxel;
  return p;
}

float
valueAt (const openvdb::FloatGrid& grid, const Eigen::Vector3d& x)
{
  return grid.getConstAccessor ().getValue (openvdb::Coord::round (grid.transform ().worldToIndex (openvdb::Vec3d (x.x (), x.y (), x.z ()))));
}

// A torus (genus 1) whose hole a rod crosses, its samples on the torus only: the rod is a second
// handle through space the samples' normals (inward across the hole) call outside.
TEST (HandleCarving, UnsupportedRodAcrossATorusHoleIsCutAndTheMeshIsTheChangedFieldsOwn)
{
  const pcl_ext::test::Shape torus = pcl_ext::test::torus (1.0, 0.4);
  const Sdf sdf = [&] (const Eigen::Vector3d& x) {
    return std::min (torus.sdf (x), capsule (x, {-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.08));
  };
  openvdb::FloatGrid::Ptr grid = gridOf (sdf, 1.5);
  IndexedMesh mesh;
  pcl_ext::numerics::meshNarrowBand (*grid, mesh);
  const MeshTopology before = pcl_ext::numerics::analyzeMesh (mesh);
  ASSERT_TRUE (before.closed () && before.manifold ());
  ASSERT_EQ (before.euler, -2); // genus 2: the premise
  Samples s;
  s.add (*torus.sample (20000, 7));
  const pcl_ext::numerics::PointIndex index (s.points);

  const auto r = pcl_ext::numerics::carveUnsupportedHandles (*grid, mesh, s.points, s.normals, index, parameters ());
  EXPECT_GT (r.unsupported_vertices, 0u);
  EXPECT_EQ (r.carved_regions, 1u);
  EXPECT_EQ (r.handles_removed, 1);
  ASSERT_EQ (r.carved_vertex.size (), mesh.vertices.size ());
  EXPECT_GT (std::count (r.carved_vertex.begin (), r.carved_vertex.end (), 1), 0);
  pcl_ext::test::expectClosedManifold (pcl_ext::numerics::analyzeMesh (mesh), 1);
  double worst = 0.0;
  std::size_t in_hole = 0;
  for (const Eigen::Vector3d& v : mesh.vertices)
  {
    worst = std::max (worst, std::abs (torus.sdf (v)));
    in_hole += std::hypot (v.x (), v.y ()) < 0.5;
  }
  EXPECT_EQ (in_hole, 0u);
  EXPECT_LT (worst, kStubVoxels * kVoxel);
  // The field says so too, and the spliced mesh is exactly the remesh of the changed field.
  EXPECT_GT (valueAt (*grid, Eigen::Vector3d::Zero ()), 0.0f);
  IndexedMesh remeshed;
  pcl_ext::numerics::meshNarrowBand (*grid, remeshed);
  EXPECT_EQ (remeshed.vertices.size (), mesh.vertices.size ());
  EXPECT_EQ (remeshed.triangles.size (), mesh.triangles.size ());
  EXPECT_EQ (pcl_ext::numerics::analyzeMesh (remeshed).euler, 0);
}

// Two balls a rod joins, samples on the balls only: cutting the rod would make two components,
// so it is not a handle and stays (the field and the mesh unchanged).
TEST (HandleCarving, UnsupportedRodBetweenTwoPartsIsNotCut)
{
  const pcl_ext::test::Shape ball = pcl_ext::test::sphere (0.4);
  const Eigen::Vector3d a (-0.6, 0.0, 0.0), b (0.6, 0.0, 0.0);
  const Sdf sdf = [&] (const Eigen::Vector3d& x) {
    return std::min ({ball.sdf (x - a), ball.sdf (x - b), capsule (x, a, b, 0.08)});
  };
  openvdb::FloatGrid::Ptr grid = gridOf (sdf, 1.1);
  IndexedMesh mesh;
  pcl_ext::numerics::meshNarrowBand (*grid, mesh);
  ASSERT_EQ (pcl_ext::numerics::analyzeMesh (mesh).euler, 2);
  const IndexedMesh kept = mesh;
  Samples s;
  s.add (*pcl_ext::test::translated (*ball.sample (8000, 3), a));
  s.add (*pcl_ext::test::translated (*ball.sample (8000, 4), b));
  const pcl_ext::numerics::PointIndex index (s.points);

  const auto r = pcl_ext::numerics::carveUnsupportedHandles (*grid, mesh, s.points, s.normals, index, parameters ());
  EXPECT_GT (r.regions, 0u);      // the rod was a candidate ...
  EXPECT_GT (r.split_refused, 0u); // ... refused because it would split the surface
  EXPECT_EQ (r.carved_regions, 0u);
  EXPECT_EQ (r.handles_removed, 0);
  EXPECT_EQ (mesh.vertices, kept.vertices);
  EXPECT_EQ (mesh.triangles, kept.triangles);
  EXPECT_LT (valueAt (*grid, Eigen::Vector3d::Zero ()), 0.0f);
}

// The torus and its rod, with samples on the rod's surface too: the data supports the handle.
TEST (HandleCarving, HandleTheSamplesSupportIsKept)
{
  const pcl_ext::test::Shape torus = pcl_ext::test::torus (1.0, 0.4);
  const double rod = 0.08;
  const Sdf sdf = [&] (const Eigen::Vector3d& x) {
    return std::min (torus.sdf (x), capsule (x, {-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, rod));
  };
  openvdb::FloatGrid::Ptr grid = gridOf (sdf, 1.5);
  IndexedMesh mesh;
  pcl_ext::numerics::meshNarrowBand (*grid, mesh);
  Samples s;
  s.add (*torus.sample (20000, 7));
  // The rod's surface across the hole, on a regular grid of 0.01 (as dense as the torus' samples).
  for (double x = -0.62; x <= 0.62; x += 0.01)
    for (int k = 0; k < 50; ++k)
    {
      const double t = 2.0 * M_PI * k / 50;
      const Eigen::Vector3d n (0.0, std::cos (t), std::sin (t));
      s.points.push_back (Eigen::Vector3d (x, 0.0, 0.0) + rod * n);
      s.normals.push_back (n);
    }
  const pcl_ext::numerics::PointIndex index (s.points);

  const auto r = pcl_ext::numerics::carveUnsupportedHandles (*grid, mesh, s.points, s.normals, index, parameters ());
  EXPECT_EQ (r.carved_regions, 0u);
  EXPECT_EQ (r.handles_removed, 0);
  EXPECT_EQ (pcl_ext::numerics::analyzeMesh (mesh).euler, -2);
  EXPECT_LT (valueAt (*grid, Eigen::Vector3d::Zero ()), 0.0f);
}

// A ball with a void inside it, a small ball beside it, and a thin shell around both: the mesh
// without the void, the small ball and the shell, erased from the grid, is what the grid then
// meshes to; the ball inside the removed shell stays.
TEST (HandleCarving, ComponentsRemovedFromTheMeshAreErasedFromTheGrid)
{
  const Eigen::Vector3d small_centre (0.75, 0.0, 0.0);
  const Sdf sdf = [&] (const Eigen::Vector3d& x) {
    const double ball = x.norm () - 0.5;
    const double with_void = std::max (ball, -(x.norm () - 0.2));
    const double small = (x - small_centre).norm () - 0.12;
    const double shell = std::abs (x.norm () - 1.1) - 0.05;
    return std::min ({with_void, small, shell});
  };
  openvdb::FloatGrid::Ptr grid = gridOf (sdf, 1.3);
  IndexedMesh mesh;
  pcl_ext::numerics::meshNarrowBand (*grid, mesh);
  std::vector<int> label;
  const std::size_t n = pcl_ext::numerics::labelComponents (mesh, label);
  ASSERT_EQ (n, 5u); // the ball, its void, the small ball, the shell's two sides
  // Keep the component with a vertex on the ball's outer surface (|x| = 0.5).
  std::vector<char> drop (n, 1);
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    if (std::abs (mesh.vertices[mesh.triangles[t][0]].norm () - 0.5) < kVoxel)
      drop[label[t]] = 0;
  ASSERT_EQ (std::count (drop.begin (), drop.end (), 0), 1);
  IndexedMesh removed;
  EXPECT_EQ (pcl_ext::numerics::removeComponents (mesh, label, drop, &removed), 4u);
  // The shell's outer side, the void and the small ball are erased; the shell's inner side bounds
  // the gap around the kept ball, which stays (the shell's erasure opens it to the outside).
  EXPECT_EQ (pcl_ext::numerics::eraseComponentsFromGrid (*grid, removed), 3u);
  IndexedMesh remeshed;
  pcl_ext::numerics::meshNarrowBand (*grid, remeshed);
  EXPECT_EQ (remeshed.vertices.size (), mesh.vertices.size ());
  EXPECT_EQ (remeshed.triangles.size (), mesh.triangles.size ());
  pcl_ext::test::expectClosedManifold (pcl_ext::numerics::analyzeMesh (remeshed), 0);
  EXPECT_LT (valueAt (*grid, Eigen::Vector3d::Zero ()), 0.0f);               // the void filled
  EXPECT_LT (valueAt (*grid, Eigen::Vector3d (0.35, 0.0, 0.0)), 0.0f);       // the ball kept
  EXPECT_GT (valueAt (*grid, small_centre), 0.0f);                           // the small ball gone
  EXPECT_GT (valueAt (*grid, Eigen::Vector3d (0.0, 1.1, 0.0)), 0.0f);        // the shell gone
}

} // namespace
