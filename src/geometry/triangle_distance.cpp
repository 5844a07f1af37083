// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/triangle_distance.h>

#include "geometry/median_split_tree.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pcl_ext {
namespace numerics {

namespace {

Eigen::Vector3d
closestOnSegment (const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm ();
  if (!(l2 > 0.0))
    return a;
  const double t = std::min (1.0, std::max (0.0, (p - a).dot (ab) / l2));
  return a + t * ab;
}

double
squaredBoxDistance (const Eigen::Vector3d& q, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
{
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k)
  {
    const double e = q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0);
    d2 += e * e;
  }
  return d2;
}

} // namespace

Eigen::Vector3d
closestPointOnTriangle (const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
  // Voronoi regions of the corners, then of the edges, else the interior; the tests use the
  // barycentric numerators of p's projection, so the interior case needs one division only.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot (ap), d2 = ac.dot (ap);
  if (d1 <= 0.0 && d2 <= 0.0)
    return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot (bp), d4 = ac.dot (bp);
  if (d3 >= 0.0 && d4 <= d3)
    return b;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot (cp), d6 = ac.dot (cp);
  if (d6 >= 0.0 && d5 <= d6)
    return c;
  const double vc = d1 * d4 - d3 * d2;
  const double vb = d5 * d2 - d1 * d6;
  const double va = d3 * d6 - d5 * d4;
  const double denom = va + vb + vc; // = |ab x ac|^2 in exact arithmetic
  if (!(denom > 0.0) || !std::isfinite (denom))
  {
    // (Nearly) degenerate: the closest point lies on an edge.
    const Eigen::Vector3d e[3] = {closestOnSegment (p, a, b), closestOnSegment (p, b, c),
                                  closestOnSegment (p, c, a)};
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if ((p - e[k]).squaredNorm () < (p - e[best]).squaredNorm ())
        best = k;
    return e[best];
  }
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return a + (d1 / (d1 - d3)) * ab;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return a + (d2 / (d2 - d6)) * ac;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  return a + ab * (vb / denom) + ac * (vc / denom);
}

// ---------------------------------------------------------------------------------------------
TriangleDistance::TriangleDistance (const IndexedMesh& mesh) : mesh_ (mesh)
{
  const std::size_t nt = mesh_.triangles.size ();
  normals_.assign (nt, Eigen::Vector3d::Zero ());
  std::vector<Eigen::Vector3d> centroids (nt);
  for (std::size_t t = 0; t < nt; ++t)
  {
    const Eigen::Vector3i& f = mesh_.triangles[t];
    const Eigen::Vector3d& a = mesh_.vertices[f[0]];
    const Eigen::Vector3d& b = mesh_.vertices[f[1]];
    const Eigen::Vector3d& c = mesh_.vertices[f[2]];
    const Eigen::Vector3d n = (b - a).cross (c - a);
    const double len = n.norm ();
    if (!(len > 0.0) || !std::isfinite (len))
      continue;
    normals_[t] = n / len;
    centroids[t] = (a + b + c) / 3.0;
    order_.push_back (static_cast<int> (t));
  }
  if (order_.empty ())
    return;
  constexpr int kLeafSize = 4;
  nodes_.reserve (2 * order_.size () / kLeafSize + 2);
  detail::buildMedianSplitTree (
      nodes_, order_, 0, static_cast<int> (order_.size ()), kLeafSize,
      [&] (int t) -> const Eigen::Vector3d& { return centroids[t]; },
      [&] (Node& node, int first, int count) {
        node.lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ());
        node.hi = -node.lo;
        for (int i = first; i < first + count; ++i)
          for (int k = 0; k < 3; ++k)
          {
            const Eigen::Vector3d& v = mesh_.vertices[mesh_.triangles[order_[i]][k]];
            node.lo = node.lo.cwiseMin (v);
            node.hi = node.hi.cwiseMax (v);
          }
      });
}

TriangleDistance::Hit
TriangleDistance::closest (const Eigen::Vector3d& q) const
{
  Hit hit;
  if (nodes_.empty ())
  {
    hit.distance = std::numeric_limits<double>::infinity ();
    return hit;
  }
  double best = std::numeric_limits<double>::infinity ();
  // Median splits keep the depth below log2(#T) + 1, and depth-first search holds at most one
  // pending sibling per level.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0)
  {
    const Node& node = nodes_[stack[--top]];
    if (squaredBoxDistance (q, node.lo, node.hi) >= best)
      continue; // the box bounds every triangle inside from below: nothing closer there
    if (node.count > 0)
    {
      for (int i = node.first; i < node.first + node.count; ++i)
      {
        const Eigen::Vector3i& f = mesh_.triangles[order_[i]];
        const Eigen::Vector3d p = closestPointOnTriangle (q, mesh_.vertices[f[0]],
                                                          mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
        const double d2 = (p - q).squaredNorm ();
        if (d2 < best)
        {
          best = d2;
          hit.triangle = order_[i];
          hit.point = p;
        }
      }
      continue;
    }
    const Node& l = nodes_[node.left];
    const Node& r = nodes_[node.right];
    const double dl = squaredBoxDistance (q, l.lo, l.hi);
    const double dr = squaredBoxDistance (q, r.lo, r.hi);
    // Nearer child on top, so it is searched first and tightens the bound.
    if (dl < dr)
    {
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
    else
    {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  hit.distance = std::sqrt (best);
  return hit;
}

} // namespace numerics
} // namespace pcl_ext
