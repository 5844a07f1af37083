// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/winding_number.h>

#include "geometry/median_split_tree.h"

#include <pcl_ext/core/parallel.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pcl_ext {
namespace numerics {

namespace {
constexpr double kFourPi = 4.0 * 3.14159265358979323846;
constexpr int kLeafSize = 8;
} // namespace

std::vector<double>
WindingNumber::pointAreas (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search, int k)
{
  std::vector<double> areas (points.size (), 0.0);
  detail::parallelChunks (static_cast<long> (points.size ()), 512, [&] (long b, long e) {
    std::vector<int> idx;
    std::vector<double> sqd;
    for (long i = b; i < e; ++i)
    {
      search.knn (points[i], k + 1, idx, sqd); // the point itself comes first
      const double r2 = sqd.empty () ? 0.0 : sqd.back ();
      areas[i] = 3.14159265358979323846 * r2 / std::max (1, static_cast<int> (sqd.size ()) - 1);
    }
  });
  return areas;
}

void
WindingNumber::build (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                      const std::vector<double>& areas, double beta)
{
  nodes_.clear ();
  beta2_ = beta * beta;
  const std::size_t n = points.size ();
  if (n == 0 || normals.size () != n || areas.size () != n)
    return;
  points_ = points;
  weighted_.resize (n);
  smoothing_.resize (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    weighted_[i] = areas[i] * normals[i];
    smoothing_[i] = areas[i] / 3.14159265358979323846;
  }
  order_.resize (n);
  std::iota (order_.begin (), order_.end (), 0);
  nodes_.reserve (2 * n / kLeafSize + 2);
  detail::buildMedianSplitTree (
      nodes_, order_, 0, static_cast<int> (n), kLeafSize,
      [&] (int i) -> const Eigen::Vector3d& { return points_[i]; },
      [&] (Node& node, int first, int count) {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero (), dipole = Eigen::Vector3d::Zero ();
        Eigen::Vector3d lo = points_[order_[first]], hi = lo;
        double area = 0.0;
        for (int i = first; i < first + count; ++i)
        {
          const Eigen::Vector3d& p = points_[order_[i]];
          lo = lo.cwiseMin (p);
          hi = hi.cwiseMax (p);
          const double a = weighted_[order_[i]].norm ();
          centre += a * p;
          area += a;
          dipole += weighted_[order_[i]];
        }
        centre = area > 0.0 ? Eigen::Vector3d (centre / area) : Eigen::Vector3d (0.5 * (lo + hi));
        double radius = 0.0;
        for (int i = first; i < first + count; ++i)
          radius = std::max (radius, (points_[order_[i]] - centre).norm ());
        node.centre = centre;
        node.dipole = dipole;
        node.radius = radius;
      });
  // Tree order, so that a leaf's samples are contiguous.
  std::vector<Eigen::Vector3d> p (n), w (n);
  std::vector<double> s (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    p[i] = points_[order_[i]];
    w[i] = weighted_[order_[i]];
    s[i] = smoothing_[order_[i]];
  }
  points_.swap (p);
  weighted_.swap (w);
  smoothing_.swap (s);
}

double
WindingNumber::evaluate (const Eigen::Vector3d& q) const
{
  if (nodes_.empty ())
    return 0.0;
  double w = 0.0;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0)
  {
    const Node& node = nodes_[stack[--top]];
    const Eigen::Vector3d d = node.centre - q;
    const double r2 = d.squaredNorm ();
    if (r2 > beta2_ * node.radius * node.radius)
    {
      w += node.dipole.dot (d) / (r2 * std::sqrt (r2));
      continue;
    }
    if (node.count > 0)
    {
      for (int i = node.first; i < node.first + node.count; ++i)
      {
        const Eigen::Vector3d di = points_[i] - q;
        const double s2 = di.squaredNorm () + smoothing_[i];
        w += weighted_[i].dot (di) / (s2 * std::sqrt (s2));
      }
      continue;
    }
    if (top + 2 > 128)
      continue; // unreachable for balanced trees of < 2^60 samples
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
  return w / kFourPi;
}

} // namespace numerics
} // namespace pcl_ext
