// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/grid/vertex_projection.h>

#include <pcl_ext/core/parallel.h>

#include <tbb/enumerable_thread_specific.h>

#include <atomic>
#include <cmath>

namespace pcl_ext {
namespace numerics {

void
projectVertices (std::vector<Eigen::Vector3d>& v, int iterations, double limit, ProjectionOvershoot overshoot,
                 const ProjectionStep& step)
{
  const long n = static_cast<long> (v.size ());
  const std::vector<Eigen::Vector3d> start = v;
  std::vector<char> active (v.size (), 1);
  std::vector<Eigen::Vector3d> steps (v.size (), Eigen::Vector3d::Zero ());
  for (int it = 0; it < iterations; ++it)
  {
    step (v, active, steps);
    detail::parallelFor (n, [&] (long i) {
      if (!active[i])
        return;
      v[i] += steps[i];
      if (overshoot != ProjectionOvershoot::clamp_and_stop)
        return;
      const Eigen::Vector3d d = v[i] - start[i];
      const double dn = d.norm ();
      if (dn > limit)
      {
        v[i] = start[i] + d * (limit / dn);
        active[i] = 0;
      }
    });
  }
  if (overshoot == ProjectionOvershoot::restore_at_end)
    detail::parallelFor (n, [&] (long i) {
      if (!((v[i] - start[i]).norm () <= limit))
        v[i] = start[i];
    });
}

std::size_t
projectOntoSamples (std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3d>& reference,
                    const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                    const NeighborSearch& search, const SampleProjectionParameters& params)
{
  if (v.empty () || points.empty () || reference.size () != v.size () || normals.size () != points.size () ||
      params.iterations <= 0 || !(params.limit > 0.0))
    return 0;
  const int k = std::max (1, std::min<int> (params.neighbors, static_cast<int> (points.size ())));
  struct Scratch
  {
    std::vector<int> idx;
    std::vector<double> sqd;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::atomic<std::size_t> moved {0};
  const double support2 = params.support * params.support;
  detail::parallelFor (static_cast<long> (v.size ()), [&] (long i) {
    Scratch& s = scratch.local ();
    const Eigen::Vector3d start = v[i];
    Eigen::Vector3d x = start;
    bool any = false;
    for (int it = 0; it < params.iterations; ++it)
    {
      search.knn (x, k, s.idx, s.sqd);
      if (s.idx.size () < 4 || !(s.sqd.front () <= support2))
        break;
      const double h2 = params.width * params.width * s.sqd.back ();
      if (!(h2 > 0.0))
        break;
      // Weighted sums in coordinates centred on x (conditioning).
      double w_sum = 0.0, pp = 0.0, pn = 0.0;
      Eigen::Vector3d p_sum = Eigen::Vector3d::Zero (), n_sum = Eigen::Vector3d::Zero ();
      for (std::size_t j = 0; j < s.idx.size (); ++j)
      {
        const double t = 1.0 - s.sqd[j] / h2;
        if (t <= 0.0)
          continue;
        const double w = t * t * t * t;
        Eigen::Vector3d n = normals[s.idx[j]];
        if (n.dot (reference[i]) < 0.0)
          n = -n;
        const Eigen::Vector3d q = points[s.idx[j]] - x;
        w_sum += w;
        p_sum += w * q;
        n_sum += w * n;
        pp += w * q.squaredNorm ();
        pn += w * q.dot (n);
      }
      if (!(w_sum > 0.0))
        break;
      const Eigen::Vector3d pm = p_sum / w_sum, nm = n_sum / w_sum;
      const double den = pp / w_sum - pm.squaredNorm ();
      // Algebraic sphere s(y) = u0 + u . y + u4 |y|^2 (y = point - x), normals matched in the
      // least-squares sense (Guennebaud and Gross 2007, section 3.2).
      const double u4 = den > 1e-30 ? 0.5 * (pn / w_sum - pm.dot (nm)) / den : 0.0;
      const Eigen::Vector3d u = nm - 2.0 * u4 * pm;
      const double u0 = -u.dot (pm) - u4 * pp / w_sum;
      // x is y = 0: the nearest point of the sphere (or plane) to it.
      Eigen::Vector3d step;
      const double un = u.norm ();
      if (std::abs (u4) * std::sqrt (h2) < 1e-6 * un)
      {
        if (!(un > 1e-12))
          break;
        step = -(u0 / (un * un)) * u;
      }
      else
      {
        const Eigen::Vector3d c = -u / (2.0 * u4);
        const double r2 = c.squaredNorm () - u0 / u4;
        const double cn = c.norm ();
        if (!(r2 > 0.0) || !(cn > 1e-12))
          break;
        // y = 0 moves along the ray from the centre: c + r (0 - c) / |c|.
        step = c - std::sqrt (r2) * (c / cn);
      }
      if (!step.allFinite ())
        break;
      x += step;
      any = true;
      const Eigen::Vector3d d = x - start;
      const double dn = d.norm ();
      if (dn > params.limit)
      {
        x = start + d * (params.limit / dn);
        break;
      }
    }
    if (any && x.allFinite ())
    {
      v[i] = x;
      moved.fetch_add (1, std::memory_order_relaxed);
    }
  });
  return moved.load ();
}

} // namespace numerics
} // namespace pcl_ext
