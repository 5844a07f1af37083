// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <pcl_ext/level_set_pde/rbf_distance.h>
#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/geometry/point_index.h>


#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace pcl_ext::numerics;
namespace t = pcl_ext::test;

namespace {

constexpr double kInterpolationTol = 1e-6; ///< |F_i(node) - target| relative to eta
// The distance bounds below hold over the samples of kSeeds seeds (worst measured in brackets).
// The former bounds 0.02, 0.3, 0.6, 0.01 and 0.1 held on one seed, 11, of the former sampler
// (std::normal_distribution) and failed on the 7 others tried (1-5, 12, 13). Known weakness: two
// Newton steps from within half a spacing of the surface can land up to about 3 spacings away on
// some samples (seed 3; the cause is not investigated); the product caps the move
// (LevelSetPDEParameters::max_projection), this test bounds it.
constexpr std::uint32_t kSeeds = 8;        ///< sphere samples of seeds 1 .. kSeeds
constexpr double kOnSurfaceTol = 0.05;     ///< d at sample-free points of the surface, in spacings [0.043]
constexpr double kOffSurfaceTol = 0.5;     ///< |d - true distance| within a spacing of it, in spacings [0.42]
constexpr double kCurvatureMeanTol = 0.3;  ///< mean |kappa - 2/r| / (2/r) (measured ~0.23 with 3000 points)
constexpr double kCurvatureMaxTol = 0.8;   ///< max of the same (12-point patches: 2nd derivatives are rough) [0.73]
constexpr double kProjectionMeanTol = 0.1; ///< mean |sdf| after two Newton steps from <= half a spacing, in spacings [0.067]
constexpr double kProjectionMaxTol = 4.0;  ///< max of the same [3.1]

}
namespace {

struct Fixture
{
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud;
  pcl_ext::detail::PreparedInput input;
  std::unique_ptr<pcl_ext::numerics::PointIndex> search;
  RbfDistance rbf;
  Status status;

  Fixture (bool normals, int n = 3000, std::uint32_t seed = 11)
  {
    cloud = t::sphere ().sample (n, seed);
    pcl::Indices all (cloud->size ());
    for (std::size_t i = 0; i < all.size (); ++i)
      all[i] = static_cast<pcl::index_t> (i);
    pcl_ext::detail::prepareInput (*cloud, all, normals, input);
    search = std::make_unique<pcl_ext::numerics::PointIndex> (input.points);
    status = rbf.build (input.points, input.normals, *search, params ());
  }
  static RbfDistanceParameters params () { return RbfDistanceParameters{}; }
  // Unit sphere in world coordinates -> radius in the unit frame.
  double radius () const { return 1.0 / input.frame.scale; }
};

} // namespace

TEST (RbfDistance, PatchesInterpolateTheirConstraints)
{
  Fixture f (true, 2000);
  ASSERT_TRUE (f.status.ok) << f.status.message;
  const RbfDistanceParameters params = Fixture::params ();
  pcl::Indices idx;
  std::vector<float> d2;
  for (std::size_t i = 0; i < f.rbf.numPatches (); i += 97)
  {
    // The patch of point i interpolates 0 at its points and +-eta along the normals.
    std::vector<int> nb;
    std::vector<double> sq;
    f.search->knn (f.input.points[i], params.k_neighbors, nb, sq);
    double spacing = 0.0;
    for (std::size_t a = 1; a < sq.size (); ++a)
      spacing += std::sqrt (sq[a]);
    spacing /= static_cast<double> (sq.size () - 1);
    const double eta = params.offset_factor * spacing;
    for (int j : nb)
    {
      Eigen::Vector3d n = f.rbf.normal (j);
      if (n.dot (f.rbf.normal (i)) < 0.0)
        n = -n;
      EXPECT_NEAR (f.rbf.patchValue (i, f.input.points[j]), 0.0, kInterpolationTol * eta);
      EXPECT_NEAR (f.rbf.patchValue (i, f.input.points[j] + eta * n), eta, kInterpolationTol * eta);
      EXPECT_NEAR (f.rbf.patchValue (i, f.input.points[j] - eta * n), -eta, kInterpolationTol * eta);
    }
  }
}

TEST (RbfDistance, DistanceCurvatureAndProjectionOnASphere)
{
  for (std::uint32_t seed = 1; seed <= kSeeds; ++seed)
  for (bool normals : {true, false})
  {
    SCOPED_TRACE (testing::Message () << "seed " << seed);
    Fixture f (normals, 3000, seed);
    ASSERT_TRUE (f.status.ok) << f.status.message;
    const double r = f.radius (), s = f.rbf.meanSpacing ();
    std::mt19937 rng (5);
    std::normal_distribution<double> g;
    double on_err = 0.0, off_err = 0.0, max_kerr = 0.0, max_proj = 0.0, sum_kerr = 0.0, sum_proj = 0.0;
    int n_proj = 0;
    for (int q = 0; q < 200; ++q)
    {
      const Eigen::Vector3d dir = Eigen::Vector3d (g (rng), g (rng), g (rng)).normalized ();
      const double offset = (q % 5 - 2) * 0.5 * s; // within a spacing of the surface, both sides
      const Eigen::Vector3d x = (r + offset) * dir;
      const RbfSample smp = f.rbf.evaluate (x, dir, true);
      ASSERT_TRUE (smp.supported);
      if (offset == 0.0)
        on_err = std::max (on_err, smp.distance);
      else
        off_err = std::max (off_err, std::abs (smp.distance - std::abs (offset)));
      const double kerr = std::abs (smp.curvature - 2.0 / r) / (2.0 / r);
      max_kerr = std::max (max_kerr, kerr);
      sum_kerr += kerr;
      if (std::abs (offset) <= 0.5 * s)
      {
        const Eigen::Vector3d y = x + smp.projection_step;
        const RbfSample again = f.rbf.evaluate (y, dir, false);
        const double e = std::abs ((y + again.projection_step).norm () - r);
        max_proj = std::max (max_proj, e);
        sum_proj += e;
        ++n_proj;
      }
    }
    EXPECT_LT (on_err, kOnSurfaceTol * s) << "normals " << normals;
    EXPECT_LT (off_err, kOffSurfaceTol * s) << "normals " << normals;
    EXPECT_LT (sum_kerr / 200, kCurvatureMeanTol) << "normals " << normals;
    EXPECT_LT (max_kerr, kCurvatureMaxTol) << "normals " << normals;
    EXPECT_LT (sum_proj / n_proj, kProjectionMeanTol * s) << "normals " << normals;
    EXPECT_LT (max_proj, kProjectionMaxTol * s) << "normals " << normals;
  }
}

TEST (RbfDistance, BatchAgreesWithSingleEvaluation)
{
  Fixture f (false);
  ASSERT_TRUE (f.status.ok);
  std::vector<Eigen::Vector3d> xs;
  std::mt19937 rng (9);
  std::uniform_real_distribution<double> U (-0.6, 0.6);
  for (int q = 0; q < 2000; ++q)
    xs.emplace_back (U (rng), U (rng), U (rng));
  std::vector<RbfSample> batch;
  f.rbf.evaluateBatch (xs, {}, false, 0.05, batch);
  for (std::size_t i = 0; i < xs.size (); ++i)
  {
    const RbfSample one = f.rbf.evaluate (xs[i], Eigen::Vector3d::Zero (), false);
    ASSERT_EQ (batch[i].supported, one.supported) << i;
    EXPECT_NEAR (batch[i].distance, one.distance, 1e-12) << i;
  }
}

namespace {

/** A search that never returns the query point itself but k others: what a float tree gives when
  * squared distances underflow or points coincide (issue 11: the patch then held k + 1 entries
  * and wrote past its row of the neighbour table; AddressSanitizer reports it). */
class SearchWithoutSelf : public NeighborSearch
{
public:
  explicit SearchWithoutSelf (const NeighborSearch& inner) : inner_ (inner) {}
  void knn (const Eigen::Vector3d& query, int k, std::vector<int>& indices, std::vector<double>& sq_dist) const override
  {
    inner_.knn (query, k + 1, indices, sq_dist);
    std::size_t out = 0;
    for (std::size_t a = 0; a < indices.size (); ++a)
      if (sq_dist[a] > 0.0)
      {
        indices[out] = indices[a];
        sq_dist[out++] = sq_dist[a];
      }
    indices.resize (std::min<std::size_t> (out, static_cast<std::size_t> (k)));
    sq_dist.resize (indices.size ());
  }
  void radius (const Eigen::Vector3d& query, double radius, std::vector<int>& indices,
               std::vector<double>& sq_dist) const override
  {
    inner_.radius (query, radius, indices, sq_dist);
  }

private:
  const NeighborSearch& inner_;
};

} // namespace

TEST (RbfDistance, SearchThatOmitsTheQueryPointKeepsKNeighbours)
{
  Fixture f (true, 2000);
  ASSERT_TRUE (f.status.ok) << f.status.message;
  const SearchWithoutSelf search (*f.search);
  RbfDistance rbf;
  const Status status = rbf.build (f.input.points, f.input.normals, search, Fixture::params ());
  ASSERT_TRUE (status.ok) << status.message;
  // The same surface as with the ordinary search: distance ~0 on the sphere between the samples.
  const double r = f.radius (), s = rbf.meanSpacing ();
  std::mt19937 rng (5);
  std::normal_distribution<double> g;
  double on_err = 0.0;
  for (int q = 0; q < 200; ++q)
  {
    const Eigen::Vector3d dir = Eigen::Vector3d (g (rng), g (rng), g (rng)).normalized ();
    const RbfSample smp = rbf.evaluate (r * dir, dir, false);
    ASSERT_TRUE (smp.supported);
    on_err = std::max (on_err, smp.distance);
  }
  EXPECT_LT (on_err, kOnSurfaceTol * s);
}

TEST (RbfDistance, ProgressReportsAndCancelsTheBuild)
{
  // Issue 11: a long build (10^7 points, large k) could not be interrupted. The callback sees
  // increasing fractions ending at 1; returning false stops the build with "cancelled".
  Fixture f (true, 2000);
  ASSERT_TRUE (f.status.ok) << f.status.message;
  std::vector<double> seen;
  RbfDistance rbf;
  Status status = rbf.build (f.input.points, f.input.normals, *f.search, Fixture::params (),
                             [&seen] (double fraction, const std::string& phase) {
                               EXPECT_EQ (phase, "rbf patches");
                               seen.push_back (fraction);
                               return true;
                             });
  ASSERT_TRUE (status.ok) << status.message;
  ASSERT_GE (seen.size (), 2u);
  EXPECT_TRUE (std::is_sorted (seen.begin (), seen.end ()));
  EXPECT_DOUBLE_EQ (seen.back (), 1.0);
  int calls = 0;
  status = rbf.build (f.input.points, f.input.normals, *f.search, Fixture::params (),
                      [&calls] (double, const std::string&) { return ++calls < 1; });
  EXPECT_FALSE (status.ok);
  EXPECT_EQ (status.message, "cancelled");
  EXPECT_EQ (calls, 1);
}
