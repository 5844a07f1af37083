// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/grid/implicit_field.h>
#include <pcl_ext/tv_spline/solver.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/tv_spline.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

using pcl_ext::numerics::BSplineVolume;
using pcl_ext::numerics::IndexedMesh;
using pcl_ext::numerics::MeshTopology;
using pcl_ext::numerics::analyzeMesh;
namespace t = pcl_ext::test;

namespace {

// Named tolerances. Lengths in spline cells of the finest level (h = longest bbox side / resolution).
constexpr double kExact = 1e-12;            ///< round-off of a few dozen products
constexpr double kFiniteDifference = 1e-6; ///< central differences with step 1e-5 on a cubic
constexpr double kMeanErrorCells = 0.05;   ///< mean |sdf| of the vertices, smooth shapes
constexpr double kMaxErrorCells = 0.5;     ///< max |sdf| of the vertices, smooth shapes
constexpr double kFullCoverage = 0.999;     ///< share of the samples within 3 mesh voxels of a smooth closed shape
constexpr double kShrinkRatio = 0.7;       ///< mean error at 2n over that at n (at most), genus 2
constexpr double kProjectionGain = 0.5;    ///< mean error projected onto clean samples over the spline's (at most)
constexpr double kNoiseCells = 0.1;        ///< noise sigma of the noisy genus-2 samples, in cells at 16
constexpr double kVolumeRelTol = 0.02;     ///< |V - V_analytic| / V_analytic
constexpr double kCapBulgeCells = 0.5;     ///< how far a patch over a removed cap may leave its plane
/// Split Bregman minimises the energy only in the limit: E(c_k) is not monotone in theory, and with
/// exact c-steps it rises by up to 7.4e-4 (relative) in a step near convergence on the torus below.
constexpr double kEnergyRise = 2e-3;       ///< allowed relative increase of E in one step
constexpr double kEnergyDrop = 0.9;        ///< E at the last step over E at the first (at most)
constexpr double kActiveFraction = 0.6;    ///< cells solved on at the finest level, sphere at 64
constexpr double kSparseVsDenseCells = 0.02; ///< |mean error near-data solve - whole-box solve|
constexpr double kConsistentDisagreement = 0.02; ///< opposite neighbour pairs, oriented normals
constexpr double kScrambledDisagreement = 0.3;   ///< at least, randomly flipped normals (~0.5)
constexpr double kExactVolumeRel = 1e-6;   ///< the same surface from -f: round-off only, of the volume
/// Coefficients the finest level stores at 64 over those at 32 (sphere): 4 for storage that
/// follows the surface, 8 for the whole box.
constexpr double kStoredGrowth = 5.0;
/// Samples the coarsest level fits, of 20 000 on a sphere at 64 with at most kPointsPerCell per
/// surface cell (about 6 there: about a third).
constexpr double kSubsetFraction = 0.5;
constexpr double kPointsPerCell = 2.0;
/// |f| at the vertices over |grad f| h: the mesh lies on the hierarchy's zero set (Newton-projected).
constexpr double kZeroSetCells = 0.01;
constexpr int kPoints = 4000;
constexpr std::uint32_t kSeed = 7;

IndexedMesh
run (const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, pcl::TVSpline<pcl::PointNormal>& tvs)
{
  tvs.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  tvs.reconstruct (mesh);
  IndexedMesh out;
  pcl_ext::fromPolygonMesh (mesh, out);
  return out;
}

double
cell (const pcl::PointCloud<pcl::PointNormal>& cloud, int resolution)
{
  return t::cellSize (cloud, resolution);
}

using t::expectClosedManifold;

BSplineVolume
randomSpline (std::uint32_t seed)
{
  BSplineVolume s;
  s.origin = Eigen::Vector3d (-0.3, 0.1, -0.7);
  s.h = 0.17;
  s.cells = {{5, 4, 6}};
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (-1.0, 1.0);
  s.coef.resize (s.numCoefficients ());
  for (double& c : s.coef)
    c = u (rng);
  return s;
}

std::vector<Eigen::Vector3d>
pointsInside (const BSplineVolume& s, int n, std::uint32_t seed)
{
  std::mt19937 rng (seed);
  std::vector<Eigen::Vector3d> x (n);
  for (auto& p : x)
    for (int a = 0; a < 3; ++a)
      p[a] = s.origin[a] + std::uniform_real_distribution<double> (0.0, s.cells[a] * s.h) (rng);
  return x;
}

} // namespace

// ---- the spline -------------------------------------------------------------------------------

TEST (BSplineVolume, PartitionOfUnityAndZeroGradient)
{
  BSplineVolume s = randomSpline (1);
  std::fill (s.coef.begin (), s.coef.end (), 1.0);
  for (const auto& x : pointsInside (s, 200, 2))
  {
    Eigen::Vector3d g;
    EXPECT_NEAR (s.evaluate (x, &g), 1.0, kExact);
    EXPECT_LT (g.norm (), kExact);
  }
}

TEST (BSplineVolume, GradientMatchesFiniteDifferences)
{
  const BSplineVolume s = randomSpline (3);
  const double step = 1e-5;
  for (const auto& x : pointsInside (s, 200, 4))
  {
    Eigen::Vector3d g;
    s.evaluate (x, &g);
    for (int a = 0; a < 3; ++a)
    {
      Eigen::Vector3d e = Eigen::Vector3d::Zero ();
      e[a] = step;
      const double fd = (s.evaluate (x + e) - s.evaluate (x - e)) / (2.0 * step);
      EXPECT_NEAR (g[a], fd, kFiniteDifference * std::max (1.0, std::abs (fd)));
    }
  }
}

TEST (BSplineVolume, SubdivisionReproducesTheFunctionExactly)
{
  const BSplineVolume s = randomSpline (5);
  const BSplineVolume fine = s.subdivided ();
  ASSERT_EQ (fine.cells[0], 2 * s.cells[0]);
  ASSERT_EQ (fine.coef.size (), fine.numCoefficients ());
  const BSplineVolume finer = fine.subdivided ();
  for (const auto& x : pointsInside (s, 500, 6))
  {
    Eigen::Vector3d g, gf, gff;
    const double f = s.evaluate (x, &g);
    EXPECT_NEAR (fine.evaluate (x, &gf), f, kExact);
    EXPECT_NEAR (finer.evaluate (x, &gff), f, kExact);
    EXPECT_LT ((gf - g).norm (), 1e3 * kExact);
    EXPECT_LT ((gff - g).norm (), 1e3 * kExact);
  }
}

// ---- the fit ----------------------------------------------------------------------------------

TEST (TVSpline, SphereIsClosedWithinBoundsThatScaleWithTheCell)
{
  // The bounds are fractions of the cell, so they halve as the resolution doubles. The sphere's
  // error itself is already at ~2e-4 (radius 1) at 16 cells, the limit of 4000 samples: it does not
  // shrink further (the genus-2 test below shows the shrinking where the cells limit the fit).
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (kPoints, kSeed);
  for (int res : {16, 32})
  {
    SCOPED_TRACE (res);
    pcl::TVSpline<pcl::PointNormal> tvs;
    tvs.setResolution (res);
    const IndexedMesh mesh = run (cloud, tvs);
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    const t::SurfaceError err = t::surfaceError (mesh, shape);
    const double h = cell (*cloud, res);
    EXPECT_LT (err.mean, kMeanErrorCells * h);
    EXPECT_LT (err.max, kMaxErrorCells * h);
    EXPECT_NEAR (topo.signed_volume, shape.volume, kVolumeRelTol * shape.volume);
    EXPECT_EQ (tvs.getLastResult ().unsupported_components, 0u);
    // Every sample within 3 mesh voxels of the surface (kIncompleteCoverage would warn below 0.95).
    EXPECT_GE (tvs.getLastResult ().sample_coverage, kFullCoverage);
    // The automatic levels keep the coarsest at 16 cells or more: one level at 16, two at 32.
    ASSERT_EQ (tvs.getLevelStatistics ().size (), res == 16 ? 1u : 2u);
    EXPECT_EQ (tvs.getLevelStatistics ().back ().resolution, res);
  }
}

TEST (TVSpline, NoiseAcrossTheSurfaceIsNotDataOffIt)
{
  // A unit sphere with Gaussian noise of 5 % of its radius along random directions (about 3 %
  // across it; the 20 000-point noisy sphere of ../shared/data has 4 %), at the automatic
  // resolution: the surface lies near the sphere, and the coverage, which averages each sample
  // with its nearest ones, sees the data on it and does not warn (point by point 93 % of the
  // samples lie within 3 mesh voxels, under kIncompleteCoverage: noise, not a lost part).
  constexpr double kNoiseRadii = 0.05;
  constexpr double kNoisyCoverage = 0.97;  ///< at least, with kCoverageNeighbours averaged
  constexpr double kNoisyMeanError = 0.01; ///< radii: the mean |r - 1| of the vertices (noise 0.05)
  constexpr int kNoisyPoints = 20000;
  const t::Shape shape = t::sphere (1.0);
  const auto cloud = t::addNoise (*shape.sample (kNoisyPoints, kSeed), kNoiseRadii, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  const IndexedMesh mesh = run (cloud, tvs);
  ASSERT_FALSE (mesh.empty ()) << tvs.getLastError ();
  // Closed and in one piece; not its genus: at this noise the fit can keep a small handle (chi 0
  // at 0.05 and 0.06, 2 at 0.055 with this seed), which is not what this test is about.
  const MeshTopology topo = analyzeMesh (mesh);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (topo.non_manifold_edges, 0u);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_LT (t::surfaceError (mesh, shape).mean, kNoisyMeanError);
  EXPECT_GE (tvs.getLastResult ().sample_coverage, kNoisyCoverage);
  for (const std::string& w : tvs.getLastWarnings ())
    EXPECT_EQ (w.find ("part of the data"), std::string::npos) << w;
}

TEST (TVSpline, AutomaticLevelsKeepTheCoarsestBetween16And32Cells)
{
  const pcl_ext::numerics::TVSplineParameters p;
  struct Case { int resolution, levels; };
  for (const Case k : {Case {16, 1}, Case {24, 1}, Case {32, 2}, Case {56, 2}, Case {64, 3}, Case {128, 3},
                       Case {256, 4}, Case {288, 5}, Case {512, 5}})
  {
    EXPECT_EQ (pcl_ext::numerics::levelsFor (p, k.resolution), k.levels) << k.resolution << " cells";
  }
  pcl_ext::numerics::TVSplineParameters given;
  given.levels = 3;
  EXPECT_EQ (pcl_ext::numerics::levelsFor (given, 32), 3) << "given levels are kept";
}

TEST (TVSpline, SparseSamplesGetCoarseCellsAndStayClosed)
{
  // 3 000 samples of a sphere: the automatic rule's count bound (64 sqrt(3000 / 50000) = 16) lowers
  // the minimum to its sparse floor of 32, solved in two levels; the surface is closed, genus 0,
  // within the cell-scaled bounds.
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (3000, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  const IndexedMesh mesh = run (cloud, tvs);
  ASSERT_EQ (tvs.getUsedResolution (), 32) << tvs.getLastResult ().resolution_choice.describe ();
  EXPECT_EQ (tvs.getLastResult ().resolution_choice.limited_by, "sparse minimum");
  EXPECT_EQ (tvs.getLevelStatistics ().size (), 2u);
  const MeshTopology topo = analyzeMesh (mesh);
  expectClosedManifold (topo, 0);
  const t::SurfaceError err = t::surfaceError (mesh, shape);
  const double h = cell (*cloud, 32);
  EXPECT_LT (err.mean, kMeanErrorCells * h);
  EXPECT_LT (err.max, kMaxErrorCells * h);
}

TEST (TVSpline, GenusTwoErrorShrinksAsTheResolutionDoubles)
{
  const t::Shape shape = t::genusTwo ();
  const auto cloud = shape.sample (2 * kPoints, kSeed);
  double previous = std::numeric_limits<double>::infinity ();
  for (int res : {8, 16, 32})
  {
    SCOPED_TRACE (res);
    pcl::TVSpline<pcl::PointNormal> tvs;
    tvs.setResolution (res);
    tvs.setLevels (2);
    tvs.setDataProjection (0); // the spline's own zero set: the data projection's error is the samples'
    const IndexedMesh mesh = run (cloud, tvs);
    expectClosedManifold (analyzeMesh (mesh), shape.genus);
    const t::SurfaceError err = t::surfaceError (mesh, shape);
    EXPECT_LT (err.mean, kShrinkRatio * previous);
    EXPECT_LT (err.mean, kMeanErrorCells * cell (*cloud, res));
    previous = err.mean;
  }
}

// On clean samples the vertices move from the spline's zero set onto the samples' own surface,
// closer to the truth; on noisy samples they stay on the spline, which averages the noise.
TEST (TVSpline, VerticesMoveOntoCleanSamplesNotOntoNoisyOnes)
{
  const t::Shape shape = t::genusTwo ();
  const auto clean = shape.sample (2 * kPoints, kSeed);
  const int res = 16;
  auto error = [&] (const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, int mode, std::size_t* moved,
                    double* ratio) {
    pcl::TVSpline<pcl::PointNormal> tvs;
    tvs.setResolution (res);
    tvs.setDataProjection (mode);
    const IndexedMesh mesh = run (cloud, tvs);
    expectClosedManifold (analyzeMesh (mesh), shape.genus);
    *moved = tvs.getLastResult ().data_projected_vertices;
    *ratio = tvs.getLastResult ().noise_ratio;
    return t::surfaceError (mesh, shape).mean;
  };
  std::size_t moved = 0;
  double ratio = 0.0;
  const double spline = error (clean, 0, &moved, &ratio);
  EXPECT_EQ (moved, 0u);
  const double projected = error (clean, -1, &moved, &ratio);
  EXPECT_GT (moved, 0u);
  EXPECT_LE (ratio, pcl_ext::numerics::TVSplineParameters ().data_projection_noise);
  std::printf ("genus 2 at %d: mean error %.3g cells on the spline, %.3g projected (noise ratio %.3f)\n", res,
               spline / cell (*clean, res), projected / cell (*clean, res), ratio);
  EXPECT_LT (projected, kProjectionGain * spline);

  const auto noisy = t::addNoise (*clean, kNoiseCells * cell (*clean, res), kSeed);
  const double noisy_auto = error (noisy, -1, &moved, &ratio);
  EXPECT_EQ (moved, 0u) << "noise ratio " << ratio;
  EXPECT_GT (ratio, pcl_ext::numerics::TVSplineParameters ().data_projection_noise);
  const double noisy_forced = error (noisy, 1, &moved, &ratio);
  EXPECT_GT (moved, 0u);
  std::printf ("noisy: mean error %.3g cells left on the spline, %.3g projected\n", noisy_auto / cell (*clean, res),
               noisy_forced / cell (*clean, res));
  EXPECT_LT (noisy_auto, noisy_forced) << "on noisy samples the projection would follow the noise";
}

TEST (TVSpline, FineLevelsSolveOnlyNearTheData)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (kPoints, kSeed);
  const int res = 64;
  const double h = cell (*cloud, res);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (res);
  const IndexedMesh near_only = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (near_only), 0);
  const auto levels = tvs.getLevelStatistics ();
  ASSERT_EQ (levels.size (), 3u);
  EXPECT_EQ (levels.front ().active_fraction, 1.0) << "the coarsest level solves on the whole box";
  for (std::size_t l = 1; l < levels.size (); ++l)
    EXPECT_LE (levels[l].active_fraction, levels[l - 1].active_fraction) << "level " << l;
  EXPECT_LT (levels.back ().active_fraction, kActiveFraction);
  const t::SurfaceError err = t::surfaceError (near_only, shape);
  EXPECT_LT (err.mean, kMeanErrorCells * h);

  auto p = tvs.getParameters ();
  p.active_margin = -1;
  tvs.setParameters (p);
  const IndexedMesh whole = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (whole), 0);
  for (const auto& level : tvs.getLevelStatistics ())
    EXPECT_EQ (level.active_fraction, 1.0);
  const t::SurfaceError err_whole = t::surfaceError (whole, shape);
  EXPECT_NEAR (err.mean, err_whole.mean, kSparseVsDenseCells * h);
  RecordProperty ("finest_active_fraction", std::to_string (levels.back ().active_fraction));
}

TEST (TVSpline, FinerLevelsAreStoredOnlyNearTheSurface)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (4 * kPoints, kSeed);
  const int res = 64;
  const double h = cell (*cloud, res);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (res);
  const IndexedMesh mesh = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (mesh), 0);
  const t::SurfaceError err = t::surfaceError (mesh, shape);
  EXPECT_LT (err.mean, kMeanErrorCells * h);
  EXPECT_LT (err.max, kMaxErrorCells * h);
  const auto& levels = tvs.getLevelStatistics ();
  ASSERT_EQ (levels.size (), 3u) << "automatic levels: at least 3";
  EXPECT_EQ (levels.front ().resolution, 16);
  const std::size_t stored = levels.back ().stored_coefficients;
  {
    pcl::TVSpline<pcl::PointNormal> coarse;
    coarse.setResolution (res / 2);
    expectClosedManifold (analyzeMesh (run (cloud, coarse)), 0);
    const std::size_t stored_half = coarse.getLevelStatistics ().back ().stored_coefficients;
    ASSERT_GT (stored_half, 0u);
    EXPECT_LT (static_cast<double> (stored), kStoredGrowth * static_cast<double> (stored_half))
      << stored << " coefficients at " << res << ", " << stored_half << " at " << res / 2;
    RecordProperty ("stored_growth", std::to_string (static_cast<double> (stored) / stored_half));
  }
  // The mesh is the zero set of the hierarchy the result holds (the finest level where it covers
  // the cell, a coarser one elsewhere), in the unit frame of the result.
  const auto& result = tvs.getLastResult ();
  const auto& unit = result.mesh.vertices;
  ASSERT_FALSE (unit.empty ());
  const double h_unit = 1.0 / res;
  std::size_t off = 0;
  for (const auto& v : unit)
  {
    Eigen::Vector3d g;
    const double f = result.spline.evaluate (v, &g);
    off += std::abs (f) > kZeroSetCells * g.norm () * h_unit;
  }
  EXPECT_EQ (off, 0u) << "of " << unit.size () << " vertices";
}

TEST (TVSpline, CoarseLevelsOfDenseSamplesFitASubset)
{
  const t::Shape shape = t::sphere ();
  const auto cloud = shape.sample (5 * kPoints, kSeed);
  const int res = 64;
  const double h = cell (*cloud, res);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (res);
  auto p = tvs.getParameters ();
  p.max_points_per_cell = kPointsPerCell;
  tvs.setParameters (p);
  const IndexedMesh subset = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (subset), 0);
  const auto levels = tvs.getLevelStatistics ();
  ASSERT_EQ (levels.size (), 3u);
  EXPECT_LT (static_cast<double> (levels.front ().points), kSubsetFraction * static_cast<double> (cloud->size ()))
    << "the coarsest level";
  EXPECT_EQ (levels.back ().points, cloud->size ()) << "the finest level fits every sample";
  const t::SurfaceError err = t::surfaceError (subset, shape);
  EXPECT_LT (err.mean, kMeanErrorCells * h);

  p.max_points_per_cell = 0.0;
  tvs.setParameters (p);
  const IndexedMesh all = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (all), 0);
  for (const auto& level : tvs.getLevelStatistics ())
    EXPECT_EQ (level.points, cloud->size ());
  EXPECT_NEAR (err.mean, t::surfaceError (all, shape).mean, kSparseVsDenseCells * h);
}

TEST (TVSpline, TorusAndGenusTwoHaveTheirGenus)
{
  for (const t::Shape& shape : {t::torus (), t::genusTwo ()})
  {
    SCOPED_TRACE (shape.name);
    const auto cloud = shape.sample (2 * kPoints, kSeed);
    pcl::TVSpline<pcl::PointNormal> tvs;
    tvs.setResolution (32);
    const IndexedMesh mesh = run (cloud, tvs);
    expectClosedManifold (analyzeMesh (mesh), shape.genus);
    const t::SurfaceError err = t::surfaceError (mesh, shape);
    const double h = cell (*cloud, 32);
    EXPECT_LT (err.mean, 2.0 * kMeanErrorCells * h);
  }
}

TEST (TVSpline, RemovedCapIsClosedNearlyFlat)
{
  const double cut = 0.92;
  const t::Shape shape = t::sphereWithoutCaps (cut);
  const auto cloud = shape.sample (kPoints, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (32);
  // Three levels (8 / 16 / 32), the hierarchy this bound was set on; the automatic two at 32
  // (16 / 32) leave the patch 0.73 cells above the cut (doc/TUNING.md "levels").
  tvs.setLevels (3);
  const IndexedMesh mesh = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (mesh), 0);
  const double h = cell (*cloud, 32);
  double top = 0.0;
  for (const auto& v : mesh.vertices)
    top = std::max (top, std::abs (v.z ()));
  EXPECT_LT (top, cut + kCapBulgeCells * h) << "the patch bulges towards the removed cap";
  EXPECT_GT (top, cut - kCapBulgeCells * h) << "the patch sinks below the cut";
}

TEST (TVSpline, SplitBregmanEnergyDecreasesWithBoundedRises)
{
  const auto cloud = t::torus ().sample (kPoints, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  auto p = tvs.getParameters ();
  p.resolution = 16;
  p.levels = 2;
  p.solver_tolerance = 1e-8; // exact c-steps: the monotonicity is a property of the exact iteration
  p.solver_max_iterations = 2000;
  p.tolerance = 0.0;
  p.iterations_coarse = 15;
  p.iterations_fine = 5;
  tvs.setParameters (p);
  run (cloud, tvs);
  ASSERT_EQ (tvs.getLevelStatistics ().size (), 2u);
  for (const auto& level : tvs.getLevelStatistics ())
  {
    ASSERT_GE (level.energy.size (), 2u);
    for (std::size_t i = 1; i < level.energy.size (); ++i)
      EXPECT_LE (level.energy[i], level.energy[i - 1] * (1.0 + kEnergyRise)) << "step " << i;
  }
  // The coarse level starts from c = 0 and must come down by a clear margin.
  const auto& coarse = tvs.getLevelStatistics ().front ();
  EXPECT_LT (coarse.energy.back (), kEnergyDrop * coarse.energy.front ());
  for (const auto& level : tvs.getLevelStatistics ())
  {
    EXPECT_LE (level.energy.back (), level.energy.front () * (1.0 + kEnergyRise));
  }
}

TEST (TVSpline, TotalVariationRemovesSheetsOnSparseAndNoisySamples)
{
  // Sparse and noisy samples of the unit sphere (noise sigma 0.05 radii along random directions).
  // Least squares alone (lambda = 0) leaves the field free between the samples: it grows sheets far
  // from any point (unsupported components) and floating blobs near the noisy ones; the TV fit of
  // the same samples is closed and, on nearly every seed, one component with no sheet. Asserted as
  // counts over several seeds, not per seed: which seed gives which outcome is incidental.
  // (Measured, seeds 1-8: TV one component on 23 of 24 runs, one unsupported piece over all 24; least
  // squares 300 points: sheets on 7 of 8 seeds, 500: 8 of 8, 4 000: 54-66 sheets on every seed.
  // TV's Euler characteristic is 2 on 17 of 24: 5 % noise makes small handles; not asserted here.)
  constexpr double kSigma = 0.05;
  constexpr int kSeeds = 6;                ///< seeds 1 .. kSeeds for the sparse sizes
  constexpr int kDenseSeeds = 3;           ///< and 1 .. kDenseSeeds for kPoints
  constexpr int kMinTVSingle = kSeeds - 1; ///< TV: runs of one component (of kSeeds)
  constexpr int kMaxTVSheets = 1;          ///< TV: runs with an unsupported component (of kSeeds)
  constexpr int kMinLSQSheets = 4;         ///< least squares: runs with one (of kSeeds, sparse)
  constexpr std::size_t kMinDenseLSQSheets = 10; ///< least squares, kPoints: sheets per run
  const t::Shape shape = t::sphere ();
  for (const int points : {300, 500, kPoints})
  {
    const bool dense = points == kPoints;
    const int seeds = dense ? kDenseSeeds : kSeeds;
    int tv_single = 0, tv_sheets = 0, lsq_sheets = 0;
    for (int seed = 1; seed <= seeds; ++seed)
    {
      SCOPED_TRACE (testing::Message () << points << " points, seed " << seed);
      const auto cloud = t::addNoise (*shape.sample (points, seed), kSigma, seed);
      pcl::TVSpline<pcl::PointNormal> tvs;
      tvs.setResolution (32);
      tvs.setRemoveUnsupportedComponents (false);
      const MeshTopology tv = analyzeMesh (run (cloud, tvs));
      EXPECT_EQ (tv.boundary_edges, 0u);
      EXPECT_EQ (tv.non_manifold_edges, 0u);
      EXPECT_EQ (tvs.getLastResult ().removed_components, 0u);
      tv_single += tv.components == 1 ? 1 : 0;
      tv_sheets += tvs.getLastResult ().unsupported_components > 0 ? 1 : 0;
      // The per-level statistics carry the counts of the finest level's mesh.
      EXPECT_EQ (tvs.getLevelStatistics ().back ().components, tv.components);
      EXPECT_EQ (tvs.getLevelStatistics ().back ().unsupported_components,
                 tvs.getLastResult ().unsupported_components);

      tvs.setLambda (0.0);
      const MeshTopology lsq = analyzeMesh (run (cloud, tvs));
      EXPECT_EQ (lsq.boundary_edges, 0u) << "the extra pieces are closed too";
      const std::size_t sheets = tvs.getLastResult ().unsupported_components;
      lsq_sheets += sheets > 0 ? 1 : 0;
      EXPECT_EQ (tvs.getLevelStatistics ().back ().components, lsq.components);
      if (dense)
      {
        EXPECT_GE (sheets, kMinDenseLSQSheets) << "least squares alone grows sheets";
      }
    }
    SCOPED_TRACE (testing::Message () << points << " points");
    if (!dense)
    {
      EXPECT_GE (tv_single, kMinTVSingle);
      EXPECT_LE (tv_sheets, kMaxTVSheets);
      EXPECT_GE (lsq_sheets, kMinLSQSheets) << "least squares alone grows sheets";
    }
    else
    {
      EXPECT_EQ (tv_single, seeds);
      EXPECT_EQ (tv_sheets, 0);
    }
  }
}

TEST (TVSpline, InconsistentOrientationIsDetected)
{
  const t::Shape shape = t::torus ();
  const auto cloud = shape.sample (kPoints, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (16);
  tvs.setLevels (2);
  run (cloud, tvs);
  EXPECT_LT (tvs.getLastResult ().orientation_disagreement, kConsistentDisagreement);
  EXPECT_TRUE (tvs.getLastWarnings ().empty ());
  // Random signs: refused with the reason (issue 11: a mesh of chi -1796 and exit 0), no mesh.
  const IndexedMesh scrambled = run (t::scrambleOrientation (*cloud), tvs);
  EXPECT_GT (tvs.getLastResult ().orientation_disagreement, kScrambledDisagreement);
  EXPECT_GT (tvs.getLastResult ().orientation_disagreement, pcl_ext::numerics::kOrientationDisagreementUnoriented);
  EXPECT_TRUE (scrambled.triangles.empty ());
  EXPECT_NE (tvs.getLastError ().find ("look unoriented"), std::string::npos) << tvs.getLastError ();
}

TEST (TVSpline, InwardNormalsGiveTheOutwardSurface)
{
  // Every normal reversed (consistent, but inward): issue 11 saw an inside-out mesh of volume
  // -4.18 and exit 0. The fit to -n is -f, so the surface is the same, faced outward, and said.
  const t::Shape shape = t::torus ();
  auto cloud = shape.sample (kPoints, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (32);
  const IndexedMesh outward = run (cloud, tvs);
  EXPECT_FALSE (tvs.getLastResult ().normals_inward);
  for (auto& p : *cloud)
    p.getNormalVector3fMap () = -p.getNormalVector3fMap ();
  const IndexedMesh inward = run (cloud, tvs);
  EXPECT_TRUE (tvs.getLastResult ().normals_inward);
  const MeshTopology topo = analyzeMesh (inward);
  expectClosedManifold (topo, 1);
  EXPECT_NEAR (topo.signed_volume, analyzeMesh (outward).signed_volume, kExactVolumeRel * shape.volume);
  ASSERT_EQ (tvs.getLastWarnings ().size (), 1u);
  EXPECT_NE (tvs.getLastWarnings ()[0].find ("point inward"), std::string::npos) << tvs.getLastWarnings ()[0];
  // The field is the outward one too: negative inside the tube, positive in the hole.
  const auto& field = tvs.getImplicitField ();
  EXPECT_LT (field.signedDistance (Eigen::Vector3d (1.0, 0.0, 0.0)), 0.0);
  EXPECT_GT (field.signedDistance (Eigen::Vector3d (0.0, 0.0, 0.0)), 0.0);
}

TEST (TVSpline, ProgressIsMonotoneAndCancelReturnsEmpty)
{
  const auto cloud = t::sphere ().sample (kPoints, kSeed);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (32);
  std::vector<double> fractions;
  std::vector<std::string> phases;
  tvs.setProgressCallback ([&] (double f, const std::string& phase) {
    fractions.push_back (f);
    if (phases.empty () || phases.back () != phase)
      phases.push_back (phase);
    return true;
  });
  const IndexedMesh mesh = run (cloud, tvs);
  EXPECT_FALSE (mesh.empty ());
  ASSERT_GE (fractions.size (), 10u);
  for (std::size_t i = 1; i < fractions.size (); ++i)
    EXPECT_GE (fractions[i], fractions[i - 1]) << "call " << i;
  EXPECT_DOUBLE_EQ (fractions.back (), 1.0);
  EXPECT_GE (phases.size (), 4u) << "fit per level, mesh, done";

  int calls = 0;
  tvs.setProgressCallback ([&] (double, const std::string&) { return ++calls < 5; });
  const IndexedMesh cancelled = run (cloud, tvs);
  EXPECT_TRUE (cancelled.empty ());
  EXPECT_TRUE (tvs.getLastResult ().cancelled);
  EXPECT_NE (tvs.getLastError ().find ("cancel"), std::string::npos) << tvs.getLastError ();
}

TEST (TVSpline, PointTypeWithColourWorks)
{
  const auto cloud = t::sphere ().sample (kPoints, kSeed);
  pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr rgb (new pcl::PointCloud<pcl::PointXYZRGBNormal>);
  for (const auto& p : *cloud)
  {
    pcl::PointXYZRGBNormal q;
    q.getVector3fMap () = p.getVector3fMap ();
    q.getNormalVector3fMap () = p.getNormalVector3fMap ();
    q.r = 200;
    rgb->push_back (q);
  }
  pcl::TVSpline<pcl::PointXYZRGBNormal> tvs;
  tvs.setInputCloud (rgb);
  tvs.setResolution (16);
  pcl::PolygonMesh mesh;
  tvs.reconstruct (mesh);
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  expectClosedManifold (analyzeMesh (m), 0);
}

TEST (TVSpline, MissingNormalsAndBadInputAreRejected)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  pcl::PolygonMesh mesh;
  // No input, empty input.
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_FALSE (tvs.getLastError ().empty ());
  tvs.setInputCloud (pcl::PointCloud<pcl::PointNormal>::Ptr (new pcl::PointCloud<pcl::PointNormal>));
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  // One zero normal.
  auto cloud = t::sphere ().sample (500, kSeed);
  (*cloud)[17].normal_x = (*cloud)[17].normal_y = (*cloud)[17].normal_z = 0.0f;
  tvs.setInputCloud (cloud);
  tvs.setResolution (16);
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (tvs.getLastError ().find ("normal"), std::string::npos) << tvs.getLastError ();
  // Non-finite normal.
  (*cloud)[17].normal_x = std::numeric_limits<float>::quiet_NaN ();
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  // Bad parameters.
  (*cloud)[17].normal_x = 1.0f;
  tvs.setResolution (4);
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (tvs.getLastError ().find ("resolution"), std::string::npos);
  tvs.setResolution (16);
  tvs.setLambda (std::numeric_limits<double>::quiet_NaN ());
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (tvs.getLastError ().find ("lambda"), std::string::npos) << tvs.getLastError ();
  // Planar input encloses nothing.
  tvs.setLambda (-1.0); // automatic
  for (auto& p : *cloud)
    p.z = 0.0f;
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
}

// ---- local refinement -------------------------------------------------------------------------

namespace {

/// A fin kFinCells uniform cells thick through a sphere, at kFinResolution cells.
constexpr int kFinResolution = 32;
constexpr double kFinCells = 0.6;
/// Samples farther than this (cells) from f = 0 ask for the finer level: below the default, so that
/// the refinement covers the fin's faces, not only its rim.
constexpr double kFinRefineDistance = 0.02;
/// A memory limit this many times the uniform levels' estimate: the refinement does not fit.
constexpr double kUniformOnlyLimit = 1.01;
/// The refined level covers at most this share of the box's cells.
constexpr double kRefinedFraction = 0.2;
/// Mean distance of the samples to the mesh with refinement over that without (at most; measured
/// 0.64 with the refined level's weights kept from the finest uniform level's, 0.37 with its own,
/// which grew a handle there).
constexpr double kRefinedMeanRatio = 0.75;

/// Mean distance of \a samples to \a mesh (world units; the mesh's distance field on voxels of
/// side \a voxel).
double
meanDistance (const IndexedMesh& mesh, const pcl::PointCloud<pcl::PointNormal>& samples, double voxel)
{
  const pcl_ext::numerics::ImplicitField d = pcl_ext::numerics::ImplicitField::fromMesh (
    mesh, openvdb::math::Transform::createLinearTransform (voxel), 4.0f, pcl_ext::numerics::Frame {});
  double sum = 0.0;
  for (const auto& p : samples)
    sum += std::abs (d.signedDistance (p.getVector3fMap ().cast<double> ()));
  return sum / static_cast<double> (samples.size ());
}

} // namespace

// The refined level is solved around the samples that ask for it only (here a refine distance
// below the default, so that the fin asks), and f stays one spline
// sampled on one grid: the mesh is closed and manifold across the refinement boundary.
TEST (TVSpline, RefinementAroundAThinFinIsLocalCloserToTheSamplesAndWatertight)
{
  // Sphere of radius 0.5, fin 1.8 x 1.8 wide: the box's longest side is 1.8.
  const double h = 1.8 / kFinResolution;
  const t::Shape shape = t::sphereWithFin (0.5, Eigen::Vector3d (0.9, 0.9, 0.5 * kFinCells * h));
  const auto cloud = shape.sample (40000, kSeed);

  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (kFinResolution);
  tvs.setLevels (3); // the uniform hierarchy these bounds were set on (8 / 16 / 32)
  tvs.setRefineLevels (0);
  const IndexedMesh uniform = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (uniform), 0);
  for (const auto& level : tvs.getLevelStatistics ())
    EXPECT_FALSE (level.refinement);

  tvs.setRefineLevels (1);
  tvs.setRefineDistance (kFinRefineDistance);
  const IndexedMesh refined = run (cloud, tvs);
  // Watertight, manifold, one outward component of genus 0 across the refinement boundary. (With
  // the refined level's own weights, alpha and lambda shrunk with its h, this fin got a handle.)
  const MeshTopology topo = analyzeMesh (refined);
  expectClosedManifold (topo, 0);
  const auto& levels = tvs.getLevelStatistics ();
  ASSERT_FALSE (levels.empty ());
  ASSERT_TRUE (levels.back ().refinement) << "the fin's samples ask for a finer level";
  EXPECT_EQ (levels.back ().resolution, 2 * kFinResolution);
  EXPECT_GT (levels.back ().refine_samples, 0u);
  EXPECT_LT (levels.back ().active_fraction, kRefinedFraction) << "refined around the samples that asked only";
  const double mean_uniform = meanDistance (uniform, *cloud, h / 8.0);
  const double mean_refined = meanDistance (refined, *cloud, h / 8.0);
  EXPECT_LE (mean_refined, kRefinedMeanRatio * mean_uniform);
  RecordProperty ("mean_distance_uniform", std::to_string (mean_uniform));
  RecordProperty ("mean_distance_refined", std::to_string (mean_refined));
  std::printf ("refined around %zu samples (%.1f %% of the cells); mean distance of the samples %.3g -> %.3g cells\n",
               levels.back ().refine_samples, 100.0 * levels.back ().active_fraction, mean_uniform / h, mean_refined / h);

  // A limit the uniform levels fit under but the refinement does not: skipped, said, still a mesh.
  const double estimate = tvs.getLastResult ().estimated_bytes;
  ASSERT_GT (estimate, 0.0);
  tvs.setMaxMemory (static_cast<std::size_t> (estimate * kUniformOnlyLimit));
  const IndexedMesh limited = run (cloud, tvs);
  expectClosedManifold (analyzeMesh (limited), 0);
  EXPECT_FALSE (tvs.getLevelStatistics ().back ().refinement);
  EXPECT_GT (tvs.getLastResult ().refinement_skipped_bytes, 0.0);
  bool said = false;
  for (const std::string& w : tvs.getLastWarnings ())
    said = said || w.find ("refinement was skipped") != std::string::npos;
  EXPECT_TRUE (said) << "the skipped refinement is a warning";
}

TEST (TVSpline, ACavityThinnerThanACellIsFilledAThickOneKept)
{
  // A unit sphere holding a flat void (a square of side 1 inside it) kThinCells cells thick at
  // kRes cells: the spline closes it as a cavity (two components, with fill_thin_cavities false),
  // but whether walls that close meet at a rim is below what it resolves - the sealed gaps of
  // sparse scans look the same (the corpus' homer: chin over chest). Filled by default: one
  // component of genus 0 holding the sphere's volume, reported and warned. A void kThickCells
  // thick is resolved and kept.
  constexpr double kThinCells = 0.7, kThickCells = 3.0, kVolumeRelTol = 0.03;
  constexpr int kRes = 32, kPoints = 8000;
  const double h = 2.2 / kRes; // the cell, near enough (the box is padded): the thicknesses are far from 1
  const double ball = 4.0 / 3.0 * 3.14159265358979323846;
  {
    const auto cloud = t::sphereWithVoid (1.0, kThinCells * h).sample (kPoints, kSeed);
    pcl::TVSpline<pcl::PointNormal> kept;
    kept.setResolution (kRes);
    kept.setFillThinCavities (false);
    const MeshTopology cavity = analyzeMesh (run (cloud, kept));
    EXPECT_EQ (cavity.components, 2u) << "the spline no longer closes the void: the filling is untested";
    EXPECT_EQ (kept.getLastResult ().thin_cavities, 0u);
    pcl::TVSpline<pcl::PointNormal> tvs;
    tvs.setResolution (kRes);
    const IndexedMesh mesh = run (cloud, tvs);
    ASSERT_FALSE (mesh.empty ()) << tvs.getLastError ();
    const MeshTopology topo = analyzeMesh (mesh);
    expectClosedManifold (topo, 0);
    EXPECT_EQ (tvs.getLastResult ().thin_cavities, 1u);
    EXPECT_NEAR (topo.signed_volume, ball, kVolumeRelTol * ball);
    bool warned = false;
    for (const std::string& w : tvs.getLastWarnings ())
      warned = warned || w.find ("cavity") != std::string::npos;
    EXPECT_TRUE (warned);
  }
  const t::Shape thick = t::sphereWithVoid (1.0, kThickCells * h);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setResolution (kRes);
  const IndexedMesh mesh = run (thick.sample (kPoints, kSeed), tvs);
  ASSERT_FALSE (mesh.empty ()) << tvs.getLastError ();
  const MeshTopology topo = analyzeMesh (mesh);
  EXPECT_EQ (topo.components, 2u);
  EXPECT_EQ (topo.euler, 4);
  EXPECT_EQ (topo.boundary_edges, 0u);
  EXPECT_EQ (tvs.getLastResult ().thin_cavities, 0u);
  EXPECT_NEAR (topo.signed_volume, thick.volume, kVolumeRelTol * ball);
}
