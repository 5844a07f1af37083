// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/input_preparation.h>

#include "geometry/union_find.h"

#include <pcl_ext/geometry/point_index.h>

#include <pcl/search/kdtree.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <tuple>
#include <array>
#include <atomic>
#include <cmath>
#include <sstream>

namespace pcl_ext {

namespace detail {

void
dropFlagged (const std::vector<char>& flags, std::vector<Eigen::Vector3d>& world, std::vector<int>& original,
             std::vector<int>& compact)
{
  // Cleared first, then set for the kept points: an index listed twice (indices {0, ..., 9, 0})
  // must not have its kept entry's slot cleared by the dropped one.
  for (const int i : original)
    compact[i] = -1;
  std::size_t kept = 0;
  for (std::size_t j = 0; j < world.size (); ++j)
  {
    if (flags[j])
      continue;
    const int i = original[j];
    compact[i] = static_cast<int> (kept);
    original[kept] = i;
    world[kept++] = world[j];
  }
  world.resize (kept);
  original.resize (kept);
}

void
spatialOrder (PreparedInput& in)
{
  const std::size_t n = in.points.size ();
  if (n < 2)
    return;
  // 21 bits a coordinate: the unit frame's box (a bit beyond [-0.5, 0.5]) on a 2^21 lattice.
  auto spread = [] (std::uint64_t v) {
    v &= 0x1fffffu;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  Eigen::Vector3d lo = in.points.front (), hi = lo;
  for (const Eigen::Vector3d& p : in.points)
  {
    lo = lo.cwiseMin (p);
    hi = hi.cwiseMax (p);
  }
  const double scale = 2097151.0 / std::max ((hi - lo).maxCoeff (), 1e-300);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3d q = (in.points[i] - lo) * scale;
    key[i] = {spread (static_cast<std::uint64_t> (q[0])) | spread (static_cast<std::uint64_t> (q[1])) << 1 |
                  spread (static_cast<std::uint64_t> (q[2])) << 2,
              static_cast<std::uint32_t> (i)};
  }
  std::sort (key.begin (), key.end ());
  std::vector<Eigen::Vector3d> points (n), normals (in.normals.empty () ? 0 : n);
  std::vector<int> original (n);
  for (std::size_t j = 0; j < n; ++j)
  {
    const std::size_t i = key[j].second;
    points[j] = in.points[i];
    if (!normals.empty ())
      normals[j] = in.normals[i];
    original[j] = in.original[i];
    in.compact[in.original[i]] = static_cast<int> (j);
  }
  in.points.swap (points);
  in.normals.swap (normals);
  in.original.swap (original);
}

std::size_t
dropDuplicates (std::vector<Eigen::Vector3d>& world, std::vector<int>& original, std::vector<int>& compact)
{
  const std::size_t n = world.size ();
  std::vector<std::size_t> order (n);
  for (std::size_t i = 0; i < n; ++i)
    order[i] = i;
  const auto less = [&world] (std::size_t a, std::size_t b) {
    const Eigen::Vector3d &p = world[a], &q = world[b];
    if (p.x () != q.x ()) return p.x () < q.x ();
    if (p.y () != q.y ()) return p.y () < q.y ();
    if (p.z () != q.z ()) return p.z () < q.z ();
    return a < b; // the first in input order leads its run of equals
  };
  std::sort (order.begin (), order.end (), less);
  std::vector<char> repeated (n, 0);
  std::size_t count = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (world[order[k]] == world[order[k - 1]])
      repeated[order[k]] = 1, ++count;
  if (count > 0)
    dropFlagged (repeated, world, original, compact);
  return count;
}

numerics::Status
checkGeometry (const PreparedInput& in, std::size_t min_points)
{
  const std::vector<Eigen::Vector3d>& points = in.points;
  if (points.size () == 1 && in.duplicates > 0)
    return numerics::Status::failure ("all points coincide (" + std::to_string (in.duplicates + 1) +
                                      " copies of one position)");
  if (points.size () < min_points)
    return numerics::Status::failure ("the input has " + std::to_string (points.size ()) + " distinct finite points" +
                                      (in.duplicates > 0 ? " (and " + std::to_string (in.duplicates) + " repeats)" : "") +
                                      "; at least " + std::to_string (min_points) + " are needed");
  // Frame::fromBoundingBox sets scale 1 for a single position: that case is "coincide" below.
  const double reach = in.frame.center.cwiseAbs ().maxCoeff () + in.frame.scale;
  if (reach > kMaxWorldCoordinate)
  {
    std::ostringstream o;
    o << "the input's coordinates reach " << reach << ", beyond what PCL's float search handles ("
      << kMaxWorldCoordinate << "); scale the cloud down";
    return numerics::Status::failure (o.str ());
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (const auto& p : points)
    mean += p;
  mean /= static_cast<double> (points.size ());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (const auto& p : points)
    cov += (p - mean) * (p - mean).transpose ();
  cov /= static_cast<double> (points.size ());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es (cov);
  const Eigen::Vector3d ev = es.eigenvalues (); // ascending
  if (!(ev[2] > 1e-18))
    return numerics::Status::failure ("all input points coincide");
  if (in.frame.scale < kMinWorldExtent)
  {
    std::ostringstream o;
    o << "the input's extent " << in.frame.scale << " is below what PCL's float search resolves ("
      << kMinWorldExtent << "); scale the cloud up";
    return numerics::Status::failure (o.str ());
  }
  if (ev[1] < 1e-12 * ev[2])
    return numerics::Status::failure ("the input points are collinear: they enclose no volume");
  if (ev[0] < 1e-12 * ev[2])
    return numerics::Status::failure ("the input points are coplanar: they enclose no volume");
  return numerics::Status::success ();
}

namespace {

/// \a points relative to their mean, in float: the cluster rule's grid (float keeps the precision
/// near the mean, not near the world origin). The neighbourhoods are queried on the double points
/// (numerics::PointIndex).
pcl::PointCloud<pcl::PointXYZ>::Ptr
centredCloud (const std::vector<Eigen::Vector3d>& points)
{
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (const auto& p : points)
    mean += p;
  mean /= static_cast<double> (points.size ());
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  cloud->resize (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    const Eigen::Vector3d q = points[i] - mean;
    (*cloud)[i] = pcl::PointXYZ (static_cast<float> (q.x ()), static_cast<float> (q.y ()), static_cast<float> (q.z ()));
  }
  return cloud;
}

} // namespace

std::size_t
findOutliers (const std::vector<Eigen::Vector3d>& points, std::vector<char>& flags)
{
  const std::size_t n = points.size ();
  flags.assign (n, 0);
  if (n < 50)
    return 0;
  const numerics::PointIndex tree (points);
  const auto cloud = centredCloud (points);

  // Distance to the k-th neighbour (the query point itself comes first).
  std::vector<float> kth (n, 0.0f);
  tbb::parallel_for (tbb::blocked_range<std::size_t> (0, n, 1024), [&] (const tbb::blocked_range<std::size_t>& r) {
    std::vector<int> idx;
    std::vector<double> d2;
    for (std::size_t i = r.begin (); i < r.end (); ++i)
    {
      tree.knn (points[i], kOutlierK + 1, idx, d2);
      kth[i] = d2.empty () ? 0.0f : static_cast<float> (std::sqrt (d2.back ()));
    }
  });
  std::vector<float> sorted (kth);
  std::nth_element (sorted.begin (), sorted.begin () + static_cast<std::ptrdiff_t> (n / 2), sorted.end ());
  const double link = kOutlierLinkFactor * sorted[n / 2];
  if (!(link > 0.0))
    return 0; // more than half the points coincide: nothing to say about outliers

  // Clusters: the connected parts of the link graph, by union-find on a grid of cells of side
  // link / sqrt 3: the points of one cell are all linked, and two cells at most two apart per
  // axis are linked when any pair of their points is (searched until the first pair, skipped once
  // the two are one set). A radius search per point cost 9.8 s on 10^6 samples.
  numerics::detail::UnionFind sets (n);
  {
    const float reach = static_cast<float> (link);
    const float reach2 = reach * reach;
    const double side = link / std::sqrt (3.0) * (1.0 - 1e-6);
    using Key = std::array<long long, 3>;
    struct KeyHash
    {
      std::size_t operator() (const Key& k) const
      {
        std::uint64_t h = 1469598103934665603ull;
        for (const long long v : k)
          h = (h ^ static_cast<std::uint64_t> (v)) * 1099511628211ull;
        return static_cast<std::size_t> (h);
      }
    };
    std::vector<std::pair<Key, int>> keyed (n);
    for (std::size_t i = 0; i < n; ++i)
    {
      const pcl::PointXYZ& q = (*cloud)[i];
      keyed[i] = {{static_cast<long long> (std::floor (q.x / side)), static_cast<long long> (std::floor (q.y / side)),
                   static_cast<long long> (std::floor (q.z / side))},
                  static_cast<int> (i)};
    }
    std::sort (keyed.begin (), keyed.end ());
    std::vector<std::size_t> starts; // cell c: keyed[starts[c] .. starts[c + 1])
    std::unordered_map<Key, int, KeyHash> cell_of;
    for (std::size_t i = 0; i < n; ++i)
      if (i == 0 || keyed[i].first != keyed[i - 1].first)
      {
        cell_of.emplace (keyed[i].first, static_cast<int> (starts.size ()));
        starts.push_back (i);
      }
    starts.push_back (n);
    const std::size_t cells = starts.size () - 1;
    for (std::size_t c = 0; c < cells; ++c)
      for (std::size_t m = starts[c] + 1; m < starts[c + 1]; ++m)
        sets.unite (keyed[m].second, keyed[starts[c]].second);
    const auto linkedCells = [&] (std::size_t a, std::size_t b) {
      for (std::size_t u = starts[a]; u < starts[a + 1]; ++u)
      {
        const pcl::PointXYZ& p = (*cloud)[static_cast<std::size_t> (keyed[u].second)];
        for (std::size_t v = starts[b]; v < starts[b + 1]; ++v)
        {
          const pcl::PointXYZ& q = (*cloud)[static_cast<std::size_t> (keyed[v].second)];
          const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
          if (dx * dx + dy * dy + dz * dz <= reach2)
            return true;
        }
      }
      return false;
    };
    for (std::size_t c = 0; c < cells; ++c)
    {
      const Key& k = keyed[starts[c]].first;
      for (int dx = -2; dx <= 2; ++dx)
        for (int dy = -2; dy <= 2; ++dy)
          for (int dz = -2; dz <= 2; ++dz)
          {
            // Each pair of cells once (the lexicographically larger offset), and only when their
            // boxes come within the link.
            if (std::make_tuple (dx, dy, dz) <= std::make_tuple (0, 0, 0))
              continue;
            const int gx = std::max (0, std::abs (dx) - 1), gy = std::max (0, std::abs (dy) - 1),
                      gz = std::max (0, std::abs (dz) - 1);
            if (static_cast<double> (gx * gx + gy * gy + gz * gz) * side * side > link * link)
              continue;
            const auto it = cell_of.find (Key {k[0] + dx, k[1] + dy, k[2] + dz});
            if (it == cell_of.end ())
              continue;
            const auto other = static_cast<std::size_t> (it->second);
            const int a = keyed[starts[c]].second, b = keyed[starts[other]].second;
            if (sets.find (a) != sets.find (b) && linkedCells (c, other))
              sets.unite (a, b);
          }
    }
  }
  std::vector<std::size_t> sizes (n, 0);
  std::vector<int> cluster (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    cluster[i] = sets.find (static_cast<int> (i));
    ++sizes[static_cast<std::size_t> (cluster[i])];
  }
  const std::size_t min_size =
    std::max (kOutlierMinClusterPoints, static_cast<std::size_t> (std::ceil (kOutlierMinClusterFraction * static_cast<double> (n))));
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (sizes[static_cast<std::size_t> (cluster[i])] < min_size)
    {
      flags[i] = 1;
      ++count;
    }
  // Never call most of the data outliers: then the "clusters" are the data (very sparse input).
  if (2 * count > n)
  {
    flags.assign (n, 0);
    return 0;
  }
  return count;
}

std::size_t
findNormalOutliers (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                    std::vector<char>& flags)
{
  const std::size_t n = points.size ();
  flags.assign (n, 0);
  if (n < 50 || normals.size () != n)
    return 0;
  const numerics::PointIndex tree (points);
  std::vector<Eigen::Vector3d> unit (n, Eigen::Vector3d::Zero ());
  for (std::size_t i = 0; i < n; ++i)
  {
    const double len = normals[i].norm ();
    if (len > 1e-12 && std::isfinite (len))
      unit[i] = normals[i] / len;
  }
  std::atomic<std::size_t> count{0}, parallel{0}, opposite{0};
  tbb::parallel_for (tbb::blocked_range<std::size_t> (0, n, 1024), [&] (const tbb::blocked_range<std::size_t>& r) {
    std::vector<int> idx;
    std::vector<double> d2;
    std::size_t local = 0, local_parallel = 0, local_opposite = 0;
    for (std::size_t i = r.begin (); i < r.end (); ++i)
    {
      if (unit[i].isZero ())
        continue;
      tree.knn (points[i], kNormalOutlierK + 1, idx, d2);
      int agreeing = 0, judged = 0;
      for (const auto j : idx)
      {
        const auto sj = static_cast<std::size_t> (j);
        if (sj == i || unit[sj].isZero ())
          continue;
        ++judged;
        const double c = unit[i].dot (unit[sj]);
        if (c > kNormalOutlierMinCos)
          ++agreeing;
        if (std::abs (c) > kNormalOutlierParallelCos)
        {
          ++local_parallel;
          local_opposite += c < 0.0;
        }
      }
      if (judged >= kNormalOutlierMinAgreeing && agreeing < kNormalOutlierMinAgreeing)
      {
        flags[i] = 1;
        ++local;
      }
    }
    count += local;
    parallel += local_parallel;
    opposite += local_opposite;
  });
  // Unoriented normals (random signs: about half the parallel pairs opposite) or too many
  // disagreeing points: the normals are not what says which point is astray.
  if (static_cast<double> (opposite.load ()) > kNormalOutlierMaxOpposite * static_cast<double> (parallel.load ()) ||
      static_cast<double> (count.load ()) > kNormalOutlierMaxShare * static_cast<double> (n))
  {
    flags.assign (n, 0);
    return 0;
  }
  return count.load ();
}

} // namespace detail

} // namespace pcl_ext
