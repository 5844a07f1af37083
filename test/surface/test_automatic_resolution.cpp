// SPDX-License-Identifier: BSD-3-Clause
// The classes at their default, automatic resolution (issue 21): a narrow gap raises the cells
// where the density allows, and the memory estimate made before the work is close to what the run
// used, and refuses above a limit. Measured: two spheres 0.021 apart (24 000 samples) fused at
// 209 - 376 cells (the gap 2.2 - 3.9 cells wide) and stayed two at 400 - 408 (4.1 - 4.2 cells).
#include "shapes.h"

#include <pcl_ext/core/memory.h>
#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/pcl_mesh.h>
#include <pcl_ext/surface/tv_spline.h>

#include <gtest/gtest.h>

#include <malloc.h>

#include <cmath>
#include <cstdio>

using pcl_ext::numerics::IndexedMesh;
namespace t = pcl_ext::test;

namespace {

constexpr double kMemoryEstimateTol = 0.25; ///< |estimate - measured| / measured of the memory a run adds
constexpr double kFeatureTol = 0.5;        ///< measured gap vs kGap, relative: the gap widens off the axis, and the 0.2 % of samples that must see it reach where it is 1.3 kGap wide
constexpr double kGap = 0.04;               ///< gap between the two spheres of radius 0.5 (world units)
constexpr int kSpherePoints = 8000;         ///< samples per sphere
constexpr std::uint32_t kSeed = 7;

/** Two spheres of radius 0.5, kGap apart along x, kSpherePoints samples each. */
pcl::PointCloud<pcl::PointNormal>::Ptr
twoCloseSpheres ()
{
  const double c = 0.5 + kGap / 2.0;
  auto cloud = t::translated (*t::sphere (0.5).sample (kSpherePoints, kSeed), Eigen::Vector3d (-c, 0.0, 0.0));
  *cloud += *t::translated (*t::sphere (0.5).sample (kSpherePoints, kSeed + 1), Eigen::Vector3d (c, 0.0, 0.0));
  return cloud;
}

std::size_t
components (const pcl::PolygonMesh& mesh)
{
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  return pcl_ext::numerics::analyzeMesh (m).components;
}

} // namespace

TEST (AutomaticResolution, TwoSpheresANarrowGapApartStayTwo)
{
  const auto cloud = twoCloseSpheres ();
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
  const auto& choice = lsp.getLastResult ().resolution_choice;
  // The gap is what the samples show as the thinnest feature, and it raised the cells (up to
  // what the density allows).
  EXPECT_TRUE (choice.limited_by == "feature" || choice.limited_by == "density cap") << choice.describe ();
  const double scale = lsp.getCellSize () * lsp.getUsedResolution (); // world length of the unit frame
  EXPECT_NEAR (choice.feature * scale, kGap, kFeatureTol * kGap) << choice.describe ();
  EXPECT_GT (lsp.getUsedResolution (), choice.density_resolution);
  const auto& r = lsp.getLastResult ();
  EXPECT_EQ (components (mesh), 2u) << "at " << lsp.getUsedResolution () << ": " << choice.describe () << "; initial "
                                    << r.initial_components << ", coarse retry " << r.coarse_retry << ", levels "
                                    << r.levels.size () << ", winding " << (!r.levels.empty () && r.levels[0].winding_number);
  // The gap is narrow enough to matter: at half the density's cells (the gap under 2 cells) a
  // flow that grows freely fuses the two (at the density's own cells, 3.4 cells across, they
  // stayed two, while 24 000 samples 0.021 apart fused at 3.9: that flow's limit is near 4 cells);
  // growing without joining (the default) it keeps them two, the joins it refused reported.
  pcl::LevelSetPDE<pcl::PointNormal> coarse;
  coarse.setInputCloud (cloud);
  coarse.setResolution (choice.density_resolution / 2);
  pcl::PolygonMesh apart;
  coarse.reconstruct (apart);
  ASSERT_FALSE (apart.polygons.empty ()) << coarse.getLastError ();
  ASSERT_EQ (coarse.getLastResult ().initial_components, 2u) << "the start fused them: a wider gap is needed";
  EXPECT_EQ (components (apart), 2u) << "at " << choice.density_resolution / 2;
  ASSERT_FALSE (coarse.getLastResult ().levels.empty ());
  EXPECT_GT (coarse.getLastResult ().levels.front ().unjoined_voxels, 0u);
  coarse.setGrowWithoutJoining (false);
  pcl::PolygonMesh fused;
  coarse.reconstruct (fused);
  ASSERT_FALSE (fused.polygons.empty ()) << coarse.getLastError ();
  EXPECT_EQ (components (fused), 1u) << "at " << choice.density_resolution / 2
                                     << ": the free growth no longer fuses them, so this no longer tests the refusal";
}

TEST (AutomaticResolution, APlateThinnerThanTheWindingLayerRaisesTheCells)
{
  // A square plate 2 x 2 x 0.06 with 10 000 samples: the samples' spacing caps the cells at 136,
  // the plate 4.1 of them thick, so that the normals' winding number encloses no volume beyond the
  // 3 voxels next to the samples that their planes decide, and is refused; the tagging start
  // then loses the plate (measured: it vanishes). With the raise (max_thin_raise, the default) the
  // winding number is computed again on finer grids until it encloses (168 cells here), and the
  // run goes there: one closed genus-0 plate of the plate's volume, the raise reported and warned.
  constexpr double kPlateHalf = 0.03, kPlateVolumeTol = 0.05;
  constexpr int kPlatePoints = 10000;
  const t::Shape plate = t::box (Eigen::Vector3d (1.0, 1.0, kPlateHalf));
  const auto cloud = plate.sample (kPlatePoints, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
  const auto& r = lsp.getLastResult ();
  const int chosen = r.resolution_choice.resolution;
  EXPECT_GT (r.raised_resolution, chosen) << r.resolution_choice.describe ();
  EXPECT_LE (r.raised_resolution, lsp.getMaxThinRaise () * chosen);
  EXPECT_EQ (lsp.getUsedResolution (), r.raised_resolution);
  ASSERT_FALSE (r.levels.empty ());
  EXPECT_TRUE (r.levels.front ().winding_number);
  bool warned = false;
  for (const std::string& w : lsp.getLastWarnings ())
    warned = warned || w.find ("resolution raised") != std::string::npos;
  EXPECT_TRUE (warned);
  IndexedMesh m;
  pcl_ext::fromPolygonMesh (mesh, m);
  const auto topo = pcl_ext::numerics::analyzeMesh (m);
  t::expectClosedManifold (topo, 0);
  EXPECT_NEAR (topo.signed_volume, plate.volume, kPlateVolumeTol * plate.volume);

  pcl::LevelSetPDE<pcl::PointNormal> fixed;
  fixed.setInputCloud (cloud);
  fixed.setMaxThinRaise (0.0);
  pcl::PolygonMesh lost;
  fixed.reconstruct (lost);
  EXPECT_EQ (fixed.getLastResult ().raised_resolution, 0);
  EXPECT_TRUE (lost.polygons.empty () || components (lost) != 1u)
    << "the plate no longer defeats the start without the winding number: pick a thinner one to keep testing the raise";
}

namespace {

/** Reconstruct \a n samples of the unit sphere with \a method at its automatic resolution and
  * compare its memory estimate with what the run added to this process (peak - resident before).
  * The sizes grow from test to test, so that each run's peak is this process's highest even when
  * the tests share one process (ctest gives each its own). */
template <typename Method> void
expectMemoryEstimate (Method& method, int n)
{
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP () << "AddressSanitizer's shadow memory and redzones multiply the peak: the estimate is of a plain build";
#endif
  const auto cloud = t::sphere ().sample (n, kSeed);
  malloc_trim (0);
  const double before = static_cast<double> (pcl_ext::numerics::currentResidentBytes ());
  method.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  method.reconstruct (mesh);
  ASSERT_FALSE (mesh.polygons.empty ()) << method.getLastError ();
  const double used = static_cast<double> (pcl_ext::numerics::peakResidentBytes ()) - before;
  const double estimate = method.getLastResult ().estimated_bytes;
  ASSERT_GT (used, 0.0);
  const auto& choice = method.getLastResult ().resolution_choice;
  std::printf ("memory: %d points at %d, samples %.3f cells apart: estimate %.1f MB, used %.1f MB\n", n,
               method.getUsedResolution (), choice.spacing * choice.resolution, estimate / 1e6, used / 1e6);
  EXPECT_NEAR (estimate, used, kMemoryEstimateTol * used)
    << n << " points at resolution " << method.getUsedResolution () << ": estimate "
    << pcl_ext::numerics::formatBytes (estimate) << ", used " << pcl_ext::numerics::formatBytes (used);
}

} // namespace

// Three sizes each: the estimate follows the points and the cells the samples chose.
TEST (AutomaticResolution, LevelSetPDEMemoryEstimateA_5000Points)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  expectMemoryEstimate (lsp, 5000);
}

TEST (AutomaticResolution, LevelSetPDEMemoryEstimateB_20000Points)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  expectMemoryEstimate (lsp, 20000);
}

TEST (AutomaticResolution, LevelSetPDEMemoryEstimateC_80000Points)
{
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  expectMemoryEstimate (lsp, 80000);
}

TEST (AutomaticResolution, TVSplineMemoryEstimateA_50000Points)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  expectMemoryEstimate (tvs, 50000);
}

TEST (AutomaticResolution, TVSplineMemoryEstimateB_150000Points)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  expectMemoryEstimate (tvs, 150000);
}

TEST (AutomaticResolution, TVSplineMemoryEstimateC_300000Points)
{
  pcl::TVSpline<pcl::PointNormal> tvs;
  expectMemoryEstimate (tvs, 300000);
}

TEST (AutomaticResolution, AboveTheMemoryLimitTheRunIsRefusedWithWhatWouldFit)
{
  const auto cloud = t::sphere ().sample (5000, kSeed);
  pcl::LevelSetPDE<pcl::PointNormal> lsp;
  lsp.setInputCloud (cloud);
  lsp.setMaxMemory (5000000); // 5 MB
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (lsp.getLastError ().find ("more than the 5 MB allowed"), std::string::npos) << lsp.getLastError ();
  EXPECT_GT (lsp.getLastResult ().estimated_bytes, 5e6);
  pcl::TVSpline<pcl::PointNormal> tvs;
  tvs.setInputCloud (cloud);
  tvs.setMaxMemory (1000000); // 1 MB: nothing fits
  tvs.reconstruct (mesh);
  EXPECT_TRUE (mesh.polygons.empty ());
  EXPECT_NE (tvs.getLastError ().find ("more than the 1 MB allowed"), std::string::npos) << tvs.getLastError ();
  // A limit the estimate is under changes nothing.
  lsp.setMaxMemory (static_cast<std::size_t> (4.0 * lsp.getLastResult ().estimated_bytes));
  lsp.reconstruct (mesh);
  EXPECT_FALSE (mesh.polygons.empty ()) << lsp.getLastError ();
}
