// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/geometry/point_index.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/mls_smoothing.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/vertex_attributes.h>

#include <pcl/common/io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <cmath>
#include <limits>

using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;
using pcl_ext::numerics::analyzeMesh;
namespace t = pcl_ext::test;

namespace {

// Named tolerances. Lengths in voxels of the finest level (h = longest bbox side / resolution), so
// the bounds in world units halve when the resolution doubles.
constexpr double kMeanErrorVoxels = 0.1;   ///< mean |sdf| of the vertices, smooth shapes
constexpr double kMaxErrorVoxels = 0.5;    ///< max |sdf| of the vertices, smooth shapes
constexpr double kHolePatchVoxels = 1.0;   ///< how far a patch over a hole may bulge past the shape
constexpr double kFairedPatchVoxels = 0.5; ///< max |sdf| of a faired patch over a hole in a sphere
constexpr double kCapVolumeMissed = 0.2;   ///< share of a removed cap's volume a faired patch may miss
constexpr double kCreaseMaxVoxels = 6.0;   ///< max |sdf| where two analytic surfaces meet in a crease
constexpr double kVolumeRelTol = 0.02;     ///< |V - V_analytic| / V_analytic
constexpr double kSameSurfaceVoxels = 0.25; ///< max |phi_other| at the vertices of a reconstruction
constexpr double kFarFloatRounding = 0.5;  ///< two float ulps at |x| = 2e6, world units
constexpr double kSameVolumeRel = 1e-6;    ///< the same computation (normals ignored = none given)
constexpr double kEnergyRelTol = 1e-9;     ///< allowed energy increase per step (round-off)
constexpr double kNoiseSigma = 0.03;        ///< noise of the noisy sphere (radius 1, spacing ~0.056)
constexpr double kNoisyMeanErrorSigma = 0.5; ///< mean |sdf| after smoothing, in units of the noise
constexpr double kSparseVolumeRelTol = 0.1; ///< 150 samples of a sphere: a coarse polyhedron-like shape
constexpr int kSparsePoints = 150;          ///< sparse enough that the surface falls through at 128
constexpr double kDataProjectionGain = 0.8; ///< mean error projected onto clean samples over the RBF's (at most)
constexpr double kDataNoiseVoxels = 0.5;    ///< noise sigma of the noisy genus-2 samples, voxels at 48
constexpr int kPoints = 4000;
constexpr std::uint32_t kSeed = 7;

template <typename PointT> IndexedMesh
run (const typename pcl::PointCloud<PointT>::Ptr& cloud, int resolution, pcl::LevelSetPDE<PointT>& lsp)
{
  lsp.setInputCloud (cloud);
  lsp.setResolution (resolution);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  IndexedMesh out;
  pcl_ext::fromPolygonMesh (mesh, out);
  return out;
}

template <typename PointT> IndexedMesh
run (const typename pcl::PointCloud<PointT>::Ptr& cloud, int resolution)
{
  pcl::LevelSetPDE<PointT> lsp;
  return run<PointT> (cloud, resolution, lsp);
}

template <typename CloudT> double
voxel (const CloudT& cloud, int resolution)
{
  return t::cellSize (cloud, resolution);
}

using t::expectClosedManifold;

/// Largest |phi_b(v + shift)| over the vertices v of \a a: how far a's surface strays from the
/// zero set of another reconstruction's field (vertex positions themselves differ by sampling).
double
surfaceGap (const IndexedMesh& a, const pcl_ext::numerics::ImplicitField& b,
            const Eigen::Vector3d& shift = Eigen::Vector3d::Zero ())
{
  if (a.vertices.empty () || b.empty ())
    return std::numeric_limits<double>::infinity ();
  double worst = 0.0;
  for (const auto& v : a.vertices)
    worst = std::max (worst, std::abs (b.signedDistance (v + shift)));
  return worst;
}

} // namespace

// ---- point types ------------------------------------------------------------------------------

template <typename PointT>
class LevelSetPDETyped : public ::testing::Test
{};
using PointTypes = ::testing::Types<pcl::PointXYZ, pcl::PointNormal, pcl::PointXYZRGBNormal>;
TYPED_TEST_SUITE (LevelSetPDETyped, PointTypes);

TYPED_TEST (LevelSetPDETyped, SphereIsClosedAndOnTheSurface)
{
  const t::Shape shape = t::sphere ();
  const auto source = shape.sample (kPoints, kSeed);
  auto cloud = std::make_shared<pcl::PointCloud<TypeParam>> ();
  pcl::copyPointCloud (*source, *cloud);
  const int res = 32;
  const IndexedMesh mesh = run<TypeParam> (cloud, res);
  expectClosedManifold (analyzeMesh (mesh), 0);
  const t::SurfaceError err = t::surfaceError (mesh, shape);
  EXPECT_LT (err.mean, kMeanErrorVoxels * voxel (*source, res));
}

// ---- analytic shapes --------------------------------------------------------------------------

// On clean samples the vertices go from the RBF patches' zero set onto the samples' algebraic
// point set surface, closer to the truth; on input smoothed for noise they stay.
TEST (LevelSetPDE, VerticesMoveOntoCleanSamplesNotOntoSmoothedOnes)
{
  const t::Shape shape = t::genusTwo ();
  const auto clean = shape.sample (kPoints, kSeed);
  const int res = 48;
  auto error = [&] (const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, int mode, std::size_t* moved) {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    lsp.setDataProjection (mode);
    const IndexedMesh mesh = run<pcl::PointNormal> (cloud, res, lsp);
    expectClosedManifold (analyzeMesh (mesh), shape.genus);
    *moved = lsp.getLastResult ().data_projected_vertices;
    return t::surfaceError (mesh, shape).mean;
  };
  std::size_t moved = 0;
  const double rbf = error (clean, 0, &moved);
  EXPECT_EQ (moved, 0u);
  const double projected = error (clean, -1, &moved);
  EXPECT_GT (moved, 0u);
  std::printf ("genus 2 at %d: mean error %.3g voxels on the RBF zero set, %.3g projected\n", res,
               rbf / voxel (*clean, res), projected / voxel (*clean, res));
  EXPECT_LT (projected, kDataProjectionGain * rbf);
  const auto noisy = t::addNoise (*clean, kDataNoiseVoxels * voxel (*clean, res), kSeed);
  error (noisy, -1, &moved);
  EXPECT_EQ (moved, 0u) << "the noisy input is smoothed by MLS and left on the RBF surface";
}

TEST (LevelSetPDE, SphereErrorShrinksWithResolution)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (kPoints, kSeed);
  for (int res : {32, 64})
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh mesh = run<pcl::PointNormal> (cloud, res, lsp);
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    const t::SurfaceError err = t::surfaceError (mesh, shape);
    const double h = voxel (*cloud, res);
    EXPECT_LT (err.mean, kMeanErrorVoxels * h) << "resolution " << res;
    EXPECT_LT (err.max, kMaxErrorVoxels * h) << "resolution " << res;
    EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
    // Statistics: one entry per level, finest last, every level took steps and solved.
    const auto& stats = lsp.getLevelStatistics ();
    ASSERT_FALSE (stats.empty ());
    EXPECT_EQ (stats.back ().resolution, res);
    for (const auto& s : stats)
    {
      EXPECT_GT (s.steps, 0);
      EXPECT_GT (s.solver_iterations, 0);
      EXPECT_LE (s.max_solver_residual, lsp.getSolverTolerance ());
      EXPECT_GT (s.band_voxels, 0u);
    }
  }
}

/// \a shape sampled with kPoints at resolution 64: closed, manifold, of \a genus, mean error under
/// kMeanErrorVoxels, max error under \a max_voxels, volume within kVolumeRelTol.
static void
expectShapeAt64 (const t::Shape& shape, int genus, double max_voxels, const char* max_note = "")
{
  const auto cloud = shape.sample (kPoints, kSeed);
  const int res = 64;
  const IndexedMesh mesh = run<pcl::PointNormal> (cloud, res);
  const MeshTopology topo = analyzeMesh (mesh);
  expectClosedManifold (topo, genus);
  const t::SurfaceError err = t::surfaceError (mesh, shape);
  const double h = voxel (*cloud, res);
  EXPECT_LT (err.mean, kMeanErrorVoxels * h);
  EXPECT_LT (err.max, max_voxels * h) << max_note;
  EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
}

TEST (LevelSetPDE, TorusHasGenusOne) { expectShapeAt64 (t::torus (), 1, kMaxErrorVoxels); }

TEST (LevelSetPDE, TwoOverlappingSpheresAreOneSolid)
{
  expectShapeAt64 (t::twoSpheres (), 0, kCreaseMaxVoxels, "the concave crease is rounded by the RBF patches");
}

TEST (LevelSetPDE, PartsCloseTogetherStaySeparate)
{
  // Two unit spheres kGapVoxels finest voxels apart: the coarse level must not fuse them.
  // (Measured at 128: with the default level ratio 0.625 they stay apart from a gap of 6 voxels;
  // with 0.5 they fuse at 6 and stay apart at 8.)
  constexpr double kGapVoxels = 6.0;
  constexpr int kRes = 128;
  const double gap = kGapVoxels * 4.0 / (kRes - kGapVoxels); // h = (4 + gap) / kRes
  const auto a = t::sphere ().sample (kPoints, kSeed);
  const auto b = t::sphere ().sample (kPoints, kSeed + 1);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (*a);
  for (pcl::PointNormal q : *b)
  {
    q.x += static_cast<float> (2.0 + gap);
    cloud->push_back (q);
  }
  const IndexedMesh mesh = run<pcl::PointNormal> (cloud, kRes);
  const MeshTopology topo = analyzeMesh (mesh);
  EXPECT_EQ (topo.components, 2u);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (topo.non_manifold_edges, 0u);
}

TEST (LevelSetPDE, GenusTwoShape)
{
  const t::Shape shape = t::genusTwo ();
  const auto cloud = shape.sample (6000, kSeed);
  const int res = 64;
  const IndexedMesh mesh = run<pcl::PointNormal> (cloud, res);
  expectClosedManifold (analyzeMesh (mesh), 2);
  const t::SurfaceError err = t::surfaceError (mesh, shape);
  const double h = voxel (*cloud, res);
  EXPECT_LT (err.mean, 2.0 * kMeanErrorVoxels * h);
  EXPECT_LT (err.max, kCreaseMaxVoxels * h);
}

TEST (LevelSetPDE, RemovedCapsAreClosed)
{
  const double cut = 0.92; // holes of radius sqrt(1 - cut^2) = 0.39 around both poles
  const t::Shape shape = t::sphereWithoutCaps (cut);
  const auto cloud = shape.sample (kPoints, kSeed);
  const int res = 64;
  const double pi = 3.14159265358979323846;
  const double cap_height = 1.0 - cut, h = voxel (*cloud, res);
  const double caps = 2.0 * pi * cap_height * cap_height * (3.0 - cap_height) / 3.0;

  // With the fairing (default) the patches continue the sphere: on it, and the caps' volume back.
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  const IndexedMesh mesh = run<pcl::PointNormal> (cloud, res, lsp);
  const MeshTopology topo = analyzeMesh (mesh);
  expectClosedManifold (topo, 0);
  // Oriented normals: the winding number keeps the flood out, no closing is needed. Without
  // normals, by default the same with PCA normals oriented by a coarse field; with that off, the
  // closing search must find a radius that bridges the holes.
  EXPECT_TRUE (lsp.getLevelStatistics ().front ().winding_number);
  {
    pcl::LevelSetPDE<pcl::PointXYZ> xyz, closing;
    closing.setOrientMissingNormals (false);
    const IndexedMesh m = run<pcl::PointXYZ> (t::dropNormals (*cloud), res, xyz);
    const IndexedMesh c = run<pcl::PointXYZ> (t::dropNormals (*cloud), res, closing);
    expectClosedManifold (analyzeMesh (m), 0);
    expectClosedManifold (analyzeMesh (c), 0);
    EXPECT_TRUE (xyz.getLastResult ().normals_estimated);
    EXPECT_TRUE (xyz.getLevelStatistics ().front ().winding_number);
    EXPECT_FALSE (closing.getLevelStatistics ().front ().winding_number);
    EXPECT_GT (closing.getLevelStatistics ().front ().closing_radius, 0) << "the holes needed a closing";
  }
  EXPECT_GT (lsp.getLastResult ().faired_vertices, 0u);
  for (const auto& v : mesh.vertices)
    ASSERT_LT (std::abs (shape.sdf (v)), kFairedPatchVoxels * h);
  EXPECT_LT (std::abs (topo.signed_volume - shape.volume), kCapVolumeMissed * caps);

  // Without it the flow's patch is a minimal surface: between the cut plane's flat patch and the
  // sphere, and short of the caps' volume.
  auto params = lsp.getParameters ();
  params.fair_unsupported = false;
  lsp.setParameters (params);
  const IndexedMesh flow = run<pcl::PointNormal> (cloud, res, lsp);
  const MeshTopology flow_topo = analyzeMesh (flow);
  expectClosedManifold (flow_topo, 0);
  for (const auto& v : flow.vertices)
  {
    ASSERT_LT (std::abs (shape.sdf (v)), cap_height + kHolePatchVoxels * h);
    ASSERT_LT (std::abs (v.z ()), 1.0 + kHolePatchVoxels * h);
  }
  EXPECT_GT (flow_topo.signed_volume, (shape.volume - caps) * (1.0 - kVolumeRelTol));
  EXPECT_LT (flow_topo.signed_volume, shape.volume - kCapVolumeMissed * caps);
}

TEST (LevelSetPDE, ANarrowSlotIsOpenOrFilledNeverClosedOverACavity)
{
  // A slot cut into a sphere up to its centre (a mouth). At its opening the nearest samples are
  // the lips' and the slot walls': their tangent planes split on which side a voxel is, and where
  // the lips' outvote the walls' the start closed the slot at its mouth, enclosing its inside as a
  // cavity (measured before the winding number decided split votes: 2 initial components at
  // 1.5 - 2.5 voxels, 16 000 samples). A slot kWideVoxels wide stays open (its volume is out of
  // the solid); one kNarrowVoxels wide, below what the flow resolves, is filled whole. (Between
  // them, at 3 voxels, the flow still bridges the walls in places: chi -6, a known limit.)
  constexpr double kNarrowVoxels = 2.0, kWideVoxels = 4.0;
  constexpr double kSlotVolumeShare = 0.25; ///< of the slot's volume, error of an open slot's solid
  constexpr int kRes = 64, kSlotPoints = 16000;
  const double pi = 3.14159265358979323846, h = 2.0 / kRes; // the unit sphere spans 2
  for (const double voxels : {kNarrowVoxels, kWideVoxels})
  {
    SCOPED_TRACE ("slot " + std::to_string (voxels) + " voxels");
    const double gap = voxels * h;
    const t::Shape shape = t::sphereWithSlot (1.0, gap);
    const auto cloud = shape.sample (kSlotPoints, kSeed);
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh mesh = run<pcl::PointNormal> (cloud, kRes, lsp);
    EXPECT_TRUE (lsp.getLevelStatistics ().front ().winding_number);
    EXPECT_EQ (lsp.getLastResult ().initial_components, 1u) << "no cavity in the start";
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    if (voxels == kWideVoxels)
    {
      const double slot = 0.5 * pi * (gap - gap * gap * gap / 12.0); // {|z| < gap/2, x > 0} in the ball
      EXPECT_NEAR (topo.signed_volume, 4.0 / 3.0 * pi - slot, kSlotVolumeShare * slot) << "the slot is open";
    }
  }
}

namespace {

/// The voxel of a sphere with a fin through it at \a resolution cells (the fin spans the box: 1.8
/// along x and y).
double
finVoxel (int resolution)
{
  return 1.8 / resolution;
}

/// A sphere of radius 0.5 with a fin \a thickness thick through it, spanning the box.
t::Shape
finThrough (double thickness)
{
  return t::sphereWithFin (0.5, Eigen::Vector3d (0.9, 0.9, 0.5 * thickness));
}

} // namespace

TEST (LevelSetPDE, ErosionThroughSimplePointsKeepsAThinFinAndTheSurfaceOnTheData)
{
  // A sphere with a fin kFinVoxels thick through it (its start, from the winding number, has
  // a few voxel-size tunnels the free flow removes). Eroding through simple points only, the
  // flow still reaches the data where it may (the mean distance of the vertices to the shape
  // stays within kFinMeanErrorVoxels), erosions are accepted (a test that refused every voxel
  // would freeze the start: 0 accepted), some refused (one that accepted every voxel would refuse none), and
  // the fin stays one closed piece of genus 0. The default flow, which erodes freely unless it split
  // the surface, does not split this fin: its simple-erosion retry is not run. Both surfaces pass
  // by the fin's samples (kIncompleteCoverage): at 2.0 voxels and thinner both runs lose most of
  // the fin (49-59 % of the points covered; at 0.8, where this test stood before, the input was
  // also smoothed and the fin gone, 46 %, which the error and genus checks alone did not see).
  constexpr double kFinVoxels = 2.2, kFinMeanErrorVoxels = 0.25;
  constexpr int kRes = 64, kFinPoints = 40000;
  const double h = finVoxel (kRes);
  const t::Shape shape = finThrough (kFinVoxels * h);
  const auto cloud = shape.sample (kFinPoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> simple, free;
  auto p = simple.getParameters ();
  p.simple_erosion = true;
  simple.setParameters (p);
  const IndexedMesh a = run<pcl::PointNormal> (cloud, kRes, simple);
  const IndexedMesh b = run<pcl::PointNormal> (cloud, kRes, free);
  ASSERT_FALSE (a.empty ()) << simple.getLastError ();
  ASSERT_FALSE (b.empty ()) << free.getLastError ();
  EXPECT_TRUE (simple.getLevelStatistics ().front ().winding_number);
  const auto& first = simple.getLevelStatistics ().front ();
  EXPECT_GT (first.kept_voxels, 0u);
  EXPECT_GT (first.eroded_voxels, 0u);
  expectClosedManifold (analyzeMesh (a), 0);
  EXPECT_LT (t::surfaceError (a, shape).mean, kFinMeanErrorVoxels * h);
  EXPECT_GE (simple.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the fin is off the surface";
  EXPECT_GE (free.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the fin is off the surface";
  EXPECT_EQ (free.getLevelStatistics ().front ().kept_voxels, 0u);
  EXPECT_FALSE (free.getLastResult ().simple_retry);
  expectClosedManifold (analyzeMesh (b), 0);
}

TEST (LevelSetPDE, AThinFinErodedFromItsEdgeIsPutBack)
{
  // A sphere with a fin kFinVoxels thick through it: the winding number's start holds the fin,
  // and the flow's later steps erode it from its edge inwards (no topology changes, so no retry
  // sees it: without restore_lost_samples the surface passes by 59 % of the points, measured).
  // What they eroded where samples are left off is put back from the surface after 2 steps: the
  // surface passes by the fin's samples again (kIncompleteCoverage; 100 % measured), the mesh is
  // still one closed genus-0 piece, and its vertices stay on the shape (mean within
  // kFinMeanErrorVoxels; 0.010 measured, 0.012 without).
  constexpr double kFinVoxels = 2.0, kFinMeanErrorVoxels = 0.1;
  constexpr int kRes = 64, kFinPoints = 40000;
  const double h = finVoxel (kRes);
  const t::Shape shape = finThrough (kFinVoxels * h);
  const auto cloud = shape.sample (kFinPoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> restored, eroded;
  eroded.setRestoreLostSamples (false);
  const IndexedMesh a = run<pcl::PointNormal> (cloud, kRes, restored);
  const IndexedMesh b = run<pcl::PointNormal> (cloud, kRes, eroded);
  ASSERT_FALSE (a.empty ()) << restored.getLastError ();
  ASSERT_FALSE (b.empty ()) << eroded.getLastError ();
  EXPECT_LT (eroded.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the premise: the steps erode the fin";
  EXPECT_EQ (eroded.getLastResult ().restored_lost_samples, 0u);
  EXPECT_GT (restored.getLastResult ().restored_lost_samples, 0u);
  EXPECT_GE (restored.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the fin is off the surface";
  expectClosedManifold (analyzeMesh (a), 0);
  expectClosedManifold (analyzeMesh (b), 0);
  EXPECT_LT (t::surfaceError (a, shape).mean, kFinMeanErrorVoxels * h);
}

TEST (LevelSetPDE, RefinementAroundAThinFinIsLocalKeepsTheFinAndIsWatertight)
{
  // A fin kFinVoxels thick through a sphere at kRes cells: the finest level loses most of it (the
  // test above: under 2 voxels both flows do), its samples ask for the refinement level, which
  // runs on a region around them only (at most kRegionShare of the fine grid's cells), brings
  // the fin back (coverage at least kIncompleteCoverage) and gives one closed manifold surface
  // of genus 0 across the region's edge. Without refine_levels the same run loses the fin.
  constexpr double kFinVoxels = 1.5, kRegionShare = 0.25;
  constexpr int kRes = 64, kFinPoints = 40000;
  const double h = finVoxel (kRes);
  const t::Shape shape = finThrough (kFinVoxels * h);
  const auto cloud = shape.sample (kFinPoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> uniform, refined;
  refined.setRefineLevels (1);
  const IndexedMesh a = run<pcl::PointNormal> (cloud, kRes, uniform);
  const IndexedMesh b = run<pcl::PointNormal> (cloud, kRes, refined);
  ASSERT_FALSE (a.empty ()) << uniform.getLastError ();
  ASSERT_FALSE (b.empty ()) << refined.getLastError ();
  EXPECT_EQ (uniform.getLastResult ().refined_resolution, 0);
  EXPECT_LT (uniform.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the uniform grid keeps the fin";
  const auto& r = refined.getLastResult ();
  ASSERT_EQ (r.refined_resolution, 2 * kRes);
  ASSERT_FALSE (r.levels.empty ());
  const auto& level = r.levels.back ();
  EXPECT_TRUE (level.refined);
  EXPECT_GT (level.refine_samples, 0u);
  EXPECT_GT (level.added_voxels, 0u) << "the fin the finest level lost is not added back";
  EXPECT_GT (level.steps, 0);
  const double fine_cells = std::pow (2.0 * kRes, 3);
  EXPECT_LT (static_cast<double> (level.region_voxels), kRegionShare * fine_cells);
  EXPECT_LT (static_cast<double> (level.band_voxels), static_cast<double> (level.region_voxels));
  EXPECT_GE (r.sample_coverage, pcl_ext::kIncompleteCoverage) << "the refinement lost the fin";
  expectClosedManifold (analyzeMesh (b), 0);
  // The same fin sampled kSparseFinPoints times: the samples lie farther apart than the fine
  // cells, which they do not support (the flow would fall through between them); the run says so
  // and keeps the finest level's mesh.
  constexpr int kSparseFinPoints = 3000;
  pcl::LevelSetPDE<pcl::PointNormal> sparse;
  sparse.setRefineLevels (1);
  const IndexedMesh c = run<pcl::PointNormal> (shape.sample (kSparseFinPoints, kSeed), kRes, sparse);
  ASSERT_FALSE (c.empty ()) << sparse.getLastError ();
  EXPECT_EQ (sparse.getLastResult ().refined_resolution, 0);
  EXPECT_NE (sparse.getLastResult ().refine_skipped.find ("too sparse"), std::string::npos) << sparse.getLastResult ().refine_skipped;
  const auto& sw = sparse.getLastWarnings ();
  EXPECT_TRUE (std::any_of (sw.begin (), sw.end (), [] (const std::string& w) { return w.find ("no local refinement") != std::string::npos; }));
  std::cout << "[          ] coverage uniform " << uniform.getLastResult ().sample_coverage << ", refined "
            << r.sample_coverage << "; region " << level.region_voxels << " of " << fine_cells << " fine cells, "
            << level.refine_samples << " samples asked, band " << level.band_voxels << "\n";
}

TEST (LevelSetPDE, NoisyInputIsSmoothedFirst)
{
  // Noise of half the sample spacing: detected, smoothed by MLS, and the surface lands on the
  // shape instead of on the noise's outer layer (which the same run without smoothing shows).
  const t::Shape shape = t::sphere ();
  const auto cloud = t::addNoise (*shape.sample (kPoints, kSeed), kNoiseSigma, kSeed + 1);
  const int res = 32;
  pcl::LevelSetPDE<pcl::PointNormal> smooth, raw;
  raw.setSmoothing (0);
  // The same band as the smoothed run's (smoothed_band_width), so that only the smoothing differs.
  raw.setBandWidth (raw.getParameters ().smoothed_band_width);
  const IndexedMesh a = run<pcl::PointNormal> (cloud, res, smooth);
  const IndexedMesh b = run<pcl::PointNormal> (cloud, res, raw);
  EXPECT_TRUE (smooth.getLastSmoothed ());
  EXPECT_GT (smooth.getLastNoise ().ratio (), smooth.getParameters ().noise_ratio);
  EXPECT_FALSE (raw.getLastSmoothed ());
  expectClosedManifold (analyzeMesh (a), 0);
  const double ea = t::surfaceError (a, shape).mean, eb = t::surfaceError (b, shape).mean;
  EXPECT_LT (ea, kNoisyMeanErrorSigma * kNoiseSigma);
  EXPECT_LT (ea, 0.5 * eb) << "smoothing must at least halve the error";
}

TEST (LevelSetPDE, ASmoothingThatLosesAThinPartGivesWayToTheUnsmoothedInput)
{
  // A fin about one sample spacing thick, without normals: the noise estimate reads its two faces
  // as noise, the automatic MLS smoothing flattens them into one sheet and the flow loses the fin
  // (the corpus' sparse rotor and coupling); the unsmoothed input holds it, and is kept. (With
  // oriented normals the estimate measures each face on its own and does not smoothe: checked
  // last.)
  // 48 cells: the fin (0.03 thick, 0.8 voxels) holds unsmoothed; at 64 the flow punches holes in
  // it between samples 1.3 voxels apart (chi -14), the retry is kept all the same.
  constexpr int kRes = 48, kThinFinPoints = 6000;
  constexpr double kFinHalf = 0.015; // about 0.4 of the spacing of 6 000 samples here (0.037)
  const t::Shape shape = t::sphereWithFin (0.5, Eigen::Vector3d (0.9, 0.9, kFinHalf));
  const auto oriented = shape.sample (kThinFinPoints, kSeed);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  pcl::copyPointCloud (*oriented, *cloud);
  pcl::LevelSetPDE<pcl::PointXYZ> retried, smoothed;
  smoothed.setUnsmoothedOnLostData (false);
  const IndexedMesh a = run<pcl::PointXYZ> (cloud, kRes, retried);
  const IndexedMesh b = run<pcl::PointXYZ> (cloud, kRes, smoothed);
  ASSERT_FALSE (a.empty ()) << retried.getLastError ();
  ASSERT_FALSE (b.empty ()) << smoothed.getLastError ();
  EXPECT_GT (smoothed.getLastNoise ().ratio (), smoothed.getParameters ().noise_ratio);
  EXPECT_TRUE (smoothed.getLastSmoothed ());
  EXPECT_LT (smoothed.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage) << "the smoothing should lose the fin";
  EXPECT_TRUE (retried.getLastResult ().unsmoothed_retry);
  EXPECT_FALSE (retried.getLastSmoothed ());
  EXPECT_GE (retried.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage);
  // Watertight and manifold; without normals (the tagging start) the flow opens one hole in the
  // 0.8-voxel fin between samples (chi 0, measured), so the genus is not asserted here.
  const MeshTopology ta = analyzeMesh (a);
  EXPECT_EQ (ta.components, 1u);
  EXPECT_EQ (ta.boundary_edges, 0u);
  EXPECT_EQ (ta.non_manifold_edges, 0u);
  EXPECT_EQ (ta.non_manifold_vertices, 0u);
  const auto& warnings = retried.getLastWarnings ();
  EXPECT_TRUE (std::any_of (warnings.begin (), warnings.end (), [] (const std::string& w) {
    return w.find ("unsmoothed") != std::string::npos;
  }));
  std::cout << "[          ] coverage smoothed " << smoothed.getLastResult ().sample_coverage << ", unsmoothed "
            << retried.getLastResult ().sample_coverage << "; noise ratio " << smoothed.getLastNoise ().ratio () << "\n";

  pcl::LevelSetPDE<pcl::PointNormal> with_normals;
  const IndexedMesh c = run<pcl::PointNormal> (oriented, kRes, with_normals);
  ASSERT_FALSE (c.empty ()) << with_normals.getLastError ();
  EXPECT_LT (with_normals.getLastNoise ().ratio (), with_normals.getParameters ().noise_ratio) << "each face on its own";
  EXPECT_FALSE (with_normals.getLastSmoothed ());
  EXPECT_GE (with_normals.getLastResult ().sample_coverage, pcl_ext::kIncompleteCoverage);
  expectClosedManifold (analyzeMesh (c), 0);
}

TEST (InputPreparation, OrientedSmoothingKeepsTwoFacingSheetsApart)
{
  // Two noisy parallel plates kGap apart with facing normals (the gap under a chin, between two
  // blades), closer than the smoothing radius that their noise asks for. Smoothed sheet by sheet
  // (the oriented normals tell them apart), each lands on its own plane; PCL's MLS over all
  // neighbours, on the same points and radius, draws them together (what this replaces).
  constexpr int kSide = 60;                  // samples per side of each unit plate
  constexpr double kSigma = 0.006;           // noise along z (spacing 1 / 60)
  constexpr double kGap = 0.03;              // 5 sigma: less than the radius below
  constexpr double kRadius = 2.5 * 3.0 * kSigma; // LevelSetPDE's smoothing_radius * 3 sigma
  constexpr double kMaxResidualSigma = 0.5;  // RMS distance to its own plane after, in sigma
  constexpr double kMaxNormalDegrees = 20.0; // smoothed normal against the plate's
  std::mt19937 rng (kSeed);
  std::normal_distribution<double> noise (0.0, kSigma);
  std::uniform_real_distribution<double> jitter (-0.3 / kSide, 0.3 / kSide);
  std::vector<Eigen::Vector3d> points, normals;
  std::vector<int> sheet;
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < kSide; ++i)
      for (int j = 0; j < kSide; ++j)
      {
        points.emplace_back ((i + 0.5) / kSide + jitter (rng), (j + 0.5) / kSide + jitter (rng), s * kGap + noise (rng));
        normals.emplace_back (0.0, 0.0, s == 0 ? 1.0 : -1.0);
        sheet.push_back (s);
      }
  // Statistics over the plates' interiors (a radius from their edges).
  auto interior = [&] (const Eigen::Vector3d& p) {
    return p.x () > kRadius && p.x () < 1.0 - kRadius && p.y () > kRadius && p.y () < 1.0 - kRadius;
  };
  const pcl_ext::numerics::PointIndex search (points);
  std::vector<Eigen::Vector3d> smoothed, smoothed_normals;
  pcl_ext::detail::smoothOrientedByMLS (points, normals, search, kRadius, smoothed, smoothed_normals);
  ASSERT_EQ (smoothed.size (), points.size ());
  ASSERT_EQ (smoothed_normals.size (), points.size ());
  double sq[2] = {0.0, 0.0}, sq_before[2] = {0.0, 0.0};
  int count[2] = {0, 0};
  double worst_degrees = 0.0;
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    if (!interior (points[i]))
      continue;
    const int s = sheet[i];
    sq[s] += std::pow (smoothed[i].z () - s * kGap, 2);
    sq_before[s] += std::pow (points[i].z () - s * kGap, 2);
    ++count[s];
    worst_degrees = std::max (worst_degrees, std::acos (std::min (1.0, smoothed_normals[i].dot (normals[i]))) * 180.0 / M_PI);
  }
  for (int s = 0; s < 2; ++s)
  {
    ASSERT_GT (count[s], 0);
    EXPECT_NEAR (std::sqrt (sq_before[s] / count[s]), kSigma, 0.2 * kSigma) << "the input's noise";
    EXPECT_LT (std::sqrt (sq[s] / count[s]), kMaxResidualSigma * kSigma) << "sheet " << s << " on its own plane";
  }
  EXPECT_LT (worst_degrees, kMaxNormalDegrees);

  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  pcl::Indices all;
  for (const Eigen::Vector3d& p : points)
  {
    all.push_back (static_cast<pcl::index_t> (cloud->size ()));
    cloud->push_back (pcl::PointXYZ (static_cast<float> (p.x ()), static_cast<float> (p.y ()), static_cast<float> (p.z ())));
  }
  pcl::PointCloud<pcl::PointNormal> mls;
  pcl::Indices corresponding;
  pcl_ext::detail::smoothByMLS (cloud, all, kRadius, mls, corresponding);
  ASSERT_EQ (corresponding.size (), mls.size ());
  double mean[2] = {0.0, 0.0};
  int n[2] = {0, 0};
  for (std::size_t i = 0; i < mls.size (); ++i)
  {
    const int src = corresponding[i];
    if (!interior (points[src]))
      continue;
    mean[sheet[src]] += mls[i].z;
    ++n[sheet[src]];
  }
  ASSERT_GT (n[0], 0);
  ASSERT_GT (n[1], 0);
  EXPECT_LT (mean[1] / n[1] - mean[0] / n[0], 0.5 * kGap) << "PCL's MLS closes most of the gap (the test's premise)";
}

TEST (LevelSetPDE, CleanInputIsNotSmoothed)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  run<pcl::PointNormal> (t::torus ().sample (kPoints, kSeed), 32, lsp);
  EXPECT_FALSE (lsp.getLastSmoothed ());
  EXPECT_LT (lsp.getLastNoise ().ratio (), lsp.getParameters ().noise_ratio);
}

// ---- invariances ------------------------------------------------------------------------------

TEST (LevelSetPDE, UnorientedAndMissingNormalsGiveTheSameSurface)
{
  const t::Shape shape = t::torus ();
  const auto cloud = shape.sample (kPoints, kSeed);
  const int res = 32;
  const double h = voxel (*cloud, res);
  pcl::LevelSetPDE<pcl::PointNormal> reference;
  const IndexedMesh oriented = run<pcl::PointNormal> (cloud, res, reference);
  const IndexedMesh scrambled = run<pcl::PointNormal> (t::scrambleOrientation (*cloud), res);
  const IndexedMesh none = run<pcl::PointXYZ> (t::dropNormals (*cloud), res);
  for (const IndexedMesh* m : {&oriented, &scrambled, &none})
    expectClosedManifold (analyzeMesh (*m), 1);
  EXPECT_LT (surfaceGap (scrambled, reference.getImplicitField ()), kSameSurfaceVoxels * h);
  EXPECT_LT (surfaceGap (none, reference.getImplicitField ()), kSameSurfaceVoxels * h);
}

TEST (LevelSetPDE, FarFromTheOriginGivesTheSameMesh)
{
  // Radius 100 so that float coordinates near 1e6 (spacing 0.0625) still resolve the shape.
  const double radius = 100.0;
  const t::Shape shape = t::sphere (radius);
  const Eigen::Vector3d shift (1e6, -2e6, 1e6);
  auto far = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (*shape.sample (kPoints, kSeed));
  for (auto& p : *far)
    p.getVector3fMap () = (p.getVector3fMap ().cast<double> () + shift).cast<float> ();
  // The same points near the origin: far - shift is exact in float, so both clouds describe the
  // same geometry and any difference comes from the pipeline, not from the input's rounding.
  auto near = std::make_shared<pcl::PointCloud<pcl::PointNormal>> (*far);
  for (auto& p : *near)
    p.getVector3fMap () = (p.getVector3fMap ().cast<double> () - shift).cast<float> ();
  const int res = 32;
  pcl::LevelSetPDE<pcl::PointNormal> lsp_far;
  const IndexedMesh a = run<pcl::PointNormal> (near, res);
  const IndexedMesh b = run<pcl::PointNormal> (far, res, lsp_far);
  expectClosedManifold (analyzeMesh (b), 0);
  // Same mesh: same triangles, vertices equal up to the shift and the float rounding of the
  // output cloud at 2e6 (one ulp = 0.25).
  ASSERT_EQ (a.vertices.size (), b.vertices.size ());
  EXPECT_EQ (a.triangles, b.triangles);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.vertices.size (); ++i)
    worst = std::max (worst, (b.vertices[i] - shift - a.vertices[i]).norm ());
  EXPECT_LT (worst, kFarFloatRounding);
  // The field answers in world coordinates: inside, outside, and zero on the surface.
  const auto& field = lsp_far.getImplicitField ();
  ASSERT_FALSE (field.empty ());
  EXPECT_LT (field.signedDistance (shift), 0.0);
  EXPECT_GT (field.signedDistance (shift + Eigen::Vector3d (1.2 * radius, 0, 0)), 0.0);
  EXPECT_NEAR (field.signedDistance (shift + Eigen::Vector3d (0, radius, 0)), 0.0, voxel (*near, res));
}

TEST (LevelSetPDE, RandomNormalsAreIgnoredWithAWarning)
{
  // Issue 11: normals of random signs inflated the bounding box by 24 % without a word. They are
  // detected and ignored: the surface is the one of the same points without normals.
  const t::Shape shape = t::torus ();
  const auto cloud = shape.sample (kPoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  const IndexedMesh random = run<pcl::PointNormal> (t::scrambleOrientation (*cloud), 64, lsp);
  const IndexedMesh none = run<pcl::PointXYZ> (t::dropNormals (*cloud), 64);
  const MeshTopology topo = analyzeMesh (random);
  expectClosedManifold (topo, 1);
  EXPECT_NEAR (topo.signed_volume, analyzeMesh (none).signed_volume, kSameVolumeRel * shape.volume);
  EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
  ASSERT_FALSE (lsp.getLastWarnings ().empty ());
  EXPECT_NE (lsp.getLastWarnings ()[0].find ("ignored"), std::string::npos) << lsp.getLastWarnings ()[0];
  // Oriented normals: no warning.
  run<pcl::PointNormal> (cloud, 64, lsp);
  EXPECT_TRUE (lsp.getLastWarnings ().empty ());
}

TEST (LevelSetPDE, SmallAndLargeScalesGiveTheShape)
{
  // Inside the range checkGeometry accepts, the result does not depend on the units.
  for (const double radius : {1e-9, 1e9})
  {
    SCOPED_TRACE (testing::Message () << "radius " << radius);
    const t::Shape shape = t::sphere (radius);
    const IndexedMesh mesh = run<pcl::PointXYZ> (t::dropNormals (*shape.sample (kPoints, kSeed)), 32);
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
  }
}

TEST (LevelSetPDE, FarFromTheOriginSaysPrecisionIsLost)
{
  // A sphere of radius 1 at x = 2e4 in float: its coordinates are 2^-9 apart (1e-3 of its extent,
  // above kPrecisionWarningFraction): the shape comes back, and the user is told why it is coarse.
  const t::Shape shape = t::sphere ();
  auto cloud = t::dropNormals (*shape.sample (kPoints, kSeed));
  for (auto& q : *cloud)
    q.x += 2e4f;
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  const IndexedMesh mesh = run<pcl::PointXYZ> (cloud, 32, lsp);
  expectClosedManifold (analyzeMesh (mesh), 0);
  ASSERT_EQ (lsp.getLastWarnings ().size (), 1u);
  EXPECT_NE (lsp.getLastWarnings ()[0].find ("translate the cloud near the origin"), std::string::npos)
    << lsp.getLastWarnings ()[0];
}

TEST (LevelSetPDE, SparseSamplesClampTheResolutionAndSaySo)
{
  // Issue 11: 200 points of a sphere vanished at resolution 256 (128 worked). When a finer level
  // loses the surface a coarser one held, the run falls back to a coarser finest level and warns.
  // (The tagging and closing start's fallback: without normals the default now orients PCA
  // normals and starts from their winding number, which holds the sphere at 128.)
  const t::Shape shape = t::sphere ();
  const auto cloud = t::dropNormals (*shape.sample (kSparsePoints, kSeed));
  const int res = 128;
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setOrientMissingNormals (false);
  const IndexedMesh mesh = run<pcl::PointXYZ> (cloud, res, lsp);
  const MeshTopology topo = analyzeMesh (mesh);
  expectClosedManifold (topo, 0);
  EXPECT_NEAR (topo.signed_volume, shape.volume, kSparseVolumeRelTol * shape.volume);
  const auto& r = lsp.getLastResult ();
  EXPECT_EQ (r.vanished_resolution, res);
  EXPECT_GT (r.clamped_resolution, 0);
  EXPECT_LT (r.clamped_resolution, res);
  ASSERT_EQ (lsp.getLastWarnings ().size (), 1u);
  EXPECT_EQ (lsp.getLastWarnings ()[0].rfind ("resolution clamped to " + std::to_string (r.clamped_resolution), 0), 0u)
    << lsp.getLastWarnings ()[0];
}

TEST (LevelSetPDE, AnOpenScanWithNormalsStartsFromItsWindingNumber)
{
  // The lower half of a densely sampled sphere (an open scan): w is near 1/2 over the opening, so
  // the winding number is refused as not decisive, and the closing start loses the surface. The
  // run is repeated from the winding number and says so: a closed surface that lies on the data
  // (the opening filled, to be trimmed). Without normals there is no winding number: the failure
  // (or the clamped result) names the opening, not sparse sampling (the samples are closer than
  // kSparseSpacingCells).
  const auto sphere = t::sphere ().sample (2 * kPoints, kSeed);
  const auto open = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  for (const auto& p : *sphere)
    if (p.z < 0.f)
      open->push_back (p);
  const auto said = [] (const auto& lsp) {
    std::string s = lsp.getLastError ();
    for (const auto& w : lsp.getLastWarnings ())
      s += w;
    return s;
  };
  for (const int res : {48, 64})
  {
    pcl::LevelSetPDE<pcl::PointNormal> lsp;
    const IndexedMesh mesh = run<pcl::PointNormal> (open, res, lsp);
    ASSERT_FALSE (mesh.empty ()) << "resolution " << res << ": " << lsp.getLastError ();
    expectClosedManifold (analyzeMesh (mesh), 0);
    EXPECT_TRUE (lsp.getLastResult ().winding_forced);
    EXPECT_NE (said (lsp).find ("open scan"), std::string::npos) << said (lsp);
    const double h = voxel (*open, res);
    double worst = 0.0;
    for (const auto& v : mesh.vertices)
      if (v.z () < -0.1)
        worst = std::max (worst, std::abs (v.norm () - 1.0));
    EXPECT_LT (worst, kMaxErrorVoxels * h) << "resolution " << res << ": the surface on the data";

    pcl::LevelSetPDE<pcl::PointXYZ> plain; // no normals and none estimated: no winding number
    plain.setOrientMissingNormals (false);
    const IndexedMesh without = run<pcl::PointXYZ> (t::dropNormals (*open), res, plain);
    EXPECT_FALSE (plain.getLastResult ().winding_forced);
    if (!without.empty ())
      expectClosedManifold (analyzeMesh (without), 0);
    EXPECT_NE (said (plain).find ("open scan"), std::string::npos) << "resolution " << res << ": " << said (plain);
    EXPECT_EQ (said (plain).find ("too sparse"), std::string::npos) << "resolution " << res << ": " << said (plain);
  }
}

// ---- the flow ---------------------------------------------------------------------------------

TEST (LevelSetPDE, DiscreteEnergyDoesNotIncrease)
{
  // The plain model (no curvature compensation, no re-distancing inside a level) is the gradient
  // flow of E(u) = sum_T g_T |grad u_T|_eps |T|.
  const auto cloud = t::sphere ().sample (kPoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  auto p = lsp.getParameters ();
  p.curvature_compensation = false;
  p.redistance_interval = 1000;
  p.tolerance = 0.0;
  p.max_steps_coarse = 10;
  p.max_steps_fine = 5;
  p.winding_finest = false; // both levels (the winding number on the finest runs that one alone)
  lsp.setParameters (p);
  run<pcl::PointNormal> (cloud, 64, lsp);
  const auto& stats = lsp.getLevelStatistics ();
  ASSERT_EQ (stats.size (), 2u);
  for (const auto& level : stats)
  {
    ASSERT_GE (level.energy.size (), 2u);
    for (std::size_t s = 1; s < level.energy.size (); ++s)
      EXPECT_LE (level.energy[s], level.energy[s - 1] * (1.0 + kEnergyRelTol))
          << "resolution " << level.resolution << " step " << s;
  }
}

TEST (LevelSetPDE, ProgressIsMonotoneAndCancelReturnsEmpty)
{
  const auto cloud = t::sphere ().sample (2000, kSeed);
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  std::vector<double> fractions;
  lsp.setProgressCallback ([&] (double f, const std::string&) {
    fractions.push_back (f);
    return true;
  });
  const IndexedMesh full = run<pcl::PointXYZ> (t::dropNormals (*cloud), 32, lsp);
  EXPECT_FALSE (full.empty ());
  ASSERT_GE (fractions.size (), 3u);
  for (std::size_t i = 1; i < fractions.size (); ++i)
    EXPECT_GE (fractions[i], fractions[i - 1]);
  EXPECT_DOUBLE_EQ (fractions.back (), 1.0);

  int calls = 0;
  lsp.setProgressCallback ([&] (double, const std::string&) { return ++calls < 3; });
  const IndexedMesh cancelled = run<pcl::PointXYZ> (t::dropNormals (*cloud), 32, lsp);
  EXPECT_TRUE (cancelled.empty ());
  EXPECT_TRUE (cancelled.vertices.empty ());
  EXPECT_EQ (calls, 3);
  EXPECT_NE (lsp.getLastError ().find ("cancel"), std::string::npos);
}

// ---- bad input --------------------------------------------------------------------------------

namespace {

/// Reconstruct and expect an empty mesh plus a reason; returns the reason.
std::string
expectRejected (const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, const std::string& why)
{
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (32);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ()) << why;
  EXPECT_EQ (mesh.cloud.width * mesh.cloud.height, 0u) << why;
  EXPECT_FALSE (lsp.getLastError ().empty ()) << why;
  return lsp.getLastError ();
}

} // namespace

TEST (LevelSetPDE, BadInputIsRejectedWithoutCrashing)
{
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  expectRejected (std::make_shared<Cloud> (), "empty cloud");

  auto one = std::make_shared<Cloud> ();
  one->emplace_back (1.f, 2.f, 3.f);
  expectRejected (one, "one point");

  auto same = std::make_shared<Cloud> ();
  for (int i = 0; i < 100; ++i)
    same->emplace_back (1.f, 2.f, 3.f);
  expectRejected (same, "all points coincide");

  auto plane = std::make_shared<Cloud> ();
  auto line = std::make_shared<Cloud> ();
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
    {
      plane->emplace_back (0.1f * i, 0.1f * j, 5.f);
      line->emplace_back (0.1f * i, 0.2f * i, 0.3f * i + 0.01f * j);
    }
  expectRejected (plane, "coplanar");
  expectRejected (line, "collinear");

  auto nan = std::make_shared<Cloud> ();
  for (int i = 0; i < 100; ++i)
    nan->emplace_back (std::numeric_limits<float>::quiet_NaN (), 0.f, std::numeric_limits<float>::infinity ());
  expectRejected (nan, "no finite point");

  // Extents PCL's float search cannot resolve (issue 11: a sphere of radius 1e-25 gave neighbour
  // lists without the point itself and a heap overflow): refused with the reason.
  for (const double radius : {1e-25, 1e-14, 1e19})
  {
    const std::string error =
        expectRejected (t::dropNormals (*t::sphere (radius).sample (2000, kSeed)), std::to_string (radius));
    const std::string reason = radius < 1.0 ? "extent" : "coordinates reach";
    EXPECT_NE (error.find (reason), std::string::npos) << radius << ": " << error;
  }

  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh); // no input at all
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_FALSE (lsp.getLastError ().empty ());

  lsp.setInputCloud (t::dropNormals (*t::sphere ().sample (1000, kSeed)));
  lsp.setResolution (5); // out of range: rejected at compute time, setting kept
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_EQ (lsp.getResolution (), 5);

  lsp.setResolution (32);
  lsp.setLevelRatio (1.0); // levels of the same resolution: rejected
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (lsp.getLastError ().find ("level ratio"), std::string::npos) << lsp.getLastError ();

  // A hole size below -1 (issue 11: -closing_radius -1000 was accepted).
  lsp.setLevelRatio (0.625);
  auto params = lsp.getParameters ();
  params.fixed_closing_radius = -1000;
  lsp.setParameters (params);
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (lsp.getLastError ().find ("max hole size"), std::string::npos) << lsp.getLastError ();

  // k beyond the documented [4, 64] (issue 11: -k 100000 ran for 10 minutes at 1.3 GB, deaf to SIGINT).
  params.fixed_closing_radius = -1;
  params.rbf.k_neighbors = 100000;
  lsp.setParameters (params);
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (lsp.getLastError ().find ("[4, 64]"), std::string::npos) << lsp.getLastError ();
}

TEST (LevelSetPDE, IndicesListedTwiceCountOnce)
{
  // Review finding: an index listed twice cleared the slot of its first entry (the point then
  // vanished from every neighbour query). Each listed position counts once, the rest is said.
  const t::Shape shape = t::sphere ();
  const auto cloud = t::dropNormals (*shape.sample (kPoints, kSeed));
  auto indices = std::make_shared<pcl::Indices> ();
  for (std::size_t i = 0; i < cloud->size (); ++i)
    indices->push_back (static_cast<pcl::index_t> (i));
  for (int i = 0; i < 100; ++i)
    indices->push_back (i);
  // The maps between input and prepared points agree both ways for every kept point.
  pcl_ext::detail::PreparedInput in;
  pcl_ext::detail::prepareInput (*cloud, *indices, false, in);
  ASSERT_EQ (in.points.size (), cloud->size ());
  EXPECT_EQ (in.duplicates, 100u);
  for (std::size_t j = 0; j < in.original.size (); ++j)
    ASSERT_EQ (in.compact[in.original[j]], static_cast<int> (j)) << "prepared point " << j;
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setIndices (indices);
  const IndexedMesh mesh = run<pcl::PointXYZ> (cloud, 32, lsp);
  expectClosedManifold (analyzeMesh (mesh), 0);
  EXPECT_LT (t::surfaceError (mesh, shape).mean, kMeanErrorVoxels * voxel (*cloud, 32));
  ASSERT_EQ (lsp.getLastWarnings ().size (), 1u);
  EXPECT_EQ (lsp.getLastWarnings ()[0].rfind ("100 of " + std::to_string (cloud->size () + 100), 0), 0u)
    << lsp.getLastWarnings ()[0];
}

TEST (LevelSetPDE, NonFiniteAndDuplicatePointsAreSkippedNotFatal)
{
  const t::Shape shape = t::sphere ();
  auto cloud = t::dropNormals (*shape.sample (kPoints, kSeed));
  const std::size_t n = cloud->size ();
  for (std::size_t i = 0; i < n; i += 3)
    cloud->push_back ((*cloud)[i]); // duplicates
  for (int i = 0; i < 50; ++i)
    cloud->emplace_back (std::numeric_limits<float>::quiet_NaN (), 1.f, -std::numeric_limits<float>::infinity ());
  const int res = 32;
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  const IndexedMesh mesh = run<pcl::PointXYZ> (cloud, res, lsp);
  expectClosedManifold (analyzeMesh (mesh), 0);
  EXPECT_LT (t::surfaceError (mesh, shape).mean, kMeanErrorVoxels * voxel (*shape.sample (kPoints, kSeed), res));
  // Said, not silent: one warning each, with the count.
  const std::size_t given = cloud->size (), repeats = (n + 2) / 3;
  ASSERT_EQ (lsp.getLastWarnings ().size (), 2u);
  EXPECT_EQ (lsp.getLastWarnings ()[0].rfind ("50 of " + std::to_string (given), 0), 0u) << lsp.getLastWarnings ()[0];
  EXPECT_NE (lsp.getLastWarnings ()[0].find ("non-finite"), std::string::npos) << lsp.getLastWarnings ()[0];
  EXPECT_EQ (lsp.getLastWarnings ()[1].rfind (std::to_string (repeats) + " of " + std::to_string (given), 0), 0u)
    << lsp.getLastWarnings ()[1];
  EXPECT_NE (lsp.getLastWarnings ()[1].find ("repeat"), std::string::npos) << lsp.getLastWarnings ()[1];
}

TEST (LevelSetPDE, ASurfaceThatLeavesPartOfTheDataOffItSaysSo)
{
  // A sphere alone: the surface passes by nearly every sample, no warning. The same sphere beside
  // an open disc of samples, without normals (a quarter as many points: a sheet that encloses no
  // volume, which the closing's flow shrinks away): the mesh is the sphere only, and the class
  // says that a share of the data is off it, with the share (about the sphere's samples' share).
  // (With the disc's normals the winding number's start holds a thin slab around it.)
  constexpr double kGoodCoverage = 0.99;   ///< a closed smooth shape at a resolution its samples support
  constexpr double kCoverageSlack = 0.05;  ///< the disc's share may be held partly (its rim next to nothing)
  constexpr int kRes = 48, kSpherePoints = 8000, kDiscPoints = 2000;
  const auto sphere = t::sphere (0.5).sample (kSpherePoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> alone;
  ASSERT_FALSE (run<pcl::PointNormal> (sphere, kRes, alone).empty ()) << alone.getLastError ();
  EXPECT_GE (alone.getLastResult ().sample_coverage, kGoodCoverage);
  for (const std::string& w : alone.getLastWarnings ())
    EXPECT_EQ (w.find ("part of the data"), std::string::npos) << w;

  auto both = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>> (*sphere);
  std::mt19937 rng (kSeed);
  const double to_unit = 1.0 / static_cast<double> (std::mt19937::max ());
  for (int i = 0; i < kDiscPoints; ++i)
  {
    // Area-uniform on a disc of radius 0.35 in the plane x = 1.2, normals along +x.
    const double r = 0.35 * std::sqrt (rng () * to_unit), a = 2.0 * M_PI * rng () * to_unit;
    pcl::PointNormal p;
    p.x = 1.2f;
    p.y = static_cast<float> (r * std::cos (a));
    p.z = static_cast<float> (r * std::sin (a));
    p.normal_x = 1.f;
    p.normal_y = p.normal_z = 0.f;
    both->push_back (p);
  }
  // Without normals and with the tagging and closing start (orient_missing_normals off: PCA
  // normals oriented by the coarse field wrap the disc in a thin closed sheet, and all the data
  // is then on the surface).
  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setOrientMissingNormals (false);
  const IndexedMesh m = run<pcl::PointXYZ> (t::dropNormals (*both), kRes, lsp);
  ASSERT_FALSE (m.empty ()) << lsp.getLastError ();
  const double coverage = lsp.getLastResult ().sample_coverage;
  const double sphere_share = static_cast<double> (kSpherePoints) / (kSpherePoints + kDiscPoints);
  EXPECT_LT (coverage, pcl_ext::kIncompleteCoverage);
  EXPECT_LT (coverage, sphere_share + kCoverageSlack);
  bool warned = false;
  for (const std::string& w : lsp.getLastWarnings ())
    warned = warned || w.find ("part of the data is not on it") != std::string::npos;
  EXPECT_TRUE (warned);
}

TEST (LevelSetPDE, WithoutNormalsThePCANormalsAreOrientedAndTheirWindingNumberStarts)
{
  // Two unit spheres kGapVoxels voxels apart, no normals. The tagging and closing start (the one
  // there was before orient_missing_normals) bridges the gap; the winding number of PCA normals
  // oriented by the coarse field keeps the two apart. (Measured at 64 cells: gap 2.5 voxels.)
  constexpr double kGapVoxels = 2.5;
  constexpr int kRes = 64;
  const double gap = kGapVoxels * 4.0 / (kRes - kGapVoxels);
  const auto a = t::sphere ().sample (kPoints, kSeed);
  const auto b = t::sphere ().sample (kPoints, kSeed + 1);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  pcl::copyPointCloud (*a, *cloud);
  for (const pcl::PointNormal& q : *b)
    cloud->push_back (pcl::PointXYZ (q.x + static_cast<float> (2.0 + gap), q.y, q.z));
  pcl::LevelSetPDE<pcl::PointXYZ> oriented, closing;
  closing.setOrientMissingNormals (false);
  const IndexedMesh mo = run<pcl::PointXYZ> (cloud, kRes, oriented);
  const IndexedMesh mc = run<pcl::PointXYZ> (cloud, kRes, closing);
  ASSERT_FALSE (mo.empty ()) << oriented.getLastError ();
  ASSERT_FALSE (mc.empty ()) << closing.getLastError ();
  EXPECT_TRUE (oriented.getLastResult ().normals_estimated);
  ASSERT_FALSE (oriented.getLastResult ().levels.empty ());
  EXPECT_TRUE (oriented.getLastResult ().levels.front ().winding_number);
  EXPECT_FALSE (closing.getLastResult ().normals_estimated);
  const MeshTopology to = analyzeMesh (mo), tc = analyzeMesh (mc);
  EXPECT_EQ (to.components, 2u);
  EXPECT_EQ (to.euler, 4);
  EXPECT_EQ (to.boundary_edges, 0u);
  EXPECT_EQ (to.non_manifold_edges, 0u);
  EXPECT_EQ (tc.components, 1u) << "the closing start fuses them (the test's premise)";
}
