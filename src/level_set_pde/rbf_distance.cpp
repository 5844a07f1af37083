// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/level_set_pde/rbf_distance.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/geometry/point_statistics.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

namespace pcl_ext {
namespace numerics {

namespace {

bool
usableNormal (const Eigen::Vector3d& n)
{
  return n.allFinite () && n.norm () > 1e-6;
}

} // namespace

Status
RbfDistance::build (const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& normals,
                    const NeighborSearch& search,
                    const RbfDistanceParameters& params,
                    const ProgressCallback& progress)
{
  if (points.size () < 4)
    return Status::failure ("the RBF distance needs at least 4 points");
  if (params.k_neighbors < 4 || params.k_neighbors > 64 || params.blend_patches < 1 || params.support_factor <= params.blend_factor ||
      params.blend_factor <= 0.0 || params.offset_factor <= 0.0)
    return Status::failure ("invalid RBF parameters (4 <= k <= 64, blend_patches >= 1, 0 < blend_factor < support_factor)");
  points_ = &points;
  search_ = &search;
  params_ = params;
  const long n = static_cast<long> (points.size ());
  const int k = std::min<int> (params.k_neighbors, static_cast<int> (n));

  // Pass 1: neighbourhoods and normals (given where usable, PCA otherwise).
  std::vector<int> nbr_idx (static_cast<std::size_t> (n) * k, -1);
  std::vector<int> nbr_count (n, 0);
  normals_.assign (n, Eigen::Vector3d::UnitZ ());
  const bool have_normals = normals.size () == points.size ();
  // Both passes run over blocks of points so that \a progress can stop a long build between them
  // (200 000 points with k = 64: 62 s here); a patch costs ~k^3 (its dense 3k x 3k system), so a
  // block holds 2^16 points at k = 12 (~0.1 s) and fewer for larger k (432 at k = 64). The first
  // pass is 30 % of the work.
  const long kBlock = std::clamp (static_cast<long> ((1 << 16) * std::pow (12.0 / k, 3)), 256L, 1L << 16);
  const auto report = [&] (double fraction) { return !progress || progress (fraction, "rbf patches"); };
  const auto pass1 = [&] (long begin, long end) {
    double spacing_sum = 0.0;
    std::vector<int> idx;
    std::vector<double> sqd;
    std::vector<int> kept;
    for (long i = begin; i < end; ++i)
    {
      search.knn (points[i], k, idx, sqd);
      // Drop exact duplicates of points already in the patch: they make the RBF system singular.
      kept.clear ();
      kept.push_back (static_cast<int> (i));
      // At most k entries (the row of nbr_idx): the search need not return the point itself
      // (coincident points, or squared distances that underflow in the tree's float arithmetic),
      // and then i and k others would be one too many.
      for (std::size_t a = 0; a < idx.size () && static_cast<int> (kept.size ()) < k; ++a)
      {
        const int j = idx[a];
        if (j == i)
          continue;
        bool dup = false;
        for (int b : kept)
          if ((points[b] - points[j]).squaredNorm () < 1e-18)
          {
            dup = true;
            break;
          }
        if (!dup)
          kept.push_back (j);
      }
      nbr_count[i] = static_cast<int> (kept.size ());
      std::copy (kept.begin (), kept.end (), nbr_idx.begin () + static_cast<std::size_t> (i) * k);
      double mean = 0.0;
      for (std::size_t a = 1; a < kept.size (); ++a)
        mean += (points[kept[a]] - points[i]).norm ();
      if (kept.size () > 1)
        spacing_sum += mean / static_cast<double> (kept.size () - 1);
      if (have_normals && usableNormal (normals[i]))
        normals_[i] = normals[i].normalized ();
      else if (kept.size () >= 3)
        normals_[i] = pcaNormal (points, kept);
    }
    return spacing_sum;
  };
  double spacing_sum = 0.0;
  for (long b0 = 0; b0 < n; b0 += kBlock)
  {
    const long b1 = std::min (n, b0 + kBlock);
    spacing_sum += detail::parallelSum<double> (b1 - b0, 256, [&] (long b, long e) { return pass1 (b0 + b, b0 + e); });
    if (!report (0.3 * static_cast<double> (b1) / static_cast<double> (n)))
      return Status::failure ("cancelled");
  }
  mean_spacing_ = spacing_sum / static_cast<double> (n);

  // Pass 2: one local interpolant per point.
  const int max_nodes = 3 * k;
  patches_.assign (n, Patch{});
  members_.assign (static_cast<std::size_t> (n) * k, 0);
  weights_.assign (static_cast<std::size_t> (n) * max_nodes, 0.f);
  std::atomic<long> failed{0};
  const auto pass2 = [&] (long begin, long end) {
    Eigen::MatrixXd A;
    Eigen::VectorXd rhs;
    for (long i = begin; i < end; ++i)
    {
      Patch& patch = patches_[i];
      patch.first = static_cast<int> (i * max_nodes);
      const int m = nbr_count[i];
      const int* nb = &nbr_idx[static_cast<std::size_t> (i) * k];
      double radius = 0.0, spacing = 0.0;
      for (int a = 1; a < m; ++a)
      {
        const double d = (points[nb[a]] - points[i]).norm ();
        radius = std::max (radius, d);
        spacing += d;
      }
      if (m < 3 || radius <= 0.0)
        continue; // isolated point: no patch, the Euclidean distance is used around it
      spacing /= (m - 1);
      const double eta = params.offset_factor * spacing;
      patch.delta = params.support_factor * radius;
      patch.radius = params.blend_factor * radius;
      patch.eta = eta;
      const Eigen::Vector3d& nc = normals_[i];
      const int count = 3 * m;
      // The nodes are not stored: a member index with the normal's flip, and evalPatch rebuilds
      // them with the same operations (so the system is exact for the nodes it evaluates).
      int32_t* member = &members_[static_cast<std::size_t> (i) * k];
      thread_local std::vector<Eigen::Vector3d> node;
      node.resize (count);
      rhs.resize (count);
      for (int a = 0; a < m; ++a)
      {
        const bool flip = normals_[nb[a]].dot (nc) < 0.0; // consistent inside the patch only
        member[a] = 2 * nb[a] + (flip ? 1 : 0);
        patchNodes (member[a], eta, &node[3 * a]);
        rhs[3 * a] = 0.0;
        rhs[3 * a + 1] = eta;
        rhs[3 * a + 2] = -eta;
      }
      A.resize (count, count);
      const double inv_delta = 1.0 / patch.delta;
      for (int a = 0; a < count; ++a)
      {
        A (a, a) = 1.0 + params.regularization;
        for (int b = a + 1; b < count; ++b)
          A (a, b) = A (b, a) = wendlandC2 ((node[a] - node[b]).norm () * inv_delta);
      }
      Eigen::LLT<Eigen::MatrixXd> llt (A);
      if (llt.info () != Eigen::Success)
      {
        A.diagonal ().array () += 1e-6;
        llt.compute (A);
        if (llt.info () != Eigen::Success)
        {
          ++failed;
          continue;
        }
      }
      const Eigen::VectorXd lambda = llt.solve (rhs);
      for (int a = 0; a < count; ++a)
        weights_[patch.first + a] = static_cast<float> (lambda[a]);
      patch.count = count;
      // Mean curvature of the patch's zero set at its centre, for the normal n_c (F grows along
      // n_c by construction of the off-surface constraints).
      double f;
      Eigen::Vector3d g;
      Eigen::Matrix3d H;
      evalPatch (patch, points[i], f, g, &H);
      const double g2 = g.squaredNorm ();
      patch.curvature = g2 > 1e-24 ? (g2 * H.trace () - g.dot (H * g)) / (g2 * std::sqrt (g2)) : 0.0;
      if (g.dot (nc) < 0.0)
        patch.curvature = -patch.curvature;
    }
  };
  for (long b0 = 0; b0 < n; b0 += kBlock)
  {
    const long b1 = std::min (n, b0 + kBlock);
    detail::parallelChunks (b1 - b0, 256, [&] (long b, long e) { pass2 (b0 + b, b0 + e); });
    if (!report (0.3 + 0.7 * static_cast<double> (b1) / static_cast<double> (n)))
      return Status::failure ("cancelled");
  }
  std::vector<double> radii;
  radii.reserve (patches_.size ());
  for (const Patch& patch : patches_)
    radii.push_back (patch.radius);
  max_radius_ = *std::max_element (radii.begin (), radii.end ());
  std::nth_element (radii.begin (), radii.begin () + radii.size () * 9 / 10, radii.end ());
  typical_radius_ = radii[radii.size () * 9 / 10];
  if (failed.load () == n)
    return Status::failure ("no local RBF system could be solved");
  return Status::success ();
}

void
RbfDistance::evalPatch (const Patch& patch, const Eigen::Vector3d& x, double& f,
                        Eigen::Vector3d& grad, Eigen::Matrix3d* hessian) const
{
  f = 0.0;
  grad.setZero ();
  const double inv_delta = 1.0 / patch.delta;
  const double c = 20.0 * inv_delta * inv_delta;
  const int32_t* member = &members_[static_cast<std::size_t> (patch.first / 3)];
  const float* lambda = &weights_[patch.first];
  if (!hessian)
  {
    // Value and gradient only (every query of the flow and of the projection): the three nodes
    // of a member share p and n, so their offsets are x - p and x - p -+ eta n, and a member
    // whose centre is farther than delta + eta from x has no node within the support.
    const double eta = patch.eta;
    const double reach2 = (patch.delta + eta) * (patch.delta + eta);
    double fs = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
    for (int m = 0; m < patch.count / 3; ++m)
    {
      const int32_t mem = member[m];
      const Eigen::Vector3d& p = (*points_)[mem >> 1];
      const double d0x = x[0] - p[0], d0y = x[1] - p[1], d0z = x[2] - p[2];
      if (d0x * d0x + d0y * d0y + d0z * d0z >= reach2)
        continue;
      const Eigen::Vector3d& nn = normals_[mem >> 1];
      const double sgn = (mem & 1) ? -eta : eta;
      const double ex = sgn * nn[0], ey = sgn * nn[1], ez = sgn * nn[2];
      // Nodes p, p + eta n, p - eta n, in the order of the weights.
      const double dx[3] = {d0x, d0x - ex, d0x + ex}, dy[3] = {d0y, d0y - ey, d0y + ey}, dz[3] = {d0z, d0z - ez, d0z + ez};
      for (int j = 0; j < 3; ++j)
      {
        const double r = std::sqrt (dx[j] * dx[j] + dy[j] * dy[j] + dz[j] * dz[j]) * inv_delta;
        if (r >= 1.0)
          continue;
        const double l = lambda[3 * m + j];
        const double s = 1.0 - r;
        const double s3 = s * s * s;
        fs += l * s3 * s * (4.0 * r + 1.0);
        const double gcoef = l * c * s3;
        gx -= gcoef * dx[j];
        gy -= gcoef * dy[j];
        gz -= gcoef * dz[j];
      }
    }
    f = fs;
    grad = Eigen::Vector3d (gx, gy, gz);
    return;
  }
  hessian->setZero ();
  Eigen::Vector3d node[3];
  for (int a = 0; a < patch.count; ++a)
  {
    if (a % 3 == 0)
      patchNodes (member[a / 3], patch.eta, node);
    const Eigen::Vector3d d = x - node[a % 3];
    const double dist = d.norm ();
    const double r = dist * inv_delta;
    if (r >= 1.0)
      continue;
    const double s = 1.0 - r;
    const double s3 = s * s * s;
    f += lambda[a] * s3 * s * (4.0 * r + 1.0);
    // grad phi = -(20 / delta^2) (1 - r)^3 (x - c)
    grad -= (lambda[a] * c * s3) * d;
    if (hessian && dist > 1e-14)
    {
      // H phi = -(20 / delta^2) [ (1 - r)^3 I - 3 (1 - r)^2 / (r delta^2) (x - c)(x - c)^T ]
      const double t = 3.0 * s * s * inv_delta * inv_delta / r;
      hessian->diagonal ().array () -= lambda[a] * c * s3;
      hessian->noalias () += (lambda[a] * c * t) * (d * d.transpose ());
    }
    else if (hessian)
      hessian->diagonal ().array () -= lambda[a] * c * s3;
  }
}

double
RbfDistance::patchValue (std::size_t i, const Eigen::Vector3d& x, Eigen::Vector3d* gradient) const
{
  double f;
  Eigen::Vector3d g;
  if (patches_[i].count == 0)
  {
    if (gradient)
      gradient->setZero ();
    return 0.0;
  }
  evalPatch (patches_[i], x, f, g, nullptr);
  if (gradient)
    *gradient = g;
  return f;
}

RbfSample
RbfDistance::evaluate (const Eigen::Vector3d& x, const Eigen::Vector3d& reference,
                       bool want_curvature) const
{
  thread_local std::vector<int> idx;
  thread_local std::vector<double> sqd;
  search_->knn (x, params_.blend_patches, idx, sqd);
  return blend (x, reference, want_curvature, idx.data (), sqd.data (), idx.size ());
}

RbfSample
RbfDistance::blend (const Eigen::Vector3d& x, const Eigen::Vector3d& reference, bool want_curvature,
                    const int* idx, const double* sqd, std::size_t count) const
{
  RbfSample out;
  if (count == 0)
  {
    out.distance = std::numeric_limits<double>::infinity ();
    return out;
  }
  const double euclid = std::sqrt (sqd[0]);
  out.distance = euclid;
  if (euclid > max_radius_)
    return out;
  double wsum = 0.0, dsum = 0.0, ksum = 0.0;
  Eigen::Vector3d step = Eigen::Vector3d::Zero ();
  for (std::size_t a = 0; a < count; ++a)
  {
    const Patch& patch = patches_[idx[a]];
    if (patch.count == 0)
      continue;
    const double w = wendlandC2 (std::sqrt (sqd[a]) / patch.radius);
    if (w <= 0.0)
      continue;
    double f;
    Eigen::Vector3d g;
    evalPatch (patch, x, f, g, nullptr);
    const double g2 = g.squaredNorm ();
    if (!(g2 > 1e-24))
      continue;
    const double gn = std::sqrt (g2);
    wsum += w;
    dsum += w * std::abs (f) / gn;
    step -= w * (f / g2) * g;
    // The data's curvature, from the patch centre: off the surface the interpolant's level sets
    // are no longer those of a distance and their curvature is meaningless.
    if (want_curvature)
      ksum += w * (normals_[idx[a]].dot (reference) < 0.0 ? -patch.curvature : patch.curvature);
  }
  if (wsum <= 0.0)
    return out;
  out.supported = true;
  out.distance = std::min (euclid, dsum / wsum);
  out.projection_step = step / wsum;
  out.curvature = ksum / wsum;
  return out;
}

void
RbfDistance::evaluateBatch (const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& reference,
                            bool want_curvature, double block, std::vector<RbfSample>& out) const
{
  const long n = static_cast<long> (x.size ());
  out.assign (n, RbfSample{});
  if (n == 0)
    return;
  // Sort the points by cube so that every cube is one contiguous run: its three indices packed in
  // 21 bits each, offset by the smallest (a cube's result depends on that cube only, so the order
  // of the runs does not matter; 2^21 cubes of 4 voxels span far more than any grid).
  std::array<int, 3> lo {std::numeric_limits<int>::max (), std::numeric_limits<int>::max (), std::numeric_limits<int>::max ()};
  std::vector<std::array<int, 3>> cube (n);
  for (long i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
    {
      cube[i][a] = static_cast<int> (std::floor (x[i][a] / block));
      lo[a] = std::min (lo[a], cube[i][a]);
    }
  std::vector<std::pair<std::uint64_t, long>> keyed (n);
  for (long i = 0; i < n; ++i)
  {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a)
      key = (key << 21) | (static_cast<std::uint64_t> (cube[i][a] - lo[a]) & 0x1fffffu);
    keyed[i] = {key, i};
  }
  tbb::parallel_sort (keyed.begin (), keyed.end ());
  std::vector<long> starts;
  for (long i = 0; i < n; ++i)
    if (i == 0 || keyed[i].first != keyed[i - 1].first)
      starts.push_back (i);
  starts.push_back (n);
  const double half_diagonal = 0.5 * std::sqrt (3.0) * block;
  const double reach = std::min (max_radius_, 2.0 * typical_radius_);
  const double radius = half_diagonal + reach;
  const int k = params_.blend_patches;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero ();
  detail::parallelFor (static_cast<long> (starts.size ()) - 1, [&] (long b) {
    thread_local std::vector<int> cand;
    thread_local std::vector<double> cand_d2;
    thread_local std::vector<std::pair<double, int>> by_centre;
    thread_local std::vector<std::pair<double, int>> local;
    thread_local std::vector<int> idx;
    thread_local std::vector<double> sqd;
    const auto& key = cube[keyed[starts[b]].second];
    const Eigen::Vector3d centre ((key[0] + 0.5) * block, (key[1] + 0.5) * block, (key[2] + 0.5) * block);
    search_->radius (centre, radius, cand, cand_d2);
    // The candidates by their distance to the cube's centre c, once per cube: a point x of the
    // cube is at least |p - c| - |x - c| from p, so x's scan stops once that bound passes its k-th
    // nearest (the same k nearest, in the same (distance, index) order, as sorting them all).
    by_centre.resize (cand.size ());
    for (std::size_t a = 0; a < cand.size (); ++a)
      by_centre[a] = {std::sqrt (cand_d2[a]), cand[a]};
    std::sort (by_centre.begin (), by_centre.end ());
    const std::size_t take = std::min<std::size_t> (static_cast<std::size_t> (k), cand.size ());
    for (long m = starts[b]; m < starts[b + 1]; ++m)
    {
      const long i = keyed[m].second;
      const Eigen::Vector3d& ref = reference.empty () ? zero : reference[i];
      const double rx = (x[i] - centre).norm ();
      local.clear ();
      for (std::size_t a = 0; take > 0 && a < by_centre.size (); ++a)
      {
        const auto& [dc, id] = by_centre[a];
        if (local.size () == take)
        {
          // The margin covers the rounding of the bound (relative 1e-15 against 1e-9).
          const double lb = dc - rx;
          if (lb > 0.0 && lb * lb > local.back ().first * (1.0 + 1e-9))
            break;
        }
        const std::pair<double, int> e (((*points_)[id] - x[i]).squaredNorm (), id);
        if (local.size () == take)
        {
          if (!(e < local.back ()))
            continue;
          local.pop_back ();
        }
        local.insert (std::upper_bound (local.begin (), local.end (), e), e);
      }
      // Every sample nearer than `reach` to x is a candidate; beyond it the answer could be wrong.
      if (take == 0 || std::sqrt (local[0].first) > reach)
      {
        out[i] = evaluate (x[i], ref, want_curvature);
        continue;
      }
      idx.resize (take);
      sqd.resize (take);
      for (std::size_t a = 0; a < take; ++a)
      {
        sqd[a] = local[a].first;
        idx[a] = local[a].second;
      }
      out[i] = blend (x[i], ref, want_curvature, idx.data (), sqd.data (), take);
    }
  }, 1);
}

double
RbfDistance::distance (const Eigen::Vector3d& x) const
{
  return evaluate (x, Eigen::Vector3d::Zero (), false).distance;
}

} // namespace numerics
} // namespace pcl_ext
