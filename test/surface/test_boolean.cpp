// SPDX-License-Identifier: BSD-3-Clause
// Boolean operations between data sets (issue 12): two overlapping spheres, whose union,
// intersection (a lens) and difference have closed-form volumes, reconstructed by both methods.
#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/boolean.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/tv_spline.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using pcl_ext::BooleanOperation;
using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;
using pcl_ext::numerics::analyzeMesh;
namespace t = pcl_ext::test;

namespace {

constexpr double kRadius = 1.0;
constexpr double kCentreDistance = 1.0;  ///< the spheres' centres (-0.5, 0, 0) and (0.5, 0, 0)
constexpr int kResolution = 256;         ///< cells along each sphere's bounding box (issue 12)
constexpr double kVolumeRelTol = 0.005;  ///< |V - V_analytic| / V_analytic (issue 12: 0.5 %)
constexpr double kCreaseVoxels = 1.0;    ///< max |sdf| of a Boolean's vertices, in voxels (crease included)
constexpr int kPoints = 20000;           ///< per sphere: spacing ~0.025, 3 voxels at 256
constexpr std::uint32_t kSeedA = 11, kSeedB = 12;
constexpr int kCoarseResolution = 48;    ///< the disjoint / nested cases test topology only

const double kPi = std::acos (-1.0);

double sphereVolume (double r) { return 4.0 / 3.0 * kPi * r * r * r; }

pcl::PointCloud<pcl::PointNormal>::Ptr
sphereAt (double radius, const Eigen::Vector3d& centre, int points, std::uint32_t seed)
{
  return t::translated (*t::sphere (radius).sample (points, seed), centre);
}

IndexedMesh
indexed (const pcl::PolygonMesh& mesh)
{
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  return m;
}

/// Largest |sdf| of the vertices of \a mesh for the analytic result of \a op on the two spheres.
double
booleanError (const IndexedMesh& mesh, BooleanOperation op, const Eigen::Vector3d& ca, const Eigen::Vector3d& cb)
{
  double worst = 0.0;
  for (const auto& v : mesh.vertices)
  {
    const double a = (v - ca).norm () - kRadius, b = (v - cb).norm () - kRadius;
    const double d = op == BooleanOperation::Union ? std::min (a, b)
                   : op == BooleanOperation::Intersection ? std::max (a, b) : std::max (a, -b);
    worst = std::max (worst, std::abs (d));
  }
  return worst;
}

double
fieldVoxel (const pcl_ext::numerics::ImplicitField& f)
{
  return f.grid ()->voxelSize ()[0] * f.frame ().scale;
}

/// The two spheres reconstructed once per method; each test combines the fields.
template <typename Method>
struct OverlappingSpheres
{
  const Eigen::Vector3d ca{-0.5 * kCentreDistance, 0.0, 0.0}, cb{0.5 * kCentreDistance, 0.0, 0.0};
  pcl_ext::numerics::ImplicitField fa, fb;

  explicit OverlappingSpheres (Method& method)
  {
    for (int i = 0; i < 2; ++i)
    {
      method.setInputCloud (sphereAt (kRadius, i == 0 ? ca : cb, kPoints, i == 0 ? kSeedA : kSeedB));
      pcl::PolygonMesh mesh;
      method.reconstruct (mesh);
      EXPECT_FALSE (mesh.polygons.empty ()) << method.getLastError ();
      (i == 0 ? fa : fb) = method.getImplicitField ();
    }
  }

  void expectVolumes (const char* method_name) const
  {
    const double lens = t::lensVolume (kRadius, kCentreDistance);
    const double ball = sphereVolume (kRadius);
    const struct
    {
      BooleanOperation op;
      double volume;
    } cases[] = {{BooleanOperation::Union, 2.0 * ball - lens},
                 {BooleanOperation::Intersection, lens},
                 {BooleanOperation::Difference, ball - lens}};
    for (const auto& c : cases)
    {
      SCOPED_TRACE (std::string (method_name) + " " + pcl_ext::numerics::toString (c.op));
      pcl::PolygonMesh out;
      pcl_ext::numerics::BooleanResult r;
      std::string error;
      ASSERT_TRUE (pcl_ext::booleanMesh (fa, fb, c.op, out, 0.0, &r, &error)) << error;
      EXPECT_TRUE (error.empty ());
      const double voxel = std::min (fieldVoxel (fa), fieldVoxel (fb));
      EXPECT_NEAR (r.voxel, voxel, 1e-9 * voxel) << "the finer of the two fields' voxels";
      const IndexedMesh mesh = indexed (out);
      const MeshTopology topo = analyzeMesh (mesh);
      t::expectClosedManifold (topo, 0);
      EXPECT_EQ (r.components, 1);
      EXPECT_NEAR (topo.signed_volume, c.volume, kVolumeRelTol * c.volume);
      std::cout << method_name << " " << pcl_ext::numerics::toString (c.op) << ": volume error "
                << 100.0 * (topo.signed_volume / c.volume - 1.0) << " %, max |sdf| "
                << booleanError (mesh, c.op, ca, cb) / voxel << " voxels\n";
      EXPECT_LT (booleanError (mesh, c.op, ca, cb), kCreaseVoxels * voxel);
      // The combined field is a level set like the others: negative inside, in world units.
      const Eigen::Vector3d inside = c.op == BooleanOperation::Difference ? Eigen::Vector3d (-1.0, 0.0, 0.0)
                                                                         : Eigen::Vector3d::Zero ();
      EXPECT_LT (r.field.signedDistance (inside), 0.0);
      EXPECT_GT (r.field.signedDistance (Eigen::Vector3d (0.0, 0.0, 1.5)), 0.0);
    }
  }
};

} // namespace

TEST (Boolean, LevelSetPDEUnionIntersectionDifferenceOfTwoSpheres)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setResolution (kResolution);
  OverlappingSpheres<pcl::LevelSetPDE<pcl::PointNormal>> s (lsp);
  s.expectVolumes ("levelset");
}

TEST (Boolean, TVSplineUnionIntersectionDifferenceOfTwoSpheres)
{
  // TVSpline's resolution counts spline cells; its field is sampled at half a cell, so 128 cells
  // give the voxel of LevelSetPDE at 256 (and 256 cells would take 4 times as long).
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (kResolution / 2);
  OverlappingSpheres<pcl::TVSpline<pcl::PointNormal>> s (tvs);
  s.expectVolumes ("tvspline");
}

TEST (Boolean, DisjointInputsGiveTwoComponentsAndAnEmptyIntersectionIsAnError)
{
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setResolution (kCoarseResolution);
  const auto a = t::dropNormals (*sphereAt (kRadius, Eigen::Vector3d (-1.5, 0.0, 0.0), 2000, kSeedA));
  const auto b = t::dropNormals (*sphereAt (kRadius, Eigen::Vector3d (1.5, 0.0, 0.0), 2000, kSeedB));

  pcl::PolygonMesh mesh;
  pcl_ext::numerics::BooleanResult r;
  ASSERT_TRUE (pcl_ext::reconstructBoolean (lsp, a, b, BooleanOperation::Union, mesh, 0.0, &r));
  const MeshTopology topo = analyzeMesh (indexed (mesh));
  EXPECT_TRUE (topo.closed ());
  EXPECT_TRUE (topo.manifold ());
  EXPECT_EQ (topo.components, 2u);
  EXPECT_EQ (r.components, 2);
  EXPECT_EQ (topo.euler, 4) << "two spheres";
  EXPECT_NEAR (topo.signed_volume, 2.0 * sphereVolume (kRadius), 0.03 * 2.0 * sphereVolume (kRadius));

  std::string error;
  EXPECT_FALSE (pcl_ext::reconstructBoolean (lsp, a, b, BooleanOperation::Intersection, mesh, 0.0, nullptr, &error));
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_EQ (mesh.cloud.width * mesh.cloud.height, 0u);
  EXPECT_NE (error.find ("intersection of the two surfaces is empty"), std::string::npos) << error;

  // A minus a disjoint B is A.
  ASSERT_TRUE (pcl_ext::reconstructBoolean (lsp, a, b, BooleanOperation::Difference, mesh));
  const MeshTopology diff = analyzeMesh (indexed (mesh));
  t::expectClosedManifold (diff, 0);
  EXPECT_NEAR (diff.signed_volume, sphereVolume (kRadius), 0.03 * sphereVolume (kRadius));
}

TEST (Boolean, NestedInputsAndFailedReconstructionsAreReported)
{
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setResolution (kCoarseResolution);
  const auto small = t::dropNormals (*sphereAt (0.5, Eigen::Vector3d::Zero (), 2000, kSeedA));
  const auto big = t::dropNormals (*sphereAt (kRadius, Eigen::Vector3d::Zero (), 2000, kSeedB));
  pcl::PolygonMesh mesh;
  std::string error;
  EXPECT_FALSE (pcl_ext::reconstructBoolean (lsp, small, big, BooleanOperation::Difference, mesh, 0.0, nullptr, &error));
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (error.find ("first surface lies inside the second"), std::string::npos) << error;

  // The other way round: a hollow ball (two surfaces, one inside the other, genus 0 each).
  ASSERT_TRUE (pcl_ext::reconstructBoolean (lsp, big, small, BooleanOperation::Difference, mesh, 0.0, nullptr, &error));
  const MeshTopology shell = analyzeMesh (indexed (mesh));
  EXPECT_TRUE (shell.closed ());
  EXPECT_EQ (shell.components, 2u);
  EXPECT_EQ (shell.euler, 4);
  const double v = sphereVolume (kRadius) - sphereVolume (0.5);
  EXPECT_NEAR (shell.signed_volume, v, 0.05 * v);

  // An empty second cloud: the reconstruction's own error, named.
  auto empty = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  EXPECT_FALSE (pcl_ext::reconstructBoolean (lsp, big, empty, BooleanOperation::Union, mesh, 0.0, nullptr, &error));
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_EQ (error.rfind ("second cloud: ", 0), 0u) << error;

  // Fields that were never computed.
  EXPECT_FALSE (pcl_ext::booleanMesh (pcl_ext::numerics::ImplicitField (), lsp.getImplicitField (),
                                      BooleanOperation::Union, mesh, 0.0, nullptr, &error));
  EXPECT_NE (error.find ("first field is empty"), std::string::npos) << error;
}
