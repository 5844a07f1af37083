// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/sample_coverage.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/geometry/point_index.h>

#include <algorithm>

namespace pcl_ext {
namespace numerics {

double
sampleCoverage (const std::vector<Eigen::Vector3d>& samples, const std::vector<Eigen::Vector3d>& vertices, double distance)
{
  if (vertices.empty () || samples.empty ())
    return 0.0;
  const PointIndex tree (vertices);
  const PointIndex near_samples (samples);
  const double d2 = distance * distance;
  const int k = static_cast<int> (std::min<std::size_t> (kCoverageNeighbours, samples.size ()));
  // A share: every stride-th sample, at most kCoverageQueries of them (10^6 samples: 10^5 queries).
  const long stride = std::max<long> (1, static_cast<long> (samples.size ()) / kCoverageQueries);
  const long queries = (static_cast<long> (samples.size ()) + stride - 1) / stride;
  return detail::parallelSum<double> (queries, 1024, [&] (long b, long e) {
           std::vector<int> idx;
           std::vector<double> dist;
           double near = 0.0;
           for (long q = b; q < e; ++q)
           {
             const long i = q * stride;
             near_samples.knn (samples[static_cast<std::size_t> (i)], k, idx, dist);
             Eigen::Vector3d centroid = Eigen::Vector3d::Zero ();
             for (int j : idx)
               centroid += samples[static_cast<std::size_t> (j)];
             if (!idx.empty ())
               centroid /= static_cast<double> (idx.size ());
             else
               centroid = samples[static_cast<std::size_t> (i)];
             tree.knn (centroid, 1, idx, dist);
             near += dist.size () == 1 && dist[0] <= d2;
           }
           return near;
         }) /
         static_cast<double> (queries);
}

} // namespace numerics
} // namespace pcl_ext
