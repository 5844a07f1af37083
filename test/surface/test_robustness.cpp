// SPDX-License-Identifier: BSD-3-Clause
// Failure classes of issue 9 on procedural shapes: outliers must be dropped without losing surface
// samples, strays far away must not decide the domain, and neither may add components.
#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/tv_spline.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::analyzeMesh;
namespace t = pcl_ext::test;

namespace {

constexpr std::uint32_t kSeed = 11;
constexpr double kOutlierFraction = 0.02;   ///< the corpus' outlier variant
/// An outlier farther than this from the surface (radius-1 shapes, 20 000 points: spacing ~0.025,
/// link distance ~0.12) has no surface sample within the link distance and must be flagged.
constexpr double kClearlyOff = 0.25;
constexpr double kMinFlaggedShare = 0.6;    ///< of all outliers (the rest lie near the surface)
constexpr double kMeanErrorCells = 0.25;    ///< mean |sdf| of the vertices, in finest cells
constexpr double kStrayDistance = 30.0;     ///< strays at 30 bounding-box diagonals
constexpr double kHoleVolumeRelTol = 0.05;  ///< |V - V_torus| / V_torus with eight faired holes
constexpr int kSheetsResolution = 160;        ///< two plates 0.1 apart: 8 finest voxels, 5 coarsest

std::vector<Eigen::Vector3d>
positions (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : cloud)
    out.emplace_back (p.x, p.y, p.z);
  return out;
}

IndexedMesh
toIndexed (const pcl::PolygonMesh& mesh)
{
  IndexedMesh out;
  pcl_ext::fromPolygonMesh (mesh, out);
  return out;
}

/// reconstruct() of any of the classes at \a resolution, as an IndexedMesh.
template <typename Reconstructor, typename CloudPtr> IndexedMesh
reconstructAt (Reconstructor& r, const CloudPtr& cloud, int resolution)
{
  r.setInputCloud (cloud);
  r.setResolution (resolution);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  return toIndexed (mesh);
}

/// reconstructAt with one change \a set made to \a lsp's parameters first.
template <typename CloudPtr, typename Set> IndexedMesh
reconstructWith (pcl::LevelSetPDE<pcl::PointNormal>& lsp, const CloudPtr& cloud, int resolution, const Set& set)
{
  auto p = lsp.getParameters ();
  set (p);
  lsp.setParameters (p);
  return reconstructAt (lsp, cloud, resolution);
}

/// LevelSetPDE at its defaults at \a resolution, where the simple-erosion retry must have run and
/// been kept: \a topo is the mesh's (a fatal failure when the mesh is empty).
template <typename CloudPtr> void
expectSimpleRetryKept (pcl::LevelSetPDE<pcl::PointNormal>& lsp, const CloudPtr& cloud, int resolution,
                       pcl_ext::numerics::MeshTopology& topo)
{
  const IndexedMesh m = reconstructAt (lsp, cloud, resolution);
  ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
  topo = analyzeMesh (m);
  EXPECT_TRUE (lsp.getLastResult ().simple_retry);
}

void
expectOnShape (const IndexedMesh& mesh, const t::Shape& shape, double cell)
{
  const t::SurfaceError e = t::surfaceError (mesh, shape);
  EXPECT_LT (e.mean, kMeanErrorCells * cell) << shape.name;
}

/// Clean, noisy, sparse, open and thin surfaces without a single outlier: neither outlier rule
/// may flag a sample of them.
struct SurfaceCase
{
  const char* what;
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud;
};
std::vector<SurfaceCase>
surfacesWithoutOutliers ()
{
  return {
    {"sphere 20000", t::sphere ().sample (20000, kSeed)},
    {"torus 20000", t::torus ().sample (20000, kSeed)},
    {"genus two 20000", t::genusTwo ().sample (20000, kSeed)},
    {"sparse sphere 300", t::sphere ().sample (300, kSeed)},
    {"noisy sphere (sigma 2 % of the radius)", t::addNoise (*t::sphere ().sample (20000, kSeed), 0.02, kSeed)},
    {"sphere with two caps removed", t::sphereWithoutCaps ().sample (20000, kSeed)},
    {"cube (creases, face normals) 20000", t::box (Eigen::Vector3d (1.0, 1.0, 1.0)).sample (20000, kSeed)},
    {"plate 1.5 spacings thick 20000", t::box (Eigen::Vector3d (1.0, 1.0, 0.015)).sample (20000, kSeed)},
    {"thin rod dumbbell 20000", t::dumbbell (0.05).sample (20000, kSeed)},
  };
}

} // namespace

TEST (FindOutliers, CleanNoisyAndSparseShapesLoseNoPoint)
{
  for (const SurfaceCase& c : surfacesWithoutOutliers ())
  {
    std::vector<char> flags;
    EXPECT_EQ (pcl_ext::detail::findOutliers (positions (*c.cloud), flags), 0u) << c.what;
  }
}

TEST (FindOutliers, UniformOutliersAreFlaggedAndSurfaceSamplesKept)
{
  const t::Shape shape = t::sphere ();
  const auto clean = shape.sample (20000, kSeed);
  const auto noisy = t::addOutliers (*clean, kOutlierFraction, kSeed);
  std::vector<char> flags;
  const std::size_t count = pcl_ext::detail::findOutliers (positions (*noisy), flags);
  const std::size_t n_outliers = noisy->size () - clean->size ();
  std::size_t surface_flagged = 0, far = 0, far_flagged = 0;
  for (std::size_t i = 0; i < noisy->size (); ++i)
  {
    if (i < clean->size ())
    {
      surface_flagged += flags[i];
      continue;
    }
    const Eigen::Vector3d p ((*noisy)[i].x, (*noisy)[i].y, (*noisy)[i].z);
    if (std::abs (shape.sdf (p)) > kClearlyOff)
    {
      ++far;
      far_flagged += flags[i];
    }
  }
  EXPECT_EQ (surface_flagged, 0u);
  EXPECT_EQ (far_flagged, far) << "outliers farther than " << kClearlyOff << " from the sphere kept";
  EXPECT_GE (static_cast<double> (count), kMinFlaggedShare * static_cast<double> (n_outliers));
}

namespace {

std::vector<Eigen::Vector3d>
normalsOf (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : cloud)
    out.emplace_back (p.normal_x, p.normal_y, p.normal_z);
  return out;
}

/// The unit sphere's \a clean samples plus \a count strays within \a reach of the surface (inside
/// the cluster link, so findOutliers keeps them), each with a random normal more than 60 degrees
/// from the surface's: the corpus' uniform outliers that land next to the surface.
pcl::PointCloud<pcl::PointNormal>::Ptr
addNearSurfaceStrays (const pcl::PointCloud<pcl::PointNormal>& clean, int count, double reach, std::uint32_t seed)
{
  std::mt19937 rng (seed);
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (clean);
  for (int i = 0; i < count; ++i)
  {
    const auto& base = clean[rng () % clean.size ()];
    const Eigen::Vector3d d = base.getVector3fMap ().cast<double> ().normalized ();
    const double t = (static_cast<double> (rng ()) + 0.5) / 4294967296.0;
    const Eigen::Vector3d p = (1.0 + (2.0 * t - 1.0) * reach) * d;
    // A random direction (z and azimuth from two raw draws), outside the 60-degree cone of the
    // surface normal so that every stray is astray.
    Eigen::Vector3d n;
    do
    {
      const double z = 2.0 * (static_cast<double> (rng ()) + 0.5) / 4294967296.0 - 1.0;
      const double phi = 6.283185307179586 * (static_cast<double> (rng ()) + 0.5) / 4294967296.0;
      const double r = std::sqrt (std::max (0.0, 1.0 - z * z));
      n = Eigen::Vector3d (r * std::cos (phi), r * std::sin (phi), z);
    } while (n.dot (d) > 0.5);
    pcl::PointNormal q;
    q.getVector3fMap () = p.cast<float> ();
    q.getNormalVector3fMap () = n.cast<float> ();
    out->push_back (q);
  }
  out->width = static_cast<std::uint32_t> (out->size ());
  out->height = 1;
  return out;
}

constexpr int kNearStrays = 200;        ///< 1 % of 20 000 samples
constexpr double kNearReach = 0.06;     ///< ~2.5 sample spacings of 20 000 points on the unit sphere
/// Share of those strays findNormalOutliers must flag: two strays next to each other may agree
/// with each other (about 16 neighbours x 1 % x 1/4 of them), and such pairs stay.
constexpr double kNearFlaggedShare = 0.9;

} // namespace

TEST (FindNormalOutliers, SurfaceSamplesKeepTheirNormals)
{
  for (const SurfaceCase& c : surfacesWithoutOutliers ())
  {
    std::vector<char> flags;
    EXPECT_EQ (pcl_ext::detail::findNormalOutliers (positions (*c.cloud), normalsOf (*c.cloud), flags), 0u) << c.what;
  }
}

TEST (FindNormalOutliers, StraysNextToTheSurfaceAreFlagged)
{
  const auto clean = t::sphere ().sample (20000, kSeed);
  const auto cloud = addNearSurfaceStrays (*clean, kNearStrays, kNearReach, kSeed);
  std::vector<char> cluster_flags;
  EXPECT_EQ (pcl_ext::detail::findOutliers (positions (*cloud), cluster_flags), 0u)
    << "the strays lie inside the cluster link: this case is findNormalOutliers' alone";
  std::vector<char> flags;
  const std::size_t count = pcl_ext::detail::findNormalOutliers (positions (*cloud), normalsOf (*cloud), flags);
  std::size_t surface_flagged = 0;
  for (std::size_t i = 0; i < clean->size (); ++i)
    surface_flagged += flags[i];
  EXPECT_EQ (surface_flagged, 0u);
  EXPECT_GE (static_cast<double> (count), kNearFlaggedShare * kNearStrays);
}

TEST (FindNormalOutliers, UnorientedNormalsAreNotCalledOutliers)
{
  const auto cloud = t::scrambleOrientation (*t::sphere ().sample (20000, kSeed));
  std::vector<char> flags;
  EXPECT_EQ (pcl_ext::detail::findNormalOutliers (positions (*cloud), normalsOf (*cloud), flags), 0u);
}

TEST (TVSpline, StraysNextToTheSurfaceMakeNoHandleOrBubble)
{
  const t::Shape shape = t::sphere ();
  const auto clean = shape.sample (20000, kSeed);
  const auto cloud = addNearSurfaceStrays (*clean, kNearStrays, kNearReach, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  const IndexedMesh m = reconstructAt (tvs, cloud, 64);
  EXPECT_GE (static_cast<double> (tvs.getLastResult ().outliers_removed), kNearFlaggedShare * kNearStrays);
  ASSERT_FALSE (m.triangles.empty ()) << tvs.getLastError ();
  t::expectClosedManifold (analyzeMesh (m), 0);
  expectOnShape (m, shape, t::cellSize (*clean, 64));
}

TEST (LevelSetPDE, OutliersMakeNoComponents)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = t::addOutliers (*shape.sample (20000, kSeed), kOutlierFraction, kSeed);
  for (bool normals : {true, false})
  {
    pcl::PolygonMesh mesh;
    pcl::LevelSetPDE<pcl::PointXYZ> xyz;
    pcl::LevelSetPDE<pcl::PointNormal> with;
    if (normals)
    {
      with.setInputCloud (cloud);
      with.setResolution (64);
      with.reconstruct (mesh);
      EXPECT_GT (with.getLastResult ().outliers_removed, 0u);
    }
    else
    {
      xyz.setInputCloud (t::dropNormals (*cloud));
      xyz.setResolution (64);
      xyz.reconstruct (mesh);
      EXPECT_GT (xyz.getLastResult ().outliers_removed, 0u);
    }
    const IndexedMesh m = toIndexed (mesh);
    ASSERT_FALSE (m.triangles.empty ()) << (normals ? "with normals" : "without normals");
    t::expectClosedManifold (analyzeMesh (m), 0);
    expectOnShape (m, shape, t::cellSize (*shape.sample (20000, kSeed), 64));
  }
}

TEST (LevelSetPDE, OutlierRemovalCanBeTurnedOff)
{
  const auto cloud = t::addOutliers (*t::sphere ().sample (5000, kSeed), kOutlierFraction, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setRemoveOutliers (false);
  EXPECT_FALSE (lsp.getRemoveOutliers ());
  lsp.setInputCloud (cloud);
  lsp.setResolution (32);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  EXPECT_EQ (lsp.getLastResult ().outliers_removed, 0u);
}

TEST (LevelSetPDE, FarStraysDoNotDecideTheDomain)
{
  const t::Shape shape = t::torus ();
  const auto clean = shape.sample (10000, kSeed);
  const auto cloud = t::addStrays (*clean, 5, kStrayDistance, kSeed);
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  const IndexedMesh m = reconstructAt (lsp, t::dropNormals (*cloud), 64);
  EXPECT_EQ (lsp.getLastResult ().outliers_removed, 5u);
  ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
  t::expectClosedManifold (analyzeMesh (m), 1);
  expectOnShape (m, shape, t::cellSize (*clean, 64));
}

TEST (TVSpline, OutliersAndStraysMakeNoComponents)
{
  const t::Shape shape = t::sphere ();
  const auto clean = shape.sample (20000, kSeed);
  const auto cloud = t::addStrays (*t::addOutliers (*clean, kOutlierFraction, kSeed), 5, kStrayDistance, kSeed + 1);
  pcl::TVSpline<pcl::PointNormal> tvs;
  const IndexedMesh m = reconstructAt (tvs, cloud, 32);
  EXPECT_GT (tvs.getLastResult ().outliers_removed, 5u);
  ASSERT_FALSE (m.triangles.empty ()) << tvs.getLastError ();
  t::expectClosedManifold (analyzeMesh (m), 0);
  expectOnShape (m, shape, t::cellSize (*clean, 32));
}

namespace {

/// \a holes holes of radius \a radius cut around farthest-point-spread samples (deterministic).
pcl::PointCloud<pcl::PointNormal>::Ptr
cutHoles (const pcl::PointCloud<pcl::PointNormal>& cloud, int holes, double radius)
{
  std::vector<Eigen::Vector3d> p = positions (cloud);
  std::vector<double> d2 (p.size (), std::numeric_limits<double>::infinity ());
  std::size_t seed = 0;
  std::vector<Eigen::Vector3d> centres;
  for (int h = 0; h < holes; ++h)
  {
    centres.push_back (p[seed]);
    std::size_t far = 0;
    for (std::size_t i = 0; i < p.size (); ++i)
    {
      d2[i] = std::min (d2[i], (p[i] - p[seed]).squaredNorm ());
      if (d2[i] > d2[far])
        far = i;
    }
    seed = far;
  }
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  for (std::size_t i = 0; i < p.size (); ++i)
    if (d2[i] > radius * radius)
      out->push_back (cloud[i]);
  out->width = static_cast<std::uint32_t> (out->size ());
  out->height = 1;
  return out;
}

/// Two flat boxes 2 x 2 x \a thickness stacked along z with \a gap between them: close parallel
/// sheets; \a n samples uniform by area with the faces' outward normals (raw mt19937 draws).
pcl::PointCloud<pcl::PointNormal>::Ptr
twoSheets (double thickness, double gap, int n)
{
  std::mt19937 rng (kSeed);
  auto u = [&rng] { return (static_cast<double> (rng ()) + 0.5) / 4294967296.0; };
  const double h = 0.5 * thickness;
  const double big = 4.0, side = 2.0 * thickness, total = 2.0 * big + 4.0 * side; // areas of the faces
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  for (int i = 0; i < n; ++i)
  {
    const double z0 = (i % 2 == 0 ? -1.0 : 1.0) * (h + 0.5 * gap);
    const double pick = u () * total, a = 2.0 * u () - 1.0, b = 2.0 * u () - 1.0;
    Eigen::Vector3d p, nrm;
    if (pick < 2.0 * big) // top or bottom
    {
      const double sz = pick < big ? 1.0 : -1.0;
      p = Eigen::Vector3d (a, b, z0 + sz * h);
      nrm = Eigen::Vector3d (0, 0, sz);
    }
    else
    {
      const int f = std::min (3, static_cast<int> ((pick - 2.0 * big) / side));
      const double t = b * h; // height on the side face
      const double sgn = f % 2 == 0 ? 1.0 : -1.0;
      p = f < 2 ? Eigen::Vector3d (sgn, a, z0 + t) : Eigen::Vector3d (a, sgn, z0 + t);
      nrm = f < 2 ? Eigen::Vector3d (sgn, 0, 0) : Eigen::Vector3d (0, sgn, 0);
    }
    pcl::PointNormal q;
    q.getVector3fMap () = p.cast<float> ();
    q.getNormalVector3fMap () = nrm.cast<float> ();
    q.curvature = 0.f;
    out->push_back (q);
  }
  out->width = static_cast<std::uint32_t> (out->size ());
  out->height = 1;
  return out;
}

} // namespace

TEST (LevelSetPDE, HolesDoNotLetTheOutsideFloodIn)
{
  // A torus (two "limbs" around the hole) with eight holes of radius 0.3 (7 % of the diagonal,
  // 14 % of the samples): the winding number of the oriented samples keeps the flood out of the tube.
  const t::Shape shape = t::torus ();
  const auto full = shape.sample (20000, kSeed);
  const auto cloud = cutHoles (*full, 8, 0.3);
  ASSERT_LT (cloud->size (), full->size () * 0.9);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (96);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  const IndexedMesh m = toIndexed (mesh);
  ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
  ASSERT_FALSE (lsp.getLevelStatistics ().empty ());
  EXPECT_TRUE (lsp.getLevelStatistics ().front ().winding_number);
  EXPECT_EQ (lsp.getLevelStatistics ().front ().closing_radius, 0);
  const auto topo = analyzeMesh (m);
  t::expectClosedManifold (topo, 1);
  EXPECT_NEAR (topo.signed_volume, shape.volume, kHoleVolumeRelTol * shape.volume);
}

TEST (LevelSetPDE, ThinTubeStaysWhole)
{
  // Tube diameter 0.12 on a box of 2.12: 7.2 finest voxels at 128, 4.5 at the coarsest level.
  // (At 96, 3.4 coarsest voxels, the coarse flow collapses the tube and the class fails.)
  const t::Shape shape = t::torus (1.0, 0.06);
  const auto cloud = shape.sample (20000, kSeed);
  for (bool normals : {true, false})
  {
    pcl::PolygonMesh mesh;
    if (normals)
    {
      pcl::LevelSetPDE<pcl::PointNormal> lsp;
      lsp.setInputCloud (cloud);
      lsp.setResolution (128);
      lsp.reconstruct (mesh);
    }
    else
    {
      pcl::LevelSetPDE<pcl::PointXYZ> lsp;
      lsp.setInputCloud (t::dropNormals (*cloud));
      lsp.setResolution (128);
      lsp.reconstruct (mesh);
    }
    const IndexedMesh m = toIndexed (mesh);
    ASSERT_FALSE (m.triangles.empty ()) << (normals ? "with normals" : "without normals");
    t::expectClosedManifold (analyzeMesh (m), 1);
  }
}

TEST (LevelSetPDE, NarrowHandleHoleStaysOpen)
{
  // A fat torus whose hole is 0.1 across on a box of 3.9: 5.1 voxels at 200, 3.2 at the coarsest
  // level of two (125). Tagged on the coarse voxels, the shell around the samples and the coarse
  // flow close the hole (genus 0); the winding number on the finest level keeps it.
  const t::Shape shape = t::torus (1.0, 0.95);
  const auto cloud = shape.sample (20000, kSeed);
  for (bool finest : {true, false})
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh m = reconstructWith (lsp, cloud, 200, [&] (auto& p) { p.winding_finest = finest; });
    ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
    const auto topo = analyzeMesh (m);
    ASSERT_TRUE (lsp.getLevelStatistics ().front ().winding_number);
    if (finest)
      t::expectClosedManifold (topo, 1);
    else
      EXPECT_EQ (topo.euler, 2) << "the coarse start no longer closes this hole: narrow it to keep the contrast";
  }
}

TEST (LevelSetPDE, CloseParallelSheetsStayApart)
{
  // Two plates 2 x 2 x 0.1, 0.1 apart: the gap is 8 finest voxels at 160 (5 at the coarsest level).
  const auto cloud = twoSheets (0.1, 0.1, 30000);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (kSheetsResolution);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  const IndexedMesh m = toIndexed (mesh);
  ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
  const auto topo = analyzeMesh (m);
  EXPECT_EQ (topo.components, 2u);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (topo.non_manifold_edges, 0u);
  EXPECT_EQ (topo.euler, 4); // two spheres
}

TEST (LevelSetPDE, AHolePunchedByTheFlowIsPutBackOrUndoneByErodingThroughSimplePoints)
{
  // A cup whose well has a floor kFloorVoxels thick at 48 cells: the winding number's start holds
  // the floor (one component, genus 0), and the free flow punches it (a handle, chi 0 or less;
  // without the retry the result must show it). With the retry (the default) the level runs
  // again eroding through simple points only, which cannot open a tunnel, and the hole, a cluster
  // that run kept and whose adding back closes a tunnel, in the floor the samples show on both
  // faces, is put back into the free flow's result (restore_punched_walls): one closed genus-0
  // surface holding the cup's volume, the restored wall reported. Without restore_punched_walls
  // the simple run itself is kept, with the same topology.
  constexpr double kFloorVoxels = 1.1, kVolumeRelTol = 0.03;
  constexpr int kRes = 48, kCupPoints = 30000;
  const t::Shape shape = t::cup (kFloorVoxels * 1.2 / kRes); // the cup spans 1.2
  const auto cloud = shape.sample (kCupPoints, kSeed);
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh m = reconstructWith (lsp, cloud, kRes, [&] (auto& p) { p.simple_erosion_retry = false; });
    ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
    const auto topo = analyzeMesh (m);
    const auto& r = lsp.getLastResult ();
    EXPECT_EQ (r.initial_components, 1u);
    EXPECT_EQ (r.initial_euler, 2);
    EXPECT_EQ (topo.components, 1u);
    EXPECT_LT (topo.euler, 2) << "the floor is no longer punched: pick a thinner one to keep testing the retry";
    EXPECT_FALSE (r.simple_retry);
  }
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh m = reconstructAt (lsp, cloud, kRes);
    ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
    EXPECT_GT (lsp.getLastResult ().restored_walls, 0u);
    EXPECT_FALSE (lsp.getLastResult ().simple_retry);
    const auto topo = analyzeMesh (m);
    t::expectClosedManifold (topo, 0);
    EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
  }
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  auto p = lsp.getParameters ();
  p.restore_punched_walls = false;
  lsp.setParameters (p);
  pcl_ext::numerics::MeshTopology topo;
  expectSimpleRetryKept (lsp, cloud, kRes, topo);
  if (HasFatalFailure ())
    return;
  EXPECT_EQ (lsp.getLastResult ().restored_walls, 0u);
  t::expectClosedManifold (topo, 0);
  EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
}

TEST (LevelSetPDE, ASplitByTheFlowIsReportedOrUndoneByErodingThroughSimplePoints)
{
  // Two balls joined by a rod a voxel across at 72: the initial surface holds the rod (the shell
  // around its samples), and the free flow pinches it off - into pieces or away. Without the
  // retry (simple_erosion_retry false) the class must say so: the result counts the initial
  // surface's components (1) and the final mesh's, and the caller sees the difference. With it
  // (the default), the level runs again eroding through simple points only, which cannot split the
  // start: one closed surface of genus 0, the retry reported.
  const auto cloud = t::dumbbell (0.02).sample (20000, kSeed);
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh m = reconstructWith (lsp, cloud, 72, [&] (auto& p) { p.simple_erosion_retry = false; });
    ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
    const auto topo = analyzeMesh (m);
    const auto& r = lsp.getLastResult ();
    EXPECT_EQ (r.initial_components, 1u);
    EXPECT_EQ (r.components, topo.components);
    EXPECT_FALSE (r.simple_retry);
    EXPECT_GT (topo.components, 1u) << "the case no longer splits: pick a thinner tube to keep testing the report";
  }
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  pcl_ext::numerics::MeshTopology topo;
  expectSimpleRetryKept (lsp, cloud, 72, topo);
  if (HasFatalFailure ())
    return;
  EXPECT_EQ (lsp.getLastResult ().components, 1u);
  t::expectClosedManifold (topo, 0);
}

TEST (LevelSetPDE, AHandleTheDataShowsCutByTheFlowIsKeptByErodingThroughSimplePoints)
{
  // Two balls joined by a thick rod and a rod kThinRodVoxels across at kRes cells (a loop, genus
  // 1): the winding number's start holds both rods, and the free flow cuts the thin one - one
  // component, no handle, the thin rod's samples off the surface (coverage under
  // 1 - kLostDataGain). A cut that loses data is what simple_erosion_on_lost_data undoes: with it
  // (the default) the level runs again eroding through simple points only, which keeps the loop,
  // passes by the thin rod's samples, and is kept.
  // (Cut at 72 and 96 cells, 0.8 - 1.3 voxels, 6 000 - 20 000 points: free coverage 98.0 - 99.2 %.)
  constexpr double kThinRodVoxels = 1.0, kCoverageTol = 1e-3;
  constexpr int kRes = 72, kPoints = 6000;
  const double span = 3.0; // the balls' extent along x
  const auto cloud = t::dumbbellLoop (0.5 * kThinRodVoxels * span / kRes).sample (kPoints, kSeed);
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh m = reconstructWith (lsp, cloud, kRes, [&] (auto& p) { p.simple_erosion_on_lost_data = false; });
    ASSERT_FALSE (m.triangles.empty ()) << lsp.getLastError ();
    const auto topo = analyzeMesh (m);
    const auto& r = lsp.getLastResult ();
    EXPECT_EQ (r.initial_components, 1u);
    EXPECT_EQ (r.initial_euler, 0) << "the start no longer holds the loop";
    EXPECT_EQ (topo.components, 1u);
    EXPECT_EQ (topo.euler, 2) << "the free flow no longer cuts the thin rod: pick a thinner one to keep testing the retry";
    EXPECT_LT (r.sample_coverage, 1.0 - pcl_ext::numerics::kLostDataGain);
    EXPECT_FALSE (r.simple_retry);
  }
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  pcl_ext::numerics::MeshTopology topo;
  expectSimpleRetryKept (lsp, cloud, kRes, topo);
  if (HasFatalFailure ())
    return;
  EXPECT_GE (lsp.getLastResult ().sample_coverage, 1.0 - kCoverageTol);
  t::expectClosedManifold (topo, 1);
}
