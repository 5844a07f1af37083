// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/point_statistics.h>

#include <pcl_ext/core/parallel.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>

namespace pcl_ext {
namespace numerics {

Eigen::Vector3d
pcaNormal (const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& idx)
{
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (int j : idx)
    mean += pts[j];
  mean /= static_cast<double> (idx.size ());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (int j : idx)
  {
    const Eigen::Vector3d d = pts[j] - mean;
    cov += d * d.transpose ();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect (cov);
  return es.eigenvectors ().col (0).normalized ();
}

double
nearestSpacing (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search, int stride)
{
  stride = std::max (1, stride);
  const long count = (static_cast<long> (points.size ()) + stride - 1) / stride;
  if (points.size () < 2)
    return 0.0;
  const double sum = detail::parallelSum<double> (count, 256, [&] (long b, long e) {
    std::vector<int> idx;
    std::vector<double> sqd;
    double acc = 0.0;
    for (long i = b; i < e; ++i)
    {
      search.knn (points[i * stride], 2, idx, sqd);
      if (sqd.size () == 2)
        acc += std::sqrt (sqd[1]);
    }
    return acc;
  });
  return sum / static_cast<double> (count);
}

NoiseEstimate
estimateNoise (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search, int k, int samples,
               const std::vector<Eigen::Vector3d>* normals)
{
  if (normals && normals->size () != points.size ())
    normals = nullptr;
  const double same_sheet = std::cos (kSameSheetDegrees * M_PI / 180.0);
  NoiseEstimate est;
  const long n = static_cast<long> (points.size ());
  if (n < k || k < 4)
    return est;
  const long stride = std::max<long> (1, n / std::max (1, samples));
  const long m = (n + stride - 1) / stride;
  std::vector<double> spacing (m, 0.0), sigma (m, 0.0);
  detail::parallelFor (m, [&] (long s) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> sqd;
    const long i = s * stride;
    search.knn (points[i], k, idx, sqd);
    if (idx.size () < 4)
      return;
    double d = 0.0;
    for (std::size_t a = 0; a < idx.size (); ++a)
      d += std::sqrt (sqd[a]);
    spacing[s] = d / static_cast<double> (idx.size () - 1);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
    int used = 0;
    for (int j : idx)
      if (!normals || (*normals)[j].dot ((*normals)[i]) >= same_sheet)
      {
        mean += points[j];
        ++used;
      }
    if (used < 4)
      return; // too few on the point's side to measure: sigma 0 there
    mean /= static_cast<double> (used);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
    for (int j : idx)
      if (!normals || (*normals)[j].dot ((*normals)[i]) >= same_sheet)
        cov += (points[j] - mean) * (points[j] - mean).transpose ();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect (cov / static_cast<double> (used));
    sigma[s] = std::sqrt (std::max (0.0, es.eigenvalues ()[0]));
  }, 64);
  std::nth_element (spacing.begin (), spacing.begin () + m / 2, spacing.end ());
  std::nth_element (sigma.begin (), sigma.begin () + m / 2, sigma.end ());
  est.spacing = spacing[m / 2];
  est.sigma = sigma[m / 2];
  return est;
}

double
orientationDisagreement (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const NeighborSearch& search)
{
  const long stride = std::max<long> (1, static_cast<long> (points.size ()) / 4096);
  const long samples = static_cast<long> (points.size ()) / stride;
  std::vector<std::array<long, 2>> counts (samples);
  detail::parallelFor (samples, [&] (long s) {
    std::vector<int> idx;
    std::vector<double> sqd;
    const std::size_t i = static_cast<std::size_t> (s * stride);
    search.knn (points[i], 9, idx, sqd);
    long parallel = 0, opposite = 0;
    for (int j : idx)
    {
      if (static_cast<std::size_t> (j) == i)
        continue;
      const double c = normals[i].dot (normals[j]);
      if (std::abs (c) > 0.7)
      {
        ++parallel;
        opposite += c < 0.0;
      }
    }
    counts[s] = {parallel, opposite};
  }, 64);
  long parallel = 0, opposite = 0;
  for (const auto& c : counts)
  {
    parallel += c[0];
    opposite += c[1];
  }
  return parallel > 0 ? static_cast<double> (opposite) / static_cast<double> (parallel) : 0.0;
}

} // namespace numerics
} // namespace pcl_ext
