// SPDX-License-Identifier: BSD-3-Clause
// The automatic resolution (issue 21): it follows the samples' density, rises for thin parts and
// gaps only as far as the density allows, and keeps to its bounds.
#include "shapes.h"

#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/geometry/resolution_choice.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/geometry/point_index.h>


#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

using namespace pcl_ext::numerics;
namespace t = pcl_ext::test;

namespace {

constexpr double kDensityTol = 0.15; ///< resolution vs cells_per_spacing / spacing, relative (rounding to 8 and sampling)
constexpr double kFeatureTol = 0.25;    ///< measured thinnest feature vs the true gap, relative (given normals) [0.04]
constexpr double kFeatureTolPca = 0.35; ///< the same with PCA normals of 10 samples, which tilt where they span both sides [0.26]

/** A cloud in the unit frame with its search (the way the classes hand it to the numerics). */
struct Prepared
{
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud;
  pcl_ext::detail::PreparedInput input;
  std::unique_ptr<pcl_ext::numerics::PointIndex> search;

  explicit Prepared (pcl::PointCloud<pcl::PointNormal>::Ptr c) : cloud (std::move (c))
  {
    pcl::Indices all (cloud->size ());
    for (std::size_t i = 0; i < all.size (); ++i)
      all[i] = static_cast<pcl::index_t> (i);
    pcl_ext::detail::prepareInput (*cloud, all, true, input);
    search = std::make_unique<pcl_ext::numerics::PointIndex> (input.points);
  }
  ResolutionChoice choose (const ResolutionRule& rule, bool normals = true) const
  {
    static const std::vector<Eigen::Vector3d> none;
    return chooseResolution (input.points, normals ? input.normals : none, *search, rule);
  }
  double unit (double world) const { return world / input.frame.scale; }
};

/** A unit sphere (\a n samples, fixed seed) with a thin fin: two parallel squares 0.6 x 0.6 at
  * x in [1, 1.6], \a gap apart along z, sampled at the sphere's density, normals facing away from
  * each other (a plate of thickness gap, a twentieth of the samples). */
pcl::PointCloud<pcl::PointNormal>::Ptr
sphereWithFin (int n, double gap, std::uint32_t seed)
{
  auto cloud = t::sphere ().sample (n, seed);
  const int fin = static_cast<int> (std::lround (n * 0.72 / (4.0 * M_PI)));
  std::mt19937 rng (seed);
  std::uniform_real_distribution<float> u (0.f, 0.6f);
  for (int i = 0; i < fin; ++i)
  {
    pcl::PointNormal p;
    const bool top = i % 2 == 0;
    p.x = 1.f + u (rng);
    p.y = u (rng) - 0.3f;
    p.z = static_cast<float> (top ? gap / 2.0 : -gap / 2.0);
    p.normal_x = p.normal_y = 0.f;
    p.normal_z = top ? 1.f : -1.f;
    cloud->push_back (p);
  }
  return cloud;
}

} // namespace

TEST (ResolutionChoice, FollowsTheSampleDensityOnASmoothShape)
{
  const ResolutionRule rule {1.6, 2.5, 4.0, 32, 1024, 8};
  int previous = 0;
  for (int n : {2000, 8000, 32000})
  {
    const Prepared p (t::sphere ().sample (n, 3));
    const ResolutionChoice c = p.choose (rule);
    const double spacing = nearestSpacing (p.input.points, *p.search);
    EXPECT_NEAR (c.resolution, rule.cells_per_spacing / spacing, kDensityTol * c.resolution) << n << " points";
    EXPECT_EQ (c.limited_by, "spacing") << n;
    EXPECT_EQ (c.feature, 0.0) << n << ": a sphere has no part thinner than 4 cells";
    EXPECT_EQ (c.resolution % rule.multiple, 0);
    if (previous > 0) // four times the points: twice the cells along a side
    {
      EXPECT_NEAR (static_cast<double> (c.resolution) / previous, 2.0, 2.0 * kDensityTol) << n;
    }
    previous = c.resolution;
  }
}

TEST (ResolutionChoice, TheSampleCountBoundsTheCellsWhenAsked)
{
  // TVSpline's form: the density would give more than min_resolution to a compact shape at the
  // reference count; the count bound keeps min_resolution there and grows as sqrt(N) above it.
  ResolutionRule rule {1.6, 2.5, 4.0, 32, 1024, 8};
  rule.count_reference = 8000.0;
  int previous = 0;
  for (int n : {8000, 32000})
  {
    const Prepared p (t::sphere ().sample (n, 3));
    const ResolutionChoice c = p.choose (rule);
    ASSERT_GT (c.density_resolution, rule.min_resolution * std::sqrt (n / rule.count_reference)) << c.describe ();
    EXPECT_EQ (c.limited_by, "sample count") << c.describe ();
    EXPECT_LE (c.resolution, c.count_resolution) << c.describe ();
    EXPECT_GT (c.resolution, c.count_resolution - rule.multiple) << c.describe ();
    if (previous > 0) // four times the points: about twice the cells
    {
      EXPECT_NEAR (static_cast<double> (c.resolution) / previous, 2.0, 2.0 * kDensityTol) << n;
    }
    previous = c.resolution;
  }
  rule.count_reference = 0.0;
  const Prepared p (t::sphere ().sample (8000, 3));
  EXPECT_EQ (p.choose (rule).limited_by, "spacing") << "no count bound without a reference";
}

TEST (ResolutionChoice, BelowTheReferenceCountTheMinimumFallsToTheSparseMinimum)
{
  // TVSpline's form: min_resolution holds at the reference count; with sparse_min_resolution,
  // fewer samples get the count bound, min_resolution * sqrt(N / reference) rounded to the
  // nearest multiple, but never fewer cells than sparse_min_resolution; without it, min_resolution.
  ResolutionRule rule {1.6, 2.5, 4.0, 64, 1024, 8};
  rule.count_reference = 32000.0;
  rule.sparse_min_resolution = 32;
  struct Case { int n; int expected; };
  // 64 sqrt(n / 32000), to the nearest multiple of 8: 2000 -> 16 (below 32: 32), 8000 -> 32,
  // 14000 -> 42.3 (40), 18000 -> 48, 29000 -> 60.9 (64), 31990 -> 63.99 (64: a few points short
  // of the reference do not cost a step), 32000 -> 64.
  for (const Case k : {Case {2000, 32}, Case {8000, 32}, Case {14000, 40}, Case {18000, 48}, Case {29000, 64},
                       Case {31990, 64}, Case {32000, 64}})
  {
    const Prepared p (t::sphere ().sample (k.n, 3));
    const ResolutionChoice c = p.choose (rule);
    ASSERT_GT (c.density_resolution, rule.min_resolution * std::sqrt (k.n / rule.count_reference)) << c.describe ();
    EXPECT_EQ (c.resolution, k.expected) << k.n << " samples: " << c.describe ();
    if (k.expected < rule.min_resolution)
    {
      EXPECT_EQ (c.limited_by, "sparse minimum") << c.describe ();
    }
    ResolutionRule plain = rule;
    plain.sparse_min_resolution = 0;
    EXPECT_EQ (p.choose (plain).resolution, std::max (k.expected, rule.min_resolution)) << k.n << ": no sparse minimum";
  }
  // A user's maximum below the minimum: the count bound still comes from the rule's minimum (64),
  // and the result stays at or below the maximum: 14 000 samples get 40 with a maximum of 48.
  {
    ResolutionRule low = rule;
    low.max_resolution = 48;
    const Prepared p (t::sphere ().sample (14000, 3));
    const ResolutionChoice c = p.choose (low);
    EXPECT_EQ (c.resolution, 40) << c.describe ();
    EXPECT_EQ (c.limited_by, "sparse minimum") << c.describe ();
    low.max_resolution = 32;
    const ResolutionChoice d = p.choose (low);
    EXPECT_EQ (d.resolution, 32) << d.describe ();
    EXPECT_EQ (d.limited_by, "max_resolution") << d.describe ();
  }
  rule.sparse_min_resolution = 4;
  EXPECT_FALSE (validate (rule).ok) << "a sparse minimum below 8 cells";
}

TEST (ResolutionChoice, AThinFinGetsFeatureCellsAcrossUpToTheDensityCap)
{
  const ResolutionRule rule {1.6, 2.5, 4.0, 32, 1024, 8};
  // The samples lie about 0.0126 apart (mean nearest distance): a fin 2 spacings thick is thinner
  // than 4 density cells (2.5 spacings) and thicker than the one spacing below which a sample's
  // own sheet is not told from the other side.
  const double gap = 0.025;
  for (bool normals : {true, false})
  {
    const Prepared p (sphereWithFin (20000, gap, 5));
    const ResolutionChoice c = p.choose (rule, normals);
    ASSERT_GT (c.feature, 0.0) << "normals " << normals << ": " << c.describe ();
    const double tol = normals ? kFeatureTol : kFeatureTolPca;
    EXPECT_NEAR (c.feature, p.unit (gap), tol * p.unit (gap)) << "normals " << normals;
    EXPECT_GT (c.feature_resolution, c.density_resolution);
    EXPECT_GT (c.resolution, c.density_resolution);
    // The feature's cells, unless the density caps them first (PCA's thinner estimate can).
    EXPECT_GE (c.resolution, std::min (c.feature_resolution, c.cap_resolution - rule.multiple)) << c.describe ();
    EXPECT_LE (c.resolution, c.cap_resolution);
    EXPECT_EQ (c.limited_by, c.feature_resolution <= c.cap_resolution ? "feature" : "density cap");
    if (normals)
    {
      EXPECT_GE (c.feature * c.resolution, rule.feature_cells * (1.0 - tol));
    }
  }
  // A fin 1.4 spacings thick asks for more than the samples support: the density cap decides.
  const Prepared thin (sphereWithFin (20000, 0.018, 5));
  const ResolutionChoice c = thin.choose (rule);
  EXPECT_EQ (c.limited_by, "density cap") << c.describe ();
  EXPECT_LE (c.resolution, c.cap_resolution);
  EXPECT_LE (c.spacing * c.resolution, rule.max_cells_per_spacing);
  // Without the fin the sphere alone asks for the density's cells.
  const Prepared plain (t::sphere ().sample (20000, 5));
  EXPECT_LT (plain.choose (rule).resolution, c.resolution);
}

TEST (ResolutionChoice, AConcaveCreaseIsNotAGap)
{
  // Two unit squares meeting at a right angle (z = 0 and x = 0, normals +z and +x): a sample near
  // the crease has the other wall within 45 degrees of its normal line, but facing across.
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>> ();
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  for (int i = 0; i < 8000; ++i)
  {
    pcl::PointNormal p;
    const bool floor = i % 2 == 0;
    p.x = floor ? u (rng) : 0.f;
    p.y = u (rng);
    p.z = floor ? 0.f : u (rng);
    p.normal_x = floor ? 0.f : 1.f;
    p.normal_y = 0.f;
    p.normal_z = floor ? 1.f : 0.f;
    cloud->push_back (p);
  }
  const ResolutionRule rule {1.6, 2.5, 4.0, 32, 1024, 8};
  for (bool normals : {true, false})
  {
    const Prepared p (cloud);
    const ResolutionChoice c = p.choose (rule, normals);
    EXPECT_EQ (c.feature, 0.0) << "normals " << normals << ": " << c.describe ();
    EXPECT_EQ (c.limited_by, "spacing");
  }
}

TEST (ResolutionChoice, KeepsToItsBounds)
{
  const Prepared dense (t::sphere ().sample (32000, 3));
  ResolutionRule rule {1.6, 2.5, 4.0, 32, 64, 8};
  ResolutionChoice c = dense.choose (rule);
  EXPECT_EQ (c.resolution, 64);
  EXPECT_EQ (c.limited_by, "max_resolution");
  // 120 samples: their spacing asks for about 19 cells, well below the minimum (200 asked for 24
  // or 25 depending on which samples the spacing's every-7th-point mean saw).
  const Prepared sparse (t::sphere ().sample (120, 3));
  rule.max_resolution = 512;
  c = sparse.choose (rule);
  EXPECT_EQ (c.resolution, rule.min_resolution);
  EXPECT_EQ (c.limited_by, "min_resolution");
  EXPECT_FALSE (c.describe ().empty ());
  rule.max_resolution = 16; // below the minimum: the maximum wins, and says so
  c = sparse.choose (rule);
  EXPECT_EQ (c.resolution, 16);
  EXPECT_EQ (c.limited_by, "max_resolution");
  rule.max_resolution = 2000;
  EXPECT_FALSE (validate (rule).ok);
}
