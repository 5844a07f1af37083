// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/grid/vertex_projection.h>

#include <pcl_ext/core/parallel.h>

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

} // namespace numerics
} // namespace pcl_ext
