// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/mesh_metrics.h>

#include <pcl_ext/core/parallel.h>

#include <pcl_ext/geometry/mesh_sampling.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_ext {
namespace numerics {

// ---------------------------------------------------------------------------------------------
Status
sampleSurface (const IndexedMesh& mesh, std::size_t count, std::uint32_t seed, SurfaceSamples& out)
{
  SamplingOptions options;
  options.num_points = count;
  options.seed = seed;
  SampledCloud cloud;
  const Status s = sampleMesh (mesh, options, cloud);
  if (!s.ok)
    return s;
  out.points.resize (cloud.points.size ());
  out.normals.resize (cloud.points.size ());
  for (std::size_t i = 0; i < cloud.points.size (); ++i)
  {
    out.points[i] = cloud.points[i].cast<double> ();
    out.normals[i] = cloud.normals[i].cast<double> ();
  }
  return Status::success ();
}

// ---------------------------------------------------------------------------------------------
GroundTruth::GroundTruth (IndexedMesh mesh, const MetricParameters& params)
  : mesh_ (std::move (mesh)), params_ (params), diagonal_ (boundingBoxDiagonal (mesh_)),
    distance_ (mesh_)
{
  if (!(diagonal_ > 0.0))
    error_ = "ground truth has no extent";
  else
  {
    const Status s = sampleSurface (mesh_, params_.samples, params_.seed, samples_);
    if (!s.ok)
      error_ = "ground truth: " + s.message;
  }
}

namespace {

/** Distances (and normal agreement) from \a samples to the surface behind \a target. */
void
directedDistances (const SurfaceSamples& samples, const TriangleDistance& target,
                   std::vector<double>& distance, std::vector<double>& normal_dot)
{
  const long n = static_cast<long> (samples.points.size ());
  distance.resize (n);
  normal_dot.resize (n);
  detail::parallelFor (n, [&] (long i) {
    const TriangleDistance::Hit hit = target.closest (samples.points[i]);
    distance[i] = hit.distance;
    normal_dot[i] = std::abs (samples.normals[i].dot (target.normal (hit.triangle)));
  }, 256);
}

} // namespace

MeshMetrics
GroundTruth::compare (const IndexedMesh& reconstruction) const
{
  MeshMetrics m;
  if (!ok ())
  {
    m.error = error_;
    return m;
  }
  for (const auto& t : reconstruction.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= static_cast<int> (reconstruction.vertices.size ()))
      {
        m.error = "reconstruction has a vertex index out of range";
        return m;
      }
  const IndexedMesh welded = weldVertices (reconstruction, params_.weld_tolerance * diagonal_, &m.welded_vertices);
  m.topology = numerics::analyzeMesh (welded);
  m.topology_as_returned = numerics::analyzeMesh (reconstruction);
  if (welded.triangles.empty ())
  {
    m.error = "empty reconstruction";
    return m;
  }
  SurfaceSamples rec_samples;
  const Status sampled = sampleSurface (welded, params_.samples, params_.seed + 1u, rec_samples);
  if (!sampled.ok)
  {
    m.error = "reconstruction: " + sampled.message;
    return m;
  }
  const TriangleDistance rec_distance (welded);

  std::vector<double> d_rec, n_rec, d_gt, n_gt;
  directedDistances (rec_samples, distance_, d_rec, n_rec); // precision side
  directedDistances (samples_, rec_distance, d_gt, n_gt);   // recall side

  const double inv = 1.0 / diagonal_;
  auto mean = [] (const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v)
      s += x;
    return v.empty () ? 0.0 : s / static_cast<double> (v.size ());
  };
  auto fraction = [] (const std::vector<double>& v, double limit, bool within) {
    std::size_t c = 0;
    for (double x : v)
      c += within ? (x <= limit) : (x > limit);
    return v.empty () ? 0.0 : static_cast<double> (c) / static_cast<double> (v.size ());
  };
  m.accuracy = mean (d_rec) * inv;
  m.completeness = mean (d_gt) * inv;
  m.chamfer_l1 = 0.5 * (m.accuracy + m.completeness);
  m.hausdorff = std::max (*std::max_element (d_rec.begin (), d_rec.end ()),
                          *std::max_element (d_gt.begin (), d_gt.end ())) * inv;
  m.normal_consistency = 0.5 * (mean (n_rec) + mean (n_gt));
  for (double tau : params_.f_thresholds)
  {
    const double p = fraction (d_rec, tau * diagonal_, true);
    const double r = fraction (d_gt, tau * diagonal_, true);
    m.f_thresholds.push_back (tau);
    m.precision.push_back (p);
    m.recall.push_back (r);
    m.fscore.push_back (p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0);
  }
  m.spurious_area = fraction (d_rec, params_.area_threshold * diagonal_, false);
  m.missing_area = fraction (d_gt, params_.area_threshold * diagonal_, false);
  m.valid = true;
  return m;
}

} // namespace numerics
} // namespace pcl_ext
