// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/core/types.h>

namespace pcl_ext {
namespace numerics {

Frame
Frame::fromBoundingBox (const std::vector<Eigen::Vector3d>& points)
{
  Frame f;
  if (points.empty ())
    return f;
  Eigen::Vector3d lo = points.front (), hi = points.front ();
  for (const auto& p : points)
  {
    lo = lo.cwiseMin (p);
    hi = hi.cwiseMax (p);
  }
  f.center = 0.5 * (lo + hi);
  const double side = (hi - lo).maxCoeff ();
  f.scale = side > 0.0 ? side : 1.0;
  return f;
}

} // namespace numerics
} // namespace pcl_ext
