// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <pcl_ext/numerics/mesh_topology.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/console/print.h>

#include <gtest/gtest.h>

#include <cmath>

using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;
using pcl_ext::numerics::analyzeMesh;
namespace t = pcl_ext::test;

namespace {

// Named tolerances, in voxels of the finest level (h = bbox side / resolution).
constexpr double kMeanErrorVoxels = 0.15;  ///< mean |sdf| of the vertices
constexpr double kMaxErrorVoxels = 1.0;    ///< max |sdf| of the vertices
constexpr double kVolumeRelTol = 0.03;     ///< |V - V_analytic| / V_analytic
constexpr int kPoints = 4000;
constexpr std::uint32_t kSeed = 7;

template <typename PointT> IndexedMesh
reconstruct (const typename pcl::PointCloud<PointT>::Ptr& cloud, int resolution,
             pcl::LevelSetPDE<PointT>* configured = nullptr)
{
  pcl::LevelSetPDE<PointT> local;
  pcl::LevelSetPDE<PointT>& lsp = configured ? *configured : local;
  lsp.setInputCloud (cloud);
  lsp.setResolution (resolution);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  IndexedMesh out;
  pcl_ext::fromPolygonMesh (mesh, out);
  return out;
}

double
voxel (const t::Shape& shape, const pcl::PointCloud<pcl::PointNormal>& cloud, int resolution)
{
  Eigen::Vector3f lo = cloud[0].getVector3fMap (), hi = lo;
  for (const auto& p : cloud)
  {
    lo = lo.cwiseMin (p.getVector3fMap ());
    hi = hi.cwiseMax (p.getVector3fMap ());
  }
  return (hi - lo).maxCoeff () / resolution;
}

void
expectClosedManifold (const MeshTopology& topo, int genus)
{
  EXPECT_GT (topo.faces, 0u);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (topo.non_manifold_edges, 0u);
  EXPECT_EQ (topo.non_manifold_vertices, 0u);
  EXPECT_EQ (topo.inconsistent_edges, 0u);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_EQ (topo.euler, 2 - 2 * genus);
  EXPECT_GT (topo.signed_volume, 0.0) << "normals must point outward";
}

} // namespace

TEST (LevelSetPDE, SphereClosedAccurateOutward)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (kPoints, kSeed);
  for (int res : {32, 64})
  {
    const IndexedMesh mesh = reconstruct<pcl::PointNormal> (cloud, res);
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    const t::SurfaceError err = t::surfaceError (mesh, shape);
    const double h = voxel (shape, *cloud, res);
    EXPECT_LT (err.mean, kMeanErrorVoxels * h) << "res " << res;
    EXPECT_LT (err.max, kMaxErrorVoxels * h) << "res " << res;
    EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
    std::printf ("res %d: V=%zu mean=%.3g max=%.3g (h=%.3g) vol=%.4f/%.4f\n", res, topo.vertices, err.mean, err.max, h, topo.signed_volume, shape.volume);
  }
}
