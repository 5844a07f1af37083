// SPDX-License-Identifier: BSD-3-Clause
// numerics::PointIndex (the methods' kd-tree) against brute force: the k nearest in order, every
// point of a radius, duplicates, k above the size, an empty set and coordinates far from the origin.
#include <pcl_ext/geometry/point_index.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace {

using pcl_ext::numerics::PointIndex;

std::vector<Eigen::Vector3d> randomPoints (int n, std::uint32_t seed, const Eigen::Vector3d& offset, double scale)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (-1.0, 1.0);
  std::vector<Eigen::Vector3d> p (n);
  for (auto& x : p)
    x = offset + scale * Eigen::Vector3d (u (rng), u (rng), u (rng));
  return p;
}

std::vector<std::pair<double, int>> bruteSorted (const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& q)
{
  std::vector<std::pair<double, int>> d (p.size ());
  for (std::size_t i = 0; i < p.size (); ++i)
    d[i] = {(p[i] - q).squaredNorm (), static_cast<int> (i)};
  std::sort (d.begin (), d.end ());
  return d;
}

void checkQueries (const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& centre, double scale)
{
  const PointIndex index (p);
  const auto queries = randomPoints (200, 7, centre, 1.2 * scale);
  std::vector<int> idx;
  std::vector<double> d2;
  for (const auto& q : queries)
  {
    const auto ref = bruteSorted (p, q);
    for (int k : {1, 6, 12})
    {
      index.knn (q, k, idx, d2);
      ASSERT_EQ (idx.size (), static_cast<std::size_t> (k));
      ASSERT_EQ (d2.size (), idx.size ());
      for (int j = 0; j < k; ++j)
      {
        // Nearest first, the same distances as brute force (ties may swap indices).
        EXPECT_DOUBLE_EQ (d2[j], ref[j].first);
        EXPECT_DOUBLE_EQ ((p[idx[j]] - q).squaredNorm (), d2[j]);
      }
    }
    const double r = 0.15 * scale;
    index.radius (q, r, idx, d2);
    std::vector<int> got (idx), want;
    for (const auto& e : ref)
      if (e.first < r * r)
        want.push_back (e.second);
    std::sort (got.begin (), got.end ());
    std::sort (want.begin (), want.end ());
    EXPECT_EQ (got, want);
    for (std::size_t j = 0; j < idx.size (); ++j)
      EXPECT_DOUBLE_EQ (d2[j], (p[idx[j]] - q).squaredNorm ());
  }
}

TEST (PointIndex, NearestAndRadiusMatchBruteForce)
{
  checkQueries (randomPoints (3000, 1, Eigen::Vector3d::Zero (), 1.0), Eigen::Vector3d::Zero (), 1.0);
}

TEST (PointIndex, DoublePrecisionFarFromTheOrigin)
{
  // A LiDAR tile in metres 600 km east: float world coordinates would keep about 6 cm.
  const Eigen::Vector3d far (596000.0, 5400000.0, 300.0);
  checkQueries (randomPoints (3000, 2, far, 50.0), far, 50.0);
}

TEST (PointIndex, DuplicatesSmallSetsAndEmpty)
{
  std::vector<Eigen::Vector3d> p (5, Eigen::Vector3d (1.0, 2.0, 3.0));
  p.push_back (Eigen::Vector3d (2.0, 2.0, 3.0));
  const PointIndex index (p);
  std::vector<int> idx;
  std::vector<double> d2;
  index.knn (Eigen::Vector3d (1.0, 2.0, 3.0), 10, idx, d2); // k above the size: all of them
  ASSERT_EQ (idx.size (), p.size ());
  EXPECT_EQ (idx.back (), 5);
  EXPECT_DOUBLE_EQ (d2.back (), 1.0);
  for (int j = 0; j < 5; ++j)
    EXPECT_EQ (d2[j], 0.0);
  index.radius (Eigen::Vector3d (1.0, 2.0, 3.0), 0.5, idx, d2);
  EXPECT_EQ (idx.size (), 5u);
  index.knn (Eigen::Vector3d::Zero (), 0, idx, d2);
  EXPECT_TRUE (idx.empty ());

  const std::vector<Eigen::Vector3d> none;
  const PointIndex empty (none);
  empty.knn (Eigen::Vector3d::Zero (), 3, idx, d2);
  EXPECT_TRUE (idx.empty () && d2.empty ());
  empty.radius (Eigen::Vector3d::Zero (), 1.0, idx, d2);
  EXPECT_TRUE (idx.empty () && d2.empty ());
}

} // namespace
