// SPDX-License-Identifier: BSD-3-Clause
#include "shapes.h"

#include <pcl_ext/surface/normal_orientation.h>
#include <pcl_ext/surface/vertex_attributes.h> // kIncompleteCoverage

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace t = pcl_ext::test;

namespace {

/** The Status of the call as a bool, its message in \a error. */
bool
succeeded (const pcl_ext::numerics::Status& s, std::string& error)
{
  error = s.message;
  return s.ok;
}

// Named tolerances.
constexpr double kMinOutwardShare = 0.99;    ///< share of normals with a positive dot with the analytic one
constexpr double kMaxMeanAngleDeg = 3.0;     ///< mean angle between estimated and analytic normal (clean samples)
constexpr double kUnitLength = 1e-5;         ///< | |n| - 1 | of every output normal (float)
constexpr double kMinCopyCosine = 0.9;      ///< cos of the angle of a coincident copy's normal to the radius
constexpr double kKeptDirection = 1e-4;      ///< 1 - |n_out . n_in| when input normals are re-oriented
constexpr double kPropagationAgreement = 0.9999; ///< min_agreement that leaves many points to the propagation
constexpr int kPoints = 4000;
constexpr int kTorusPoints = 6000;
constexpr int kPlatePoints = 20000;
constexpr double kPlateHalfThickness = 0.05; ///< 0.04 thick: about two spacings of 20 000 samples
constexpr std::uint32_t kSeed = 7;
constexpr int kFinPoints = 20000;
constexpr double kFinSphereRadius = 0.5;
constexpr double kFinHalfThickness = 0.03;   ///< 0.06 thick: one cell of a field at 32 over the fin's 1.8
constexpr int kCoarseFieldResolution = 32;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

struct Accuracy
{
  double outward_share = 0.0;  ///< dot with the analytic normal > 0
  double mean_angle_deg = 0.0; ///< of the unoriented directions (angle in [0, 90])
  double max_unit_error = 0.0;
};

/** Compare \a out with the analytic normals of \a truth (same points, same order). */
Accuracy
accuracy (const pcl::PointCloud<pcl::PointNormal>& out, const pcl::PointCloud<pcl::PointNormal>& truth)
{
  Accuracy a;
  EXPECT_EQ (out.size (), truth.size ());
  if (out.size () != truth.size () || out.empty ())
    return a;
  std::size_t outward = 0;
  double angle = 0.0;
  for (std::size_t i = 0; i < out.size (); ++i)
  {
    EXPECT_EQ (out[i].getVector3fMap (), truth[i].getVector3fMap ()) << "point " << i << " moved";
    const Eigen::Vector3d n = out[i].getNormalVector3fMap ().cast<double> ();
    const Eigen::Vector3d m = truth[i].getNormalVector3fMap ().cast<double> ().normalized ();
    a.max_unit_error = std::max (a.max_unit_error, std::abs (n.norm () - 1.0));
    const double c = n.normalized ().dot (m);
    if (c > 0.0)
      ++outward;
    angle += std::acos (std::min (1.0, std::abs (c))) * kRadToDeg;
  }
  a.outward_share = static_cast<double> (outward) / out.size ();
  a.mean_angle_deg = angle / out.size ();
  return a;
}

void
expectOriented (const t::Shape& shape, int points)
{
  const auto truth = shape.sample (points, kSeed);
  const auto xyz = t::dropNormals (*truth);
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, {}, &r), error)) << error;
  EXPECT_TRUE (error.empty ());
  const Accuracy a = accuracy (out, *truth);
  EXPECT_GE (a.outward_share, kMinOutwardShare);
  EXPECT_LT (a.mean_angle_deg, kMaxMeanAngleDeg);
  EXPECT_LT (a.max_unit_error, kUnitLength);
  EXPECT_EQ (r.input_points, static_cast<std::size_t> (points));
  EXPECT_EQ (r.output_points, static_cast<std::size_t> (points));
  EXPECT_EQ (r.estimated, static_cast<std::size_t> (points));
  EXPECT_EQ (r.oriented_by_field + r.propagated + r.unresolved, static_cast<std::size_t> (points));
  EXPECT_EQ (r.dropped, 0u);
  std::cout << "[          ] " << shape.name << ": outward " << 100.0 * a.outward_share << " %, mean angle "
            << a.mean_angle_deg << " deg; by field " << r.oriented_by_field << ", propagated " << r.propagated
            << ", unresolved " << r.unresolved << ", flipped " << r.flipped << "; field " << r.field_seconds
            << " s, pca " << r.estimation_seconds << " s, orientation " << r.orientation_seconds << " s\n";
}

} // namespace

TEST (NormalOrientation, SphereWithoutNormals) { expectOriented (t::sphere (), kPoints); }

TEST (NormalOrientation, TorusWithoutNormals) { expectOriented (t::torus (), kTorusPoints); }

TEST (NormalOrientation, PropagationOrientsWhatTheFieldLeavesOpen)
{
  // A demanding agreement leaves part of the points to the propagation over the k-NN graph.
  const t::Shape shape = t::torus ();
  const auto truth = shape.sample (kTorusPoints, kSeed);
  pcl_ext::NormalOrientationOptions opts;
  opts.min_agreement = kPropagationAgreement;
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*t::dropNormals (*truth), out, opts, &r), error)) << error;
  EXPECT_GT (r.propagated, static_cast<std::size_t> (kTorusPoints / 10));
  EXPECT_GT (r.oriented_by_field, 0u);
  EXPECT_EQ (r.unresolved, 0u);
  const Accuracy a = accuracy (out, *truth);
  EXPECT_GE (a.outward_share, kMinOutwardShare);
  std::cout << "[          ] torus, min agreement " << kPropagationAgreement << ": by field " << r.oriented_by_field
            << ", propagated " << r.propagated << ", outward " << 100.0 * a.outward_share << " %\n";
}

TEST (NormalOrientation, PropagationDoesNotCrossAThinPlate)
{
  // A plate three sample spacings thick, its points left to the propagation (the coarse level set
  // gives no usable field this thin: one seed orients all): a neighbour on the other face has a
  // normal line as parallel as one on the same face, and the opposite side (50 % outward before
  // the propagation ranked such edges last).
  const t::Shape shape = t::box (Eigen::Vector3d (1.0, 1.0, kPlateHalfThickness));
  const auto truth = shape.sample (kPlatePoints, kSeed);
  pcl_ext::NormalOrientationOptions opts;
  opts.refine_field_coverage = 0.0; // the field at the samples' resolution holds the plate: 65 points propagated
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*t::dropNormals (*truth), out, opts, &r), error)) << error;
  EXPECT_GT (r.propagated, static_cast<std::size_t> (kPlatePoints / 10));
  const Accuracy a = accuracy (out, *truth);
  EXPECT_GE (a.outward_share, kMinOutwardShare);
  std::cout << "[          ] plate: by field " << r.oriented_by_field
            << ", propagated " << r.propagated << ", outward " << 100.0 * a.outward_share << " %\n";
}

TEST (NormalOrientation, AFieldThatMissesAThinPartIsComputedAgainAtTheSamplesResolution)
{
  // A fin a cell thick at the field's resolution pinches off that field's surface, and its points
  // would be oriented by propagation alone; at the resolution 20 000 samples ask for it is a few
  // cells thick.
  const t::Shape shape = t::sphereWithFin (kFinSphereRadius, Eigen::Vector3d (0.9, 0.6, kFinHalfThickness));
  const auto truth = shape.sample (kFinPoints, kSeed);
  const auto xyz = t::dropNormals (*truth);
  pcl_ext::NormalOrientationOptions opts;
  opts.field_resolution = kCoarseFieldResolution;
  const double refine_below = opts.refine_field_coverage;
  opts.refine_field_coverage = 0.0;
  pcl::PointCloud<pcl::PointNormal> coarse, refined;
  pcl_ext::NormalOrientationResult r0, r1;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, coarse, opts, &r0), error)) << error;
  EXPECT_EQ (r0.field_resolution, kCoarseFieldResolution);
  EXPECT_LT (r0.field_coverage, refine_below) << "the fin should pinch off at " << kCoarseFieldResolution;
  EXPECT_FALSE (r0.field_refined);
  EXPECT_EQ (r0.refined_field_resolution, 0);
  opts.refine_field_coverage = refine_below;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, refined, opts, &r1), error)) << error;
  EXPECT_TRUE (r1.field_refined);
  EXPECT_GT (r1.field_resolution, kCoarseFieldResolution);
  EXPECT_GE (r1.field_coverage, pcl_ext::kIncompleteCoverage);
  const Accuracy a0 = accuracy (coarse, *truth), a1 = accuracy (refined, *truth);
  EXPECT_GE (a1.outward_share, kMinOutwardShare);
  std::cout << "[          ] fin: field " << r0.field_resolution << " covers " << 100.0 * r0.field_coverage
            << " %, outward " << 100.0 * a0.outward_share << " %; field " << r1.field_resolution << " covers "
            << 100.0 * r1.field_coverage << " %, outward " << 100.0 * a1.outward_share << " %\n";
}

TEST (NormalOrientation, AnOpenScanIsOrientedWithoutAField)
{
  // The lower half of a sphere encloses no volume: the coarse level set fails (the samples are
  // sparse for its 128 cells, and the opening lets the flow through), and the orientation is
  // propagated from the point farthest from the centroid, turned away from it.
  const auto sphere = t::sphere ().sample (2 * kPoints, kSeed);
  pcl::PointCloud<pcl::PointNormal> truth;
  for (const auto& p : *sphere)
    if (p.z < 0.f)
      truth.push_back (p);
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*t::dropNormals (truth), out, {}, &r), error)) << error;
  EXPECT_FALSE (r.field_error.empty ()) << "the level set was expected to fail on an open scan";
  EXPECT_GE (r.seeded, 1u);
  EXPECT_EQ (r.oriented_by_field, 0u);
  EXPECT_EQ (r.seeded + r.propagated + r.unresolved, truth.size ());
  const Accuracy a = accuracy (out, truth);
  EXPECT_GE (a.outward_share, kMinOutwardShare);
  std::cout << "[          ] open hemisphere: " << r.field_error << "; seeded " << r.seeded << ", propagated "
            << r.propagated << ", unresolved " << r.unresolved << ", outward " << 100.0 * a.outward_share << " %\n";

  // A closed shape keeps the field's verdict: no seeds.
  pcl_ext::NormalOrientationResult closed;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*t::dropNormals (*sphere), out, {}, &closed), error)) << error;
  EXPECT_TRUE (closed.field_error.empty ()) << closed.field_error;
  EXPECT_EQ (closed.seeded, 0u);
}

TEST (NormalOrientation, ScrambledOrientationIsRepaired)
{
  for (const t::Shape& shape : {t::sphere (), t::torus ()})
  {
    const auto truth = shape.sample (kPoints, kSeed);
    const auto scrambled = t::scrambleOrientation (*truth);
    pcl::PointCloud<pcl::PointNormal> cloud = *scrambled;
    pcl_ext::NormalOrientationResult r;
    std::string error;
    ASSERT_TRUE (succeeded (pcl_ext::orientNormals (cloud, {}, &r), error)) << shape.name << ": " << error;
    EXPECT_EQ (r.estimated, 0u) << shape.name << ": valid input normals must be kept";
    const Accuracy a = accuracy (cloud, *truth);
    EXPECT_GE (a.outward_share, kMinOutwardShare) << shape.name;
    EXPECT_LT (a.mean_angle_deg, kKeptDirection * kRadToDeg) << shape.name << ": directions changed";
    // Every other normal was reversed: about half of them must have been flipped back.
    EXPECT_NEAR (static_cast<double> (r.flipped), kPoints / 2.0, (1.0 - kMinOutwardShare) * kPoints) << shape.name;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < cloud.size (); ++i)
      kept += 1.0 - std::abs (cloud[i].getNormalVector3fMap ().dot ((*truth)[i].getNormalVector3fMap ())) < kKeptDirection;
    EXPECT_EQ (kept, cloud.size ()) << shape.name;
  }
}

TEST (NormalOrientation, MissingInputNormalsAreEstimated)
{
  const auto truth = t::sphere ().sample (kPoints, kSeed);
  pcl::PointCloud<pcl::PointNormal> cloud = *truth;
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (std::size_t i = 0; i < cloud.size (); i += 10)
    cloud[i].getNormalVector3fMap () = (i % 20 == 0) ? Eigen::Vector3f::Zero () : Eigen::Vector3f (nan, nan, nan);
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::orientNormals (cloud, {}, &r), error)) << error;
  EXPECT_EQ (r.estimated, static_cast<std::size_t> (kPoints / 10));
  const Accuracy a = accuracy (cloud, *truth);
  EXPECT_GE (a.outward_share, kMinOutwardShare);
  EXPECT_LT (a.mean_angle_deg, kMaxMeanAngleDeg);
  EXPECT_LT (a.max_unit_error, kUnitLength);
}

TEST (NormalOrientation, NonFinitePointsAreDropped)
{
  const auto truth = t::sphere ().sample (kPoints, kSeed);
  auto xyz = t::dropNormals (*truth);
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  xyz->emplace_back (nan, 0.f, 0.f);
  xyz->emplace_back (0.f, std::numeric_limits<float>::infinity (), 0.f);
  xyz->is_dense = false;
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, {}, &r), error)) << error;
  EXPECT_EQ (r.non_finite_points, 2u);
  EXPECT_EQ (out.size (), static_cast<std::size_t> (kPoints));
  EXPECT_TRUE (out.is_dense);
  EXPECT_GE (accuracy (out, *truth).outward_share, kMinOutwardShare);
}

TEST (NormalOrientation, CoincidentPointsGetAUsableNormalOrAreDropped)
{
  // 30 copies of one point on the sphere: every neighbourhood of them is degenerate for PCA.
  const auto truth = t::sphere ().sample (kPoints, kSeed);
  auto xyz = t::dropNormals (*truth);
  for (int i = 0; i < 30; ++i)
    xyz->push_back ((*xyz)[0]);
  pcl::PointCloud<pcl::PointNormal> out;
  pcl_ext::NormalOrientationResult r;
  std::string error;
  ASSERT_TRUE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, {}, &r), error)) << error;
  // All 31 copies have a degenerate neighbourhood (their 16 nearest neighbours are copies), and
  // the copies that are kept get the field's direction there: outward along the sphere's radius.
  constexpr std::size_t kCopies = 31;
  EXPECT_GE (r.invalid_pca, kCopies);
  EXPECT_LT (r.dropped, kCopies) << "every copy dropped: the field gradient was not used";
  const Eigen::Vector3f at = (*xyz)[0].getVector3fMap ();
  std::size_t kept_copies = 0;
  for (const auto& p : out)
  {
    ASSERT_TRUE (p.getNormalVector3fMap ().allFinite ());
    ASSERT_NEAR (p.getNormalVector3fMap ().norm (), 1.0, kUnitLength);
    if ((p.getVector3fMap () - at).norm () < 1e-6f)
    {
      ++kept_copies;
      EXPECT_GT (p.getNormalVector3fMap ().dot (at.normalized ()), kMinCopyCosine);
    }
  }
  EXPECT_EQ (kept_copies + r.dropped, kCopies);
  std::cout << "[          ] coincident: invalid PCA " << r.invalid_pca << ", replaced by field "
            << r.replaced_by_field << ", dropped " << r.dropped << "\n";
}

TEST (NormalOrientation, BadInputIsRejected)
{
  pcl::PointCloud<pcl::PointNormal> out;
  std::string error;
  pcl::PointCloud<pcl::PointXYZ> empty;
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (empty, out, {}, nullptr), error));
  EXPECT_FALSE (error.empty ());
  EXPECT_TRUE (out.empty ());

  const auto few = t::dropNormals (*t::sphere ().sample (9, kSeed));
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (*few, out, {}, nullptr), error));
  EXPECT_NE (error.find ("10"), std::string::npos) << error;
  EXPECT_TRUE (out.empty ());

  pcl::PointCloud<pcl::PointXYZ> all_nan;
  for (int i = 0; i < 50; ++i)
    all_nan.emplace_back (std::numeric_limits<float>::quiet_NaN (), 0.f, 0.f);
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (all_nan, out, {}, nullptr), error));
  EXPECT_FALSE (error.empty ());

  pcl::PointCloud<pcl::PointXYZ> plane; // no volume for the level set, no side for a seed
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j)
      plane.emplace_back (0.05f * i, 0.05f * j, 0.f);
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (plane, out, {}, nullptr), error));
  EXPECT_FALSE (error.empty ());
  EXPECT_TRUE (out.empty ());

  pcl_ext::NormalOrientationOptions bad_k;
  bad_k.k_neighbors = 2;
  const auto xyz = t::dropNormals (*t::sphere ().sample (kPoints, kSeed));
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, bad_k, nullptr), error));
  EXPECT_FALSE (error.empty ());
  pcl_ext::NormalOrientationOptions bad_coverage;
  bad_coverage.refine_field_coverage = 1.5;
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, bad_coverage, nullptr), error));
  EXPECT_NE (error.find ("coverage"), std::string::npos) << error;

  // orientNormals leaves the cloud alone on failure.
  auto small = *t::sphere ().sample (5, kSeed);
  const auto before = small;
  error.clear ();
  EXPECT_FALSE (succeeded (pcl_ext::orientNormals (small, {}, nullptr), error));
  EXPECT_FALSE (error.empty ());
  ASSERT_EQ (small.size (), before.size ());
  for (std::size_t i = 0; i < small.size (); ++i)
    EXPECT_EQ (small[i].getNormalVector3fMap (), before[i].getNormalVector3fMap ());
}

TEST (NormalOrientation, ProgressCallbackCancels)
{
  const auto xyz = t::dropNormals (*t::sphere ().sample (kPoints, kSeed));
  pcl_ext::NormalOrientationOptions opts;
  int calls = 0;
  opts.progress = [&calls] (double, const std::string&) { return ++calls < 3; };
  pcl::PointCloud<pcl::PointNormal> out;
  std::string error;
  EXPECT_FALSE (succeeded (pcl_ext::estimateOrientedNormals (*xyz, out, opts, nullptr), error));
  EXPECT_NE (error.find ("cancel"), std::string::npos) << error;
  EXPECT_TRUE (out.empty ());
}

TEST (NormalOrientation, TheNormalSourceRuleOfTheToolAndTheBenchmark)
{
  auto cloud = t::sphere ().sample (100, kSeed);
  std::size_t finite = 0, valid = 0;
  pcl_ext::countNormals (*cloud, finite, valid);
  EXPECT_EQ (finite, 100u);
  EXPECT_EQ (valid, 100u);
  EXPECT_EQ (pcl_ext::chooseNormalSource (finite, valid), pcl_ext::NormalSource::input);
  EXPECT_EQ (pcl_ext::chooseNormalSource (finite, valid, true), pcl_ext::NormalSource::orient);
  // A zero and a NaN normal: TVSpline would reject them, so the cloud is re-oriented.
  (*cloud)[3].normal_x = (*cloud)[3].normal_y = (*cloud)[3].normal_z = 0.f;
  (*cloud)[7].normal_y = std::numeric_limits<float>::quiet_NaN ();
  // A point with a NaN coordinate counts neither as finite nor as valid.
  (*cloud)[9].x = std::numeric_limits<float>::quiet_NaN ();
  pcl_ext::countNormals (*cloud, finite, valid);
  EXPECT_EQ (finite, 99u);
  EXPECT_EQ (valid, 97u);
  EXPECT_EQ (pcl_ext::chooseNormalSource (finite, valid), pcl_ext::NormalSource::orient);
  EXPECT_EQ (pcl_ext::chooseNormalSource (finite, 0), pcl_ext::NormalSource::estimate);
  EXPECT_EQ (pcl_ext::chooseNormalSource (finite, 0, true), pcl_ext::NormalSource::estimate);
}
