// SPDX-License-Identifier: BSD-3-Clause
// A point type the library does not precompile (pcl::PointXYZI, pcl::PointXYZINormal): with
// PCL_EXT_NO_PRECOMPILE (or PCL_NO_PRECOMPILE, as in PCL) defined before the headers, the
// implementation is compiled here and both classes work. (Without it the headers declare only the
// precompiled types, and such a program does not link.)
#define PCL_EXT_NO_PRECOMPILE // PCL_NO_PRECOMPILE works too, but also makes PCL compile its own templates here
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/tv_spline.h>

#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/common/io.h>

#include <gtest/gtest.h>

namespace t = pcl_ext::test;

namespace {

constexpr int kPoints = 3000;
constexpr std::uint32_t kSeed = 5;
constexpr int kResolution = 32;
constexpr double kMeanErrorCells = 0.25; ///< mean |sdf| of the vertices, in cells of the resolution

template <typename Reconstructor, typename CloudPtr> void
expectSphere (Reconstructor& r, const CloudPtr& cloud)
{
  r.setInputCloud (cloud);
  r.setResolution (kResolution);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  pcl_ext::numerics::IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  t::expectClosedManifold (pcl_ext::numerics::analyzeMesh (m), 0);
  // Unit sphere: the box side is 2, a cell 2 / kResolution.
  EXPECT_LT (t::surfaceError (m, t::sphere ()).mean, kMeanErrorCells * 2.0 / kResolution);
}

/// The sphere's samples as \a PointOut (intensity 0.5; normals copied when it has them).
template <typename PointOut> typename pcl::PointCloud<PointOut>::Ptr
sphereAs ()
{
  const auto truth = t::sphere ().sample (kPoints, kSeed);
  auto cloud = std::make_shared<pcl::PointCloud<PointOut>> ();
  pcl::copyPointCloud (*truth, *cloud);
  for (auto& q : *cloud)
    q.intensity = 0.5f;
  return cloud;
}

} // namespace

TEST (CustomPointType, LevelSetPDEOnPointXYZI)
{
  pcl::LevelSetPDE<pcl::PointXYZI> lsp;
  expectSphere (lsp, sphereAs<pcl::PointXYZI> ());
}

TEST (CustomPointType, TVSplineOnPointXYZINormal)
{
  pcl::TVSpline<pcl::PointXYZINormal> tvs;
  expectSphere (tvs, sphereAs<pcl::PointXYZINormal> ());
}
