// SPDX-License-Identifier: BSD-3-Clause
#include "level_set_pde/winding_interior.h"

#include <pcl_ext/core/parallel.h>

#include <algorithm>
#include <cmath>

namespace pcl_ext {
namespace numerics {
namespace detail {

namespace {

using openvdb::Coord;

/// What the parallel pass found for one cell.
struct Probe
{
  double d = 0.0; ///< distance of the cell centre to the nearest sample, voxels
  double w = -1.0; ///< |w| at the centre (< 0: not evaluated)
  bool outside = false; ///< touches no leaf of the region (windingInterior's within): not visited
};

/// Voxels within this distance of a sample (in voxels) are classified by their nearest samples'
/// tangent planes instead of w: the winding number costs most there, and there the nearest
/// samples' planes are the surface (holes and gaps between samples are farther).
constexpr double kPlaneVoxels = 3.0;
/// Samples that vote on the side of a voxel near them.
constexpr int kPlaneVoters = 8;
/// Within the shell, a voxel behind this many of its nearest samples' planes is inside.
constexpr int kShellVoters = 2;
/// Beyond the shell, planes split with at least this many voters on each side do not decide.
constexpr int kMixedVotes = 2;

} // namespace

WindingInterior
windingInterior (const WindingNumber& winding, const std::vector<Eigen::Vector3d>& points,
                 const std::vector<Eigen::Vector3d>& normals, const NeighborSearch& search,
                 const openvdb::math::Transform& xform, double shell, int pad, double min_decisive,
                 const openvdb::MaskGrid* within)
{
  WindingInterior out;
  if (winding.empty () || points.empty ())
    return out;
  const double h = xform.voxelSize ()[0];
  Eigen::Vector3d bmin = points.front (), bmax = bmin;
  for (const Eigen::Vector3d& p : points)
  {
    bmin = bmin.cwiseMin (p);
    bmax = bmax.cwiseMax (p);
  }
  // The padded box of the samples, in voxel indices (inclusive), and the octree's root over it.
  Coord lo, hi;
  int extent = 1;
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = static_cast<int> (std::floor (bmin[a] / h)) - pad;
    hi[a] = static_cast<int> (std::ceil (bmax[a] / h)) + pad;
    extent = std::max (extent, hi[a] - lo[a] + 1);
  }
  if (within)
  {
    const openvdb::CoordBBox box = within->evalActiveVoxelBoundingBox ();
    if (box.empty ())
      return out;
    lo = box.min ();
    hi = box.max ();
    extent = 1;
    for (int a = 0; a < 3; ++a)
      extent = std::max (extent, hi[a] - lo[a] + 1);
  }
  // Does the cell (o, s) touch a leaf of within? (Its leaves are whole: one probe per leaf.)
  auto touches = [&] (const Coord& o, int s) {
    if (!within)
      return true;
    const Coord a = o & ~7, b = o.offsetBy (s - 1) & ~7;
    for (int x = a[0]; x <= b[0]; x += 8)
      for (int y = a[1]; y <= b[1]; y += 8)
        for (int z = a[2]; z <= b[2]; z += 8)
          if (within->tree ().probeConstLeaf (Coord (x, y, z)))
            return true;
    return false;
  };
  int root = 8;
  while (root < extent)
    root *= 2;
  // Volume of a cell inside the padded box (the statistics count only that).
  auto boxVolume = [&] (const Coord& o, int s) {
    double v = 1.0;
    for (int a = 0; a < 3; ++a)
      v *= std::max (0, std::min (o[a] + s - 1, hi[a]) - std::max (o[a], lo[a]) + 1);
    return v;
  };

  auto mask = openvdb::MaskGrid::create ();
  mask->setTransform (xform.copy ());
  auto acc = mask->getAccessor ();
  auto fill = [&] (const Coord& o, int s) {
    if (s >= 8)
    {
      mask->tree ().fill (openvdb::CoordBBox (o, o.offsetBy (s - 1)), true, true);
      acc.clear (); // the fill may have replaced nodes the accessor caches
    }
    else
      for (int i = 0; i < s; ++i)
        for (int j = 0; j < s; ++j)
          for (int k = 0; k < s; ++k)
            acc.setValueOn (o.offsetBy (i, j, k));
  };

  double decisive = 0.0, undecided = 0.0;
  std::vector<Coord> cells {lo}, next;
  std::vector<Probe> probe;
  std::vector<int> voters; // kPlaneVoters nearest samples per cell of two voxels
  std::vector<std::size_t> split; // the cells of two voxels whose voxels are visited
  for (int s = root; s >= 2 && !cells.empty (); s /= 2)
  {
    // Half diagonal of the cell, voxels; a cell is far when no voxel of it is within shell + 1.
    const double r = 0.5 * std::sqrt (3.0) * s;
    probe.assign (cells.size (), Probe {});
    // The cells of two voxels keep their nearest samples for their voxels (one query per eight
    // voxels: the queries, not w, dominate there).
    if (s == 2)
      voters.assign (cells.size () * kPlaneVoters, -1);
    const long evaluated = parallelSum<long> (static_cast<long> (cells.size ()), 64, [&] (long b, long e) {
      std::vector<int> idx;
      std::vector<double> sqd;
      std::vector<std::pair<double, int>> order;
      long count = 0;
      for (long i = b; i < e; ++i)
      {
        const Coord& o = cells[i];
        const double off = 0.5 * (s - 1);
        const Eigen::Vector3d c ((o[0] + off) * h, (o[1] + off) * h, (o[2] + off) * h);
        Probe& pr = probe[i];
        if (!touches (o, s))
        {
          pr.outside = true;
          continue;
        }
        // A few more neighbours than needed, ranked again by the exact unit-frame distances
        // (ties broken by index): the search may rank in float world coordinates, and the
        // result must not depend on where the data sit.
        search.knn (c, s == 2 ? kPlaneVoters + 4 : 4, idx, sqd);
        order.resize (idx.size ());
        for (std::size_t j = 0; j < idx.size (); ++j)
          order[j] = {sqd[j], idx[j]};
        std::sort (order.begin (), order.end ());
        pr.d = order.empty () ? 1e30 : std::sqrt (order.front ().first) / h;
        if (s == 2)
          for (std::size_t j = 0; j < order.size () && j < static_cast<std::size_t> (kPlaneVoters); ++j)
            voters[i * kPlaneVoters + j] = order[j].second;
        if (pr.d - r > shell + 1.0)
        {
          pr.w = std::abs (winding.evaluate (c));
          ++count;
        }
      }
      return count;
    });
    out.evaluations += evaluated;
    next.clear ();
    for (std::size_t i = 0; i < cells.size (); ++i)
    {
      const Coord& o = cells[i];
      const Probe& pr = probe[i];
      if (pr.outside)
        continue;
      const bool far = pr.w >= 0.0;
      if (far && (pr.w < 0.25 || pr.w > 0.75))
      {
        decisive += boxVolume (o, s);
        if (pr.w > 0.5)
        {
          fill (o, s);
          out.free_interior += static_cast<double> (s) * s * s;
        }
        continue;
      }
      if (s == 2)
      {
        split.push_back (i);
        continue;
      }
      const int half = s / 2;
      for (int c = 0; c < 8; ++c)
        next.push_back (o.offsetBy (c & 1 ? half : 0, c & 2 ? half : 0, c & 4 ? half : 0));
    }
    if (s > 2)
      cells.swap (next);
  }

  // The voxels of the split cells of two voxels, in blocks (parallel within, merged in order, so
  // that neither the voxels nor their results are ever all held at once).
  struct Block
  {
    std::vector<Coord> inside;
    long shell = 0, evaluations = 0;
    double free = 0.0, decisive = 0.0, undecided = 0.0;
  };
  constexpr std::size_t kBlockCells = 2048, kBlocksPerPass = 64;
  const std::size_t blocks = (split.size () + kBlockCells - 1) / kBlockCells;
  std::vector<Block> pass;
  for (std::size_t first = 0; first < blocks; first += kBlocksPerPass)
  {
    const std::size_t count = std::min (kBlocksPerPass, blocks - first);
    pass.assign (count, Block {});
    parallelFor (static_cast<long> (count), [&] (long bi) {
      Block& blk = pass[bi];
      const std::size_t begin = (first + bi) * kBlockCells, end = std::min (split.size (), begin + kBlockCells);
      for (std::size_t si = begin; si < end; ++si)
      {
        const Coord& parent = cells[split[si]];
        const int* v = &voters[split[si] * kPlaneVoters];
        for (int c = 0; c < 8; ++c)
        {
          const Coord o = parent.offsetBy (c & 1, (c >> 1) & 1, (c >> 2) & 1);
          const Eigen::Vector3d x (o[0] * h, o[1] * h, o[2] * h);
          double best = 1e300;
          int behind = 0, voting = 0;
          for (int j = 0; j < kPlaneVoters && v[j] >= 0; ++j)
          {
            best = std::min (best, (x - points[v[j]]).squaredNorm ());
            behind += normals[v[j]].dot (x - points[v[j]]) <= 0.0;
            ++voting;
          }
          const double d = std::sqrt (best) / h;
          // Near the samples: behind most of the nearest samples' planes (robust to a flipped
          // normal) where they agree; within the shell also where the planes disagree (a part
          // thinner than the voxel, its two sides among the nearest samples), so that thin parts
          // are not lost between voxel centres. Farther, or split beyond the shell: |w| >= 1/2.
          const bool in_shell = d <= shell;
          const bool mixed = behind >= kMixedVotes && voting - behind >= kMixedVotes;
          bool inside;
          if (d <= kPlaneVoxels && (in_shell || !mixed))
            inside = 2 * behind > voting || (in_shell && behind >= kShellVoters);
          else if (d <= kPlaneVoxels)
          {
            // Beyond the shell with the planes split (at least kMixedVotes on each side): the
            // mouth of a narrow slot, where the lips' planes outvote the walls' and closed it
            // over a cavity, a concave crease, a thin tip. The nearest planes are not the
            // surface there; w, which sees all of it, decides.
            ++blk.evaluations;
            inside = std::abs (winding.evaluate (x)) >= 0.5;
          }
          else
          {
            const double w = std::abs (winding.evaluate (x));
            ++blk.evaluations;
            inside = w >= 0.5;
            // Real volume is what w encloses: the votes decide only the layer next to the
            // samples (scrambled normals give a random layer, but no w >= 1/2 beyond it).
            blk.free += inside;
            (w < 0.25 || w > 0.75 ? blk.decisive : blk.undecided) += 1.0;
          }
          blk.shell += in_shell;
          if (inside)
            blk.inside.push_back (o);
        }
      }
    }, 1);
    for (const Block& blk : pass)
    {
      for (const Coord& o : blk.inside)
        acc.setValueOn (o);
      out.shell_voxels += blk.shell;
      out.evaluations += blk.evaluations;
      out.free_interior += blk.free;
      decisive += blk.decisive;
      undecided += blk.undecided;
    }
  }
  out.decisive = decisive + undecided > 0.0 ? decisive / (decisive + undecided) : 0.0;
  out.encloses = out.free_interior >= 0.02 * static_cast<double> (out.shell_voxels);
  if (within)
    mask->tree ().topologyIntersection (within->tree ());
  if (within || (out.decisive >= min_decisive && out.encloses))
    out.mask = mask;
  return out;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
