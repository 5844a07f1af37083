// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/normal_orientation.h>
#include <pcl_ext/core/timing.h>
#include <pcl_ext/surface/level_set_pde.h>

#include <pcl/common/point_tests.h>
// PCL's implementation compiled here (not loaded from libpcl_features: CMakeLists.txt says why).
#include <pcl/features/normal_3d_omp.h>
#include <pcl/features/impl/feature.hpp>
#include <pcl/features/impl/normal_3d.hpp>
#include <pcl/features/impl/normal_3d_omp.hpp>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <queue>
#include <tuple>
#include <vector>

namespace pcl_ext {

namespace {

using Clock = std::chrono::steady_clock;
using pcl_ext::numerics::secondsSince;

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

bool
usableNormal (const Eigen::Vector3f& n)
{
  return n.allFinite () && n.squaredNorm () > 1e-12f;
}

/** Minimum |grad f| (f a signed distance, |grad f| = 1 where exact) for the gradient to count. */
constexpr double kMinGradientNorm = 0.5;
/** A field sample must lie this many voxels inside the band (values beyond it are clamped). */
constexpr double kBandMarginVoxels = 1.5;
/// An edge of the propagation graph is "across" (a thin wall's other side) when its direction is
/// within 45 degrees of the normal line of either end (|cos| above this).
constexpr float kAcrossCos = 0.7071f;

/** Shared implementation: \a normals holds the input's normals (zero = estimate by PCA). */
bool
estimateAndOrient (const pcl::PointCloud<pcl::PointXYZ>& xyz_in, std::vector<Eigen::Vector3f> normals_in,
                   std::vector<float> curvature_in, pcl::PointCloud<pcl::PointNormal>& out,
                   const NormalOrientationOptions& opts, NormalOrientationResult& res, std::string* error)
{
  res = NormalOrientationResult ();
  res.input_points = xyz_in.size ();
  if (opts.k_neighbors < 3 || opts.k_neighbors > 256)
    return fail (error, "normal estimation: k must be in [3, 256]");
  if (opts.threads < 0)
    return fail (error, "normal estimation: threads must be >= 0");
  if (opts.field_resolution < 16 || opts.field_resolution > 1024)
    return fail (error, "normal orientation: field resolution must be in [16, 1024]");
  if (!(opts.refine_field_coverage >= 0.0 && opts.refine_field_coverage <= 1.0))
    return fail (error, "normal orientation: refine field coverage must be in [0, 1]");
  if (!(opts.min_agreement >= 0.0 && opts.min_agreement < 1.0))
    return fail (error, "normal orientation: min agreement must be in [0, 1)");
  if (xyz_in.empty ())
    return fail (error, "normal estimation: the input cloud is empty");

  const auto report = [&opts] (double fraction) {
    return !opts.progress || opts.progress (std::clamp (fraction, 0.0, 1.0), "normals");
  };
  const auto cancelled = [error] () { return fail (error, "normal estimation: cancelled by the progress callback"); };

  // Finite points only, in input order: neither FLANN nor the level set must see NaN.
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  cloud->reserve (xyz_in.size ());
  std::vector<Eigen::Vector3f> normal;
  std::vector<float> curvature;
  normal.reserve (xyz_in.size ());
  curvature.reserve (xyz_in.size ());
  for (std::size_t i = 0; i < xyz_in.size (); ++i)
  {
    if (!pcl::isXYZFinite (xyz_in[i]))
    {
      ++res.non_finite_points;
      continue;
    }
    cloud->push_back (xyz_in[i]);
    normal.push_back (normals_in.empty () ? Eigen::Vector3f::Zero () : normals_in[i]);
    curvature.push_back (curvature_in.empty () ? 0.0f : curvature_in[i]);
  }
  const std::size_t n = cloud->size ();
  if (n < 10)
    return fail (error, "normal estimation needs at least 10 finite points, the cloud has " + std::to_string (n));
  if (!report (0.0))
    return cancelled ();

  // 1. PCA normals where there are none.
  auto start = Clock::now ();
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>> (false);
  tree->setInputCloud (cloud);
  auto estimate = std::make_shared<pcl::Indices> ();
  for (std::size_t i = 0; i < n; ++i)
    if (!usableNormal (normal[i]))
      estimate->push_back (static_cast<pcl::index_t> (i));
  res.estimated = estimate->size ();
  std::vector<bool> valid (n, true);
  if (!estimate->empty ())
  {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne (static_cast<unsigned int> (opts.threads));
    ne.setInputCloud (cloud);
    if (estimate->size () != n)
      ne.setIndices (estimate);
    ne.setSearchMethod (tree);
    ne.setKSearch (opts.k_neighbors);
    pcl::PointCloud<pcl::Normal> pca;
    ne.compute (pca);
    if (pca.size () != estimate->size ())
      return fail (error, "normal estimation: pcl::NormalEstimationOMP returned " + std::to_string (pca.size ()) +
                            " normals for " + std::to_string (estimate->size ()) + " points");
    for (std::size_t e = 0; e < estimate->size (); ++e)
    {
      const std::size_t i = static_cast<std::size_t> ((*estimate)[e]);
      normal[i] = pca[e].getNormalVector3fMap ();
      curvature[i] = std::isfinite (pca[e].curvature) ? pca[e].curvature : 0.0f;
      if (!usableNormal (normal[i]))
      {
        valid[i] = false;
        ++res.invalid_pca;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (valid[i])
      normal[i].normalize ();
  res.estimation_seconds = secondsSince (start);
  if (!report (0.1))
    return cancelled ();

  // 2. The coarse signed field (negative inside); it needs no normals.
  start = Clock::now ();
  const auto run_field = [&] (pcl::LevelSetPDE<pcl::PointXYZ>& ls, int resolution, double from, double span,
                              pcl::PolygonMesh& mesh) {
    ls.setInputCloud (cloud);
    ls.setResolution (resolution);
    if (opts.field_levels > 0)
      ls.setLevels (opts.field_levels);
    ls.setUseNormals (false);
    ls.setOrientMissingNormals (false); // the field is what orients them
    if (opts.progress)
      ls.setProgressCallback ([&report, from, span] (double f, const std::string&) { return report (from + span * f); });
    ls.reconstruct (mesh);
    return !mesh.polygons.empty () && !ls.getImplicitField ().empty ();
  };
  pcl::LevelSetPDE<pcl::PointXYZ> lsp, fine;
  pcl::PolygonMesh coarse;
  const bool have_field = run_field (lsp, opts.field_resolution, 0.1, 0.4, coarse);
  if (lsp.getLastResult ().cancelled)
    return cancelled ();
  if (!have_field)
    res.field_error = lsp.getLastError ().empty () ? std::string ("no surface") : lsp.getLastError ();
  const pcl::LevelSetPDE<pcl::PointXYZ>* used = &lsp;
  res.field_resolution = have_field ? lsp.getUsedResolution () : 0;
  res.field_coverage = have_field ? lsp.getLastResult ().sample_coverage : 0.0;
  // 2b. A field whose surface leaves much of the data off it (refine_field_coverage: parts thinner
  // than its cells pinched off) orients the points on those parts by propagation alone, across
  // thin walls: run it again at the resolution the samples ask for (LevelSetPDE's automatic
  // choice) and keep that field when its surface passes by more of the points.
  if (have_field && res.field_coverage < opts.refine_field_coverage)
  {
    pcl::PolygonMesh mesh;
    const bool ok = run_field (fine, 0, 0.5, 0.4, mesh);
    if (fine.getLastResult ().cancelled)
      return cancelled ();
    res.refined_field_resolution = fine.getUsedResolution ();
    res.refined_field_coverage = ok ? fine.getLastResult ().sample_coverage : 0.0;
    if (ok && res.refined_field_coverage > res.field_coverage)
    {
      used = &fine;
      res.field_resolution = res.refined_field_resolution;
      res.field_coverage = res.refined_field_coverage;
      res.field_refined = true;
    }
  }
  res.field_seconds = secondsSince (start);
  const pcl_ext::numerics::ImplicitField field = used->getImplicitField ();

  // 3. The field's verdict per point.
  start = Clock::now ();
  const double h = have_field ? static_cast<double> (field.grid ()->voxelSize ()[0]) * field.frame ().scale : 0.0;
  const double band = have_field ? field.bandWidth () : 0.0;
  std::vector<Eigen::Vector3f> gradient (n, Eigen::Vector3f::Zero ());
  std::vector<bool> field_usable (n, false);
  for (std::size_t i = 0; have_field && i < n; ++i)
  {
    const Eigen::Vector3d p = (*cloud)[i].getVector3fMap ().cast<double> ();
    const double f0 = field.signedDistance (p);
    if (!(std::abs (f0) < band - kBandMarginVoxels * h))
      continue;
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a)
    {
      const Eigen::Vector3d step = h * Eigen::Vector3d::Unit (a);
      g[a] = (field.signedDistance (p + step) - field.signedDistance (p - step)) / (2.0 * h);
    }
    if (!g.allFinite () || g.norm () < kMinGradientNorm)
      continue;
    gradient[i] = g.normalized ().cast<float> ();
    field_usable[i] = true;
  }

  std::vector<bool> decided (n, false), flipped (n, false), dropped (n, false);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!valid[i])
    {
      if (field_usable[i])
      {
        normal[i] = gradient[i];
        curvature[i] = 0.0f;
        decided[i] = true;
        ++res.replaced_by_field;
        ++res.oriented_by_field;
      }
      else
      {
        dropped[i] = true;
        ++res.dropped;
      }
      continue;
    }
    if (!field_usable[i])
      continue;
    const float c = normal[i].dot (gradient[i]);
    if (std::abs (c) < opts.min_agreement)
      continue;
    decided[i] = true;
    ++res.oriented_by_field;
    if (c < 0.0f)
    {
      normal[i] = -normal[i];
      flipped[i] = true;
    }
  }
  if (!report (0.92))
    return cancelled ();

  // 4. Propagate from the decided points over the k-NN graph, most parallel neighbour first.
  std::vector<std::size_t> open;
  for (std::size_t i = 0; i < n; ++i)
    if (!decided[i] && !dropped[i])
      open.push_back (i);
  if (!open.empty ())
  {
    std::vector<std::vector<int>> adjacency (n); // kept for open points only, symmetric among them
    {
      pcl::Indices idx;
      std::vector<float> d2;
      for (const std::size_t i : open)
      {
        tree->nearestKSearch ((*cloud)[i], opts.k_neighbors + 1, idx, d2);
        for (const auto j : idx)
          if (static_cast<std::size_t> (j) != i && !dropped[j])
            adjacency[i].push_back (static_cast<int> (j));
      }
      for (const std::size_t i : open)
        for (const int j : adjacency[i])
          if (!decided[j])
            adjacency[j].push_back (static_cast<int> (i)); // open-to-open edges both ways
      for (const std::size_t i : open)
      {
        std::sort (adjacency[i].begin (), adjacency[i].end ());
        adjacency[i].erase (std::unique (adjacency[i].begin (), adjacency[i].end ()), adjacency[i].end ());
      }
    }
    // (weight, to, from): Prim's algorithm for a maximum spanning forest. The weight is
    // |n_to . n_from|, less 2 for an edge across: one whose direction lies within 45 degrees of
    // the normal line of its end point (the other side of a thin wall or plate, whose normal line
    // is as parallel as a neighbour's on the same side and whose orientation is the opposite).
    // Such edges are taken only when no edge along a sheet reaches the point.
    using Edge = std::tuple<float, int, int>;
    std::priority_queue<Edge> queue;
    const auto weight = [&] (int to, int from) {
      const Eigen::Vector3f d = (*cloud)[to].getVector3fMap () - (*cloud)[from].getVector3fMap ();
      const float len = d.norm ();
      const float w = std::abs (normal[to].dot (normal[from]));
      const bool across = len > 0.0f && (std::abs (normal[from].dot (d)) > kAcrossCos * len ||
                                         std::abs (normal[to].dot (d)) > kAcrossCos * len);
      return across ? w - 2.0f : w;
    };
    // Point i decided (reversed when \a reverse), counted, and its open neighbours queued.
    const auto decide = [&] (int i, bool reverse, std::size_t& count) {
      if (reverse)
      {
        normal[i] = -normal[i];
        flipped[i] = !flipped[i];
      }
      decided[i] = true;
      ++count;
      for (const int m : adjacency[i])
        if (!decided[m])
          queue.emplace (weight (m, i), m, i);
    };
    const auto grow = [&] () {
      while (!queue.empty ())
      {
        const auto [w, to, from] = queue.top ();
        queue.pop ();
        if (!decided[to])
          decide (to, normal[to].dot (normal[from]) < 0.0f, res.propagated);
      }
    };
    for (const std::size_t i : open)
      for (const int j : adjacency[i])
        if (decided[j])
          queue.emplace (weight (static_cast<int> (i), j), static_cast<int> (i), j);
    grow ();
    if (!have_field)
    {
      // No field: seed each part by its point farthest from the centroid whose normal agrees with
      // the direction away from it (|cos| >= min_agreement; none on a flat sheet), turned away.
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero ();
      for (const std::size_t i : open)
        centroid += (*cloud)[i].getVector3fMap ().cast<double> ();
      centroid /= static_cast<double> (open.size ());
      std::vector<std::pair<double, std::size_t>> by_distance;
      by_distance.reserve (open.size ());
      for (const std::size_t i : open)
        by_distance.emplace_back (((*cloud)[i].getVector3fMap ().cast<double> () - centroid).squaredNorm (), i);
      std::sort (by_distance.begin (), by_distance.end (), std::greater<> ());
      for (const auto& [d2, i] : by_distance)
      {
        if (decided[i])
          continue;
        const Eigen::Vector3f away = ((*cloud)[i].getVector3fMap ().cast<double> () - centroid).cast<float> ();
        const float c = normal[i].dot (away.normalized ());
        if (!(std::abs (c) >= opts.min_agreement))
          continue;
        decide (static_cast<int> (i), c < 0.0f, res.seeded);
        grow ();
      }
    }
    for (const std::size_t i : open)
      if (!decided[i])
        ++res.unresolved;
  }
  res.orientation_seconds = secondsSince (start);
  if (!have_field && res.seeded == 0)
    return fail (error, "normal orientation: the coarse level set failed (" + res.field_error +
                          ") and no normal points away from the centroid (a flat sheet has no side to choose)");

  out.clear ();
  out.reserve (n - res.dropped);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (dropped[i])
      continue;
    pcl::PointNormal q;
    q.getVector3fMap () = (*cloud)[i].getVector3fMap ();
    q.getNormalVector3fMap () = normal[i].normalized ();
    q.curvature = curvature[i];
    out.push_back (q);
    if (flipped[i])
      ++res.flipped;
  }
  out.width = static_cast<std::uint32_t> (out.size ());
  out.height = 1;
  out.is_dense = true;
  out.header = xyz_in.header;
  res.output_points = out.size ();
  if (out.size () < 10)
    return fail (error, "normal estimation: only " + std::to_string (out.size ()) + " points have a usable normal");
  if (!report (1.0))
    return cancelled ();
  return true;
}

} // namespace

numerics::Status
estimateOrientedNormals (const pcl::PointCloud<pcl::PointXYZ>& cloud, pcl::PointCloud<pcl::PointNormal>& out,
                         const NormalOrientationOptions& opts, NormalOrientationResult* result)
{
  NormalOrientationResult res;
  pcl::PointCloud<pcl::PointNormal> tmp;
  std::string error;
  const bool ok = estimateAndOrient (cloud, {}, {}, tmp, opts, res, &error);
  if (result)
    *result = res;
  out.clear ();
  if (ok)
    out = std::move (tmp);
  else
    out.header = cloud.header;
  return ok ? numerics::Status::success () : numerics::Status::failure (error);
}

numerics::Status
orientNormals (pcl::PointCloud<pcl::PointNormal>& cloud, const NormalOrientationOptions& opts,
               NormalOrientationResult* result)
{
  pcl::PointCloud<pcl::PointXYZ> xyz;
  xyz.header = cloud.header;
  xyz.resize (cloud.size ());
  std::vector<Eigen::Vector3f> normals (cloud.size ());
  std::vector<float> curvature (cloud.size ());
  for (std::size_t i = 0; i < cloud.size (); ++i)
  {
    xyz[i].getVector3fMap () = cloud[i].getVector3fMap ();
    const Eigen::Vector3f nv = cloud[i].getNormalVector3fMap ();
    normals[i] = usableNormal (nv) ? nv : Eigen::Vector3f::Zero ();
    curvature[i] = cloud[i].curvature;
  }
  NormalOrientationResult res;
  pcl::PointCloud<pcl::PointNormal> tmp;
  std::string error;
  const bool ok = estimateAndOrient (xyz, std::move (normals), std::move (curvature), tmp, opts, res, &error);
  if (result)
    *result = res;
  if (ok)
    cloud = std::move (tmp);
  return ok ? numerics::Status::success () : numerics::Status::failure (error);
}

NormalSource
chooseNormalSource (std::size_t finite_points, std::size_t valid_normals, bool reorient)
{
  if (valid_normals == 0)
    return NormalSource::estimate;
  if (reorient || valid_normals < finite_points)
    return NormalSource::orient;
  return NormalSource::input;
}

void
countNormals (const pcl::PointCloud<pcl::PointNormal>& cloud, std::size_t& finite_points, std::size_t& valid_normals)
{
  finite_points = valid_normals = 0;
  for (const auto& p : cloud)
  {
    if (!pcl::isFinite (p))
      continue;
    ++finite_points;
    valid_normals += usableNormal (p.getNormalVector3fMap ()) ? 1 : 0;
  }
}

} // namespace pcl_ext
