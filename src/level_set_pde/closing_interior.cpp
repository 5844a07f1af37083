// SPDX-License-Identifier: BSD-3-Clause
// LevelSetPDE's dense tagging on the coarsest level: distance transform, exterior flood and
// morphological closing (the start without oriented normals; doc/LEVEL_SET_PDE.md section 1).
#include "level_set_pde/closing_interior.h"

#include "grid/level_grid.h"
#include <pcl_ext/core/parallel.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

namespace {

using openvdb::Coord;

/// Euclidean length of the 26 unit steps, indexed [dk + 1][dj + 1][di + 1].
const struct ChamferSteps
{
  float w[3][3][3];
  ChamferSteps ()
  {
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          w[k][j][i] = std::sqrt (static_cast<float> ((k - 1) * (k - 1) + (j - 1) * (j - 1) + (i - 1) * (i - 1)));
  }
  const float (&operator[] (int k) const)[3][3] { return w[k]; }
} kChamferStep;

} // namespace

/// Dense tagging on the coarsest level (the start without oriented normals, or when the winding
/// number is not decisive): flood the exterior over voxels farther than
/// (c + R) h from the data, grow it back by R (morphological closing of the data), and return the
/// interior as a mask. Picks the smallest R that leaves an interior with real volume if R < 0.
openvdb::MaskGrid::Ptr
tagInterior (const RbfDistance& rbf, const LevelSetPDEParameters& p,
             const openvdb::math::Transform::Ptr& xform, int& radius_used)
{
  const double h = xform->voxelSize ()[0];
  const int r_max = p.fixed_closing_radius >= 0 ? p.fixed_closing_radius : p.max_closing_radius;
  const int pad = r_max + static_cast<int> (std::ceil (p.tag_threshold)) + static_cast<int> (std::ceil (p.band_width)) + 3;
  // The dense box: the samples' bounding box plus the padding.
  Eigen::Vector3d bmin = rbf.points ().front (), bmax = bmin;
  for (const Eigen::Vector3d& pt : rbf.points ())
  {
    bmin = bmin.cwiseMin (pt);
    bmax = bmax.cwiseMax (pt);
  }
  Coord lo, hi;
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = static_cast<int> (std::floor (bmin[a] / h)) - pad;
    hi[a] = static_cast<int> (std::ceil (bmax[a] / h)) + pad;
  }
  const int nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
  const long total = static_cast<long> (nx) * ny * nz;
  auto lin = [&] (int i, int j, int k) { return (static_cast<long> (k) * ny + j) * nx + i; };
  // Two-pass chamfer distance transform in place (weights = Euclidean length of the 26 steps):
  // within a few percent of the Euclidean distance, which is all thresholds of a few voxels need.
  auto chamfer = [&] (std::vector<float>& dist) {
    for (int pass = 0; pass < 2; ++pass)
    {
      const int dir = pass == 0 ? 1 : -1;
      for (int k = dir > 0 ? 0 : nz - 1; k >= 0 && k < nz; k += dir)
        for (int j = dir > 0 ? 0 : ny - 1; j >= 0 && j < ny; j += dir)
          for (int i = dir > 0 ? 0 : nx - 1; i >= 0 && i < nx; i += dir)
          {
            float best = dist[lin (i, j, k)];
            // The 13 neighbours already visited in this sweep direction.
            for (int dk = -1; dk <= 0; ++dk)
              for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di)
                {
                  if (dk == 0 && (dj > 0 || (dj == 0 && di >= 0)))
                    continue;
                  const int a = i + dir * di, b = j + dir * dj, c = k + dir * dk;
                  if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz)
                    continue;
                  best = std::min (best, dist[lin (a, b, c)] + kChamferStep[dk + 1][dj + 1][di + 1]);
                }
            dist[lin (i, j, k)] = best;
          }
    }
  };

  // Distance in voxels: the RBF distance on the voxels next to a sample, the chamfer transform
  // elsewhere.
  std::vector<float> dist (total, std::numeric_limits<float>::max ());
  {
    std::vector<char> seed (total, 0);
    for (const Eigen::Vector3d& pt : rbf.points ())
    {
      const Coord c = xform->worldToIndexCellCentered (openvdb::Vec3d (pt.x (), pt.y (), pt.z ()));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
          {
            const int i = c[0] + di - lo[0], j = c[1] + dj - lo[1], k = c[2] + dk - lo[2];
            if (i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz)
              seed[lin (i, j, k)] = 1;
          }
    }
    std::vector<long> ids;
    std::vector<Eigen::Vector3d> xs;
    for (long m = 0; m < total; ++m)
      if (seed[m])
      {
        ids.push_back (m);
        const int i = static_cast<int> (m % nx), j = static_cast<int> ((m / nx) % ny), k = static_cast<int> (m / (static_cast<long> (nx) * ny));
        xs.push_back (centre (*xform, Coord (lo[0] + i, lo[1] + j, lo[2] + k)));
      }
    std::vector<RbfSample> samples;
    rbf.evaluateBatch (xs, {}, false, kBatchBlockVoxels * h, samples);
    for (std::size_t a = 0; a < ids.size (); ++a)
      dist[ids[a]] = static_cast<float> (samples[a].distance / h);
    chamfer (dist);
  }
  long shell = 0;
  for (float d : dist)
    shell += d <= p.tag_threshold;

  std::vector<char> exterior (total);
  auto flood = [&] (double threshold) {
    std::fill (exterior.begin (), exterior.end (), 0);
    std::vector<long> queue; // a stack: any visiting order gives the same flooded set
    auto push = [&] (int i, int j, int k) {
      const long m = lin (i, j, k);
      if (!exterior[m] && dist[m] > threshold)
      {
        exterior[m] = 1;
        queue.push_back (m);
      }
    };
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
          if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1)
            push (i, j, k);
    while (!queue.empty ())
    {
      const long m = queue.back ();
      queue.pop_back ();
      const int i = static_cast<int> (m % nx), j = static_cast<int> ((m / nx) % ny), k = static_cast<int> (m / (static_cast<long> (nx) * ny));
      if (i > 0) push (i - 1, j, k);
      if (i < nx - 1) push (i + 1, j, k);
      if (j > 0) push (i, j - 1, k);
      if (j < ny - 1) push (i, j + 1, k);
      if (k > 0) push (i, j, k - 1);
      if (k < nz - 1) push (i, j, k + 1);
    }
  };
  // Grow the exterior by R voxels (the erosion half of the closing): the voxels whose chamfer
  // distance to the exterior is at most R, by a Dijkstra bounded by R from the exterior voxels
  // with a non-exterior face neighbour - the distance of the two-pass transform (up to voxels
  // that touch the exterior by a corner only), on a shell instead of the whole box.
  std::vector<float> to_exterior;
  auto grow = [&] (int R) {
    if (R <= 0)
      return;
    to_exterior.assign (total, std::numeric_limits<float>::max ());
    using Item = std::pair<float, long>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (int k = 1; k + 1 < nz; ++k)
      for (int j = 1; j + 1 < ny; ++j)
        for (int i = 1; i + 1 < nx; ++i)
        {
          const long m = lin (i, j, k);
          if (exterior[m] && (!exterior[m - 1] || !exterior[m + 1] || !exterior[m - nx] || !exterior[m + nx] ||
                              !exterior[m - static_cast<long> (nx) * ny] || !exterior[m + static_cast<long> (nx) * ny]))
          {
            to_exterior[m] = 0.f;
            queue.emplace (0.f, m);
          }
        }
    while (!queue.empty ())
    {
      const auto [d, m] = queue.top ();
      queue.pop ();
      if (d > to_exterior[m])
        continue;
      exterior[m] = 1;
      const int i = static_cast<int> (m % nx), j = static_cast<int> ((m / nx) % ny), k = static_cast<int> (m / (static_cast<long> (nx) * ny));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
          {
            const int a = i + di, b = j + dj, c = k + dk;
            if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz)
              continue;
            const long q = lin (a, b, c);
            const float nd = d + kChamferStep[dk + 1][dj + 1][di + 1];
            if (nd <= R && nd < to_exterior[q] && !exterior[q])
            {
              to_exterior[q] = nd;
              queue.emplace (nd, q);
            }
          }
    }
  };

  // Closing radii to try: the user's, or 0 then geometrically growing up to the maximum.
  std::vector<int> radii;
  if (p.fixed_closing_radius >= 0)
    radii.push_back (p.fixed_closing_radius);
  else
    for (int R = 0; R <= r_max; R = std::max (R + 1, static_cast<int> (std::lround (R * 1.4))))
      radii.push_back (R);
  // Does the flood at R leave "real volume": enclosed voxels the flood could have reached (farther
  // than c + R from the data, so not a leftover of the shell), a few percent of the shell at
  // least? Counted before the growth, which only takes back the voxels within R of the flood (the
  // shell, and dents at most R deep behind the holes), so that only the chosen R pays for it.
  int flooded = -1; // the radius the exterior was last flooded with
  auto encloses = [&] (int R) {
    flood (p.tag_threshold + R);
    flooded = R;
    long free_interior = 0;
    for (long m = 0; m < total; ++m)
      free_interior += !exterior[m] && dist[m] > p.tag_threshold + R;
    return free_interior >= 0.02 * static_cast<double> (shell);
  };
  // The smallest R of the list that encloses (enclosing only grows with R): galloping over the
  // indices 0, 1, 3, 7, ... then bisection, so that closed data cost one flood and wide holes a
  // few instead of one per radius.
  const int count = static_cast<int> (radii.size ());
  int found = -1;
  if (p.fixed_closing_radius >= 0)
    found = 0;
  else
  {
    int fail = -1, probe = 0;
    while (probe < count && !encloses (radii[probe]))
    {
      fail = probe;
      probe = probe == count - 1 ? count : std::min (count - 1, 2 * probe + 1);
    }
    if (probe < count)
    {
      int ok = probe;
      while (ok - fail > 1)
      {
        const int mid = (fail + ok) / 2;
        if (encloses (radii[mid]))
          ok = mid;
        else
          fail = mid;
      }
      found = ok;
    }
  }
  if (found >= 0)
  {
    radius_used = radii[found];
    if (flooded != radius_used) // the last flood may have been another radius
      flood (p.tag_threshold + radius_used);
    grow (radius_used);
  }
  else if (found == -1)
  {
    // No closing radius encloses a volume: thin or open data. Fall back to the plain flood.
    flood (p.tag_threshold);
    radius_used = 0;
  }

  auto mask = openvdb::MaskGrid::create ();
  mask->setTransform (xform->copy ());
  auto acc = mask->getAccessor ();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (!exterior[lin (i, j, k)])
          acc.setValueOn (Coord (lo[0] + i, lo[1] + j, lo[2] + k));
  return mask;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
