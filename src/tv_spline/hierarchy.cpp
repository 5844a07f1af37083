// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: the hierarchical B-spline stored near the data (SplineLevel, HierarchicalBSpline), the
// choice of a finer level's blocks, subdivision into them and the sampling of f = 0 for the mesh
// (doc/TV_SPLINE.md section 5, doc/ARCHITECTURE.md "Resolution").
#include <pcl_ext/tv_spline/solver.h>

#include <pcl_ext/core/parallel.h>
#include "tv_spline/basis.h"
#include "tv_spline/hierarchy.h"

#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>

namespace pcl_ext {
namespace numerics {

namespace {

constexpr int kBrickSize = SplineLevel::kBrick * SplineLevel::kBrick * SplineLevel::kBrick;

int
ceilDiv (int a, int b)
{
  return (a + b - 1) / b;
}

/// f and gradient on level \a s at x (the cell's 64 coefficients must be stored).
double
evaluateLevel (const SplineLevel& s, const Eigen::Vector3d& x, Eigen::Vector3d* gradient)
{
  return detail::evaluateTensor (
    s.origin.data (), s.h, s.cells.data (),
    [&s] (int i, int j, int k) { return s.coef[static_cast<std::size_t> (s.index (i, j, k))]; }, x.data (),
    gradient ? gradient->data () : nullptr);
}

} // namespace

// ---- SplineLevel, HierarchicalBSpline ---------------------------------------------------------

void
SplineLevel::reset (const Eigen::Vector3d& o, double side, const std::array<int, 3>& c)
{
  origin = o;
  h = side;
  cells = c;
  std::size_t nb = 1;
  for (int a = 0; a < 3; ++a)
  {
    bricks[a] = ceilDiv (c[a] + 3, kBrick);
    blocks[a] = ceilDiv (c[a], kBlock);
    nb *= static_cast<std::size_t> (bricks[a]);
  }
  brick_slot.assign (nb, -1);
  coef.clear ();
  block_active.clear ();
}

void
SplineLevel::storeAll ()
{
  std::vector<char> all (brick_slot.size (), 1);
  detail::storeBricks (*this, all);
}

int
HierarchicalBSpline::levelAt (const Eigen::Vector3d& x, int top) const
{
  const int finest = static_cast<int> (levels.size ()) - 1;
  for (int l = top < 0 ? finest : std::min (top, finest); l > 0; --l)
  {
    const SplineLevel& s = levels[l];
    int c[3];
    for (int a = 0; a < 3; ++a)
    {
      double t;
      c[a] = detail::locate (x[a], s.origin[a], s.h, s.cells[a], t);
    }
    if (s.coversCell (c[0], c[1], c[2]))
      return l;
  }
  return 0;
}

double
HierarchicalBSpline::evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient, int top) const
{
  if (levels.empty ())
  {
    if (gradient)
      gradient->setZero ();
    return 0.0;
  }
  return evaluateLevel (levels[levelAt (x, top)], x, gradient);
}

std::size_t
HierarchicalBSpline::storedCoefficients () const
{
  std::size_t n = 0;
  for (const SplineLevel& s : levels)
    n += s.coef.size ();
  return n;
}

namespace detail {

void
storeBricks (SplineLevel& s, const std::vector<char>& wanted)
{
  std::int32_t next = static_cast<std::int32_t> (s.storedBricks ());
  std::size_t added = 0;
  for (std::size_t b = 0; b < wanted.size (); ++b)
    if (wanted[b] && s.brick_slot[b] < 0)
    {
      s.brick_slot[b] = next++;
      ++added;
    }
  s.coef.resize (s.coef.size () + added * kBrickSize, 0.0);
}

std::size_t
chooseActiveBlocks (const SplineLevel& coarse, SplineLevel& fine, const std::vector<Eigen::Vector3d>& points, int margin)
{
  fine.block_active.assign (static_cast<std::size_t> (fine.blocks[0]) * fine.blocks[1] * fine.blocks[2], 0);
  const int kB = SplineLevel::kBlock;
  for (const Eigen::Vector3d& x : points)
  {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      double t;
      const int c = locate (x[a], fine.origin[a], fine.h, fine.cells[a], t);
      lo[a] = std::max (0, c - margin) / kB;
      hi[a] = std::min (fine.cells[a] - 1, c + margin) / kB;
    }
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k)
          fine.block_active[fine.blockIndex (i, j, k)] = 1;
  }
  // Nested: a fine block (4 coarse cells, inside one coarse block) only where the coarse level
  // covers it, so that the finest covering level is the finest function (it is for the margin's
  // blocks: a fine cell within margin fine cells of a point is within margin coarse cells of it).
  std::vector<char> wanted (fine.brick_slot.size (), 0);
  std::size_t active = 0;
  for (int i = 0; i < fine.blocks[0]; ++i)
    for (int j = 0; j < fine.blocks[1]; ++j)
      for (int k = 0; k < fine.blocks[2]; ++k)
      {
        char& on = fine.block_active[fine.blockIndex (i, j, k)];
        if (on && !coarse.coversCell (i * kB / 2, j * kB / 2, k * kB / 2))
          on = 0;
        if (!on)
          continue;
        ++active;
        // The block's coefficients: its cells' first ones to the last cell's + 3.
        const int c0[3] = {i * kB, j * kB, k * kB};
        int blo[3], bhi[3];
        for (int a = 0; a < 3; ++a)
        {
          const int last = std::min (fine.cells[a], c0[a] + kB) - 1 + 3;
          blo[a] = c0[a] / SplineLevel::kBrick;
          bhi[a] = last / SplineLevel::kBrick;
        }
        for (int x = blo[0]; x <= bhi[0]; ++x)
          for (int y = blo[1]; y <= bhi[1]; ++y)
            for (int z = blo[2]; z <= bhi[2]; ++z)
              wanted[(static_cast<std::size_t> (x) * fine.bricks[1] + y) * fine.bricks[2] + z] = 1;
      }
  storeBricks (fine, wanted);
  return active;
}

bool
subdivideInto (const SplineLevel& coarse, SplineLevel& fine)
{
  // One coefficient range per fine block (or the whole box), exact refinement
  // c'_{2j-1} = (c_{j-1} + 6 c_j + c_{j+1}) / 8, c'_{2j} = (c_j + c_{j+1}) / 2 along each axis.
  auto range = [&] (const int lo[3], const int hi[3]) {
    Mat1D r[3];
    int clo[3], chi[3];
    for (int a = 0; a < 3; ++a)
    {
      // fine k reads coarse (k + 1) / 2 - 1 .. (k + 1) / 2 + 1 (odd k), k / 2 .. k / 2 + 1 (even k)
      clo[a] = lo[a] / 2;
      chi[a] = std::min (coarse.size (a) - 1, (hi[a] + 1) / 2 + 1);
      r[a] = subdivisionRows (lo[a], hi[a], clo[a], chi[a]);
    }
    const Dims d {r[0].cols, r[1].cols, r[2].cols};
    std::vector<double> local (count (d)), out;
    bool ok = true;
    std::size_t q = 0;
    for (int i = clo[0]; i <= chi[0]; ++i)
      for (int j = clo[1]; j <= chi[1]; ++j)
        for (int k = clo[2]; k <= chi[2]; ++k)
        {
          const std::int64_t idx = coarse.index (i, j, k);
          ok = ok && idx >= 0;
          local[q++] = idx >= 0 ? coarse.coef[static_cast<std::size_t> (idx)] : 0.0;
        }
    Dims od;
    applyKron (r[0], r[1], r[2], local, d, out, od);
    q = 0;
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k)
          fine.coef[static_cast<std::size_t> (fine.index (i, j, k))] = out[q++];
    return ok;
  };
  if (fine.block_active.empty ())
  {
    const int lo[3] = {0, 0, 0};
    const int hi[3] = {fine.size (0) - 1, fine.size (1) - 1, fine.size (2) - 1};
    return range (lo, hi);
  }
  // Blocks of one colour (parity of the block coordinates) share no coefficient: in parallel.
  std::vector<std::array<int, 3>> by_colour[8];
  for (int i = 0; i < fine.blocks[0]; ++i)
    for (int j = 0; j < fine.blocks[1]; ++j)
      for (int k = 0; k < fine.blocks[2]; ++k)
        if (fine.block_active[fine.blockIndex (i, j, k)])
          by_colour[(i & 1) | ((j & 1) << 1) | ((k & 1) << 2)].push_back ({i, j, k});
  std::vector<char> ok_block;
  bool ok = true;
  for (const auto& list : by_colour)
  {
    ok_block.assign (list.size (), 1);
    parallelFor (static_cast<long> (list.size ()), [&] (long n) {
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = list[n][a] * SplineLevel::kBlock;
        hi[a] = std::min (fine.cells[a], lo[a] + SplineLevel::kBlock) - 1 + 3;
      }
      ok_block[n] = range (lo, hi);
    }, 1);
    ok = ok && std::all_of (ok_block.begin (), ok_block.end (), [] (char c) { return c != 0; });
  }
  return ok;
}

openvdb::FloatGrid::Ptr
sampleZeroSet (const HierarchicalBSpline& spline, int top, double voxel, double band)
{
  using openvdb::Coord;
  using openvdb::FloatGrid;
  const SplineLevel& s0 = spline.levels.front ();
  const float fb = static_cast<float> (band);
  int first[3], last[3];
  for (int a = 0; a < 3; ++a)
  {
    first[a] = static_cast<int> (std::ceil (s0.origin[a] / voxel));
    last[a] = static_cast<int> (std::floor ((s0.origin[a] + s0.cells[a] * s0.h) / voxel));
  }
  auto on_face = [&] (const Coord& c) {
    for (int a = 0; a < 3; ++a)
      if (c[a] == first[a] || c[a] == last[a])
        return true;
    return false;
  };
  auto make_grid = [&] {
    FloatGrid::Ptr g = FloatGrid::create (fb);
    g->setTransform (openvdb::math::Transform::createLinearTransform (voxel));
    g->setGridClass (openvdb::GRID_LEVEL_SET);
    return g;
  };

  // Stage 1: f at the voxels of every leaf cell (covered by its level, not by the next up to
  // top) whose 64 coefficients change sign (f is within their range on the cell: the B-spline's
  // convex hull), or that touches the box with a negative one (the box's faces are forced
  // outside). The voxels of a cell are those in [cell start, cell end), the last cell's end
  // included.
  tbb::enumerable_thread_specific<FloatGrid::Ptr> values_local ([&] { return make_grid (); });
  for (int m = 0; m <= top; ++m)
  {
    const SplineLevel& s = spline.levels[m];
    const SplineLevel* next = m < top ? &spline.levels[m + 1] : nullptr;
    if (next && next->block_active.empty ())
      continue; // the next level covers everything
    std::vector<std::array<int, 3>> blocks;
    for (int i = 0; i < s.blocks[0]; ++i)
      for (int j = 0; j < s.blocks[1]; ++j)
        for (int k = 0; k < s.blocks[2]; ++k)
          if (s.block_active.empty () || s.block_active[s.blockIndex (i, j, k)])
            blocks.push_back ({i, j, k});
    parallelFor (static_cast<long> (blocks.size ()), [&] (long n) {
      FloatGrid::Ptr& g = values_local.local ();
      auto acc = g->getAccessor ();
      double c[4][4][4];
      std::vector<double> wx, wy, wz;
      const int kB = SplineLevel::kBlock;
      for (int i = blocks[n][0] * kB; i < std::min (s.cells[0], (blocks[n][0] + 1) * kB); ++i)
        for (int j = blocks[n][1] * kB; j < std::min (s.cells[1], (blocks[n][1] + 1) * kB); ++j)
          for (int k = blocks[n][2] * kB; k < std::min (s.cells[2], (blocks[n][2] + 1) * kB); ++k)
          {
            if (next && next->coversCell (2 * i, 2 * j, 2 * k))
              continue;
            double lo = std::numeric_limits<double>::infinity (), hi = -lo;
            for (int a = 0; a < 4; ++a)
              for (int b = 0; b < 4; ++b)
                for (int e = 0; e < 4; ++e)
                {
                  const double v = s.coef[static_cast<std::size_t> (s.index (i + a, j + b, k + e))];
                  c[a][b][e] = v;
                  lo = std::min (lo, v);
                  hi = std::max (hi, v);
                }
            const int cell[3] = {i, j, k};
            bool boundary = false;
            for (int a = 0; a < 3; ++a)
              boundary = boundary || cell[a] == 0 || cell[a] == s.cells[a] - 1;
            if (!((lo <= 0.0 && hi >= 0.0) || (boundary && lo < 0.0)))
              continue;
            // Voxel rows along each axis and their basis weights in the cell.
            int g0[3], g1[3];
            std::vector<double>* w[3] = {&wx, &wy, &wz};
            for (int a = 0; a < 3; ++a)
            {
              const double start = s.origin[a] + cell[a] * s.h;
              g0[a] = std::max (first[a], static_cast<int> (std::ceil (start / voxel - 1e-9)));
              g1[a] = cell[a] == s.cells[a] - 1 ? last[a] : static_cast<int> (std::ceil ((start + s.h) / voxel - 1e-9)) - 1;
              g1[a] = std::min (g1[a], last[a]);
              w[a]->clear ();
              for (int v = g0[a]; v <= g1[a]; ++v)
              {
                double b4[4];
                basisValues (std::clamp ((v * voxel - start) / s.h, 0.0, 1.0), b4);
                w[a]->insert (w[a]->end (), b4, b4 + 4);
              }
            }
            for (int x = g0[0]; x <= g1[0]; ++x)
            {
              const double* bx = &wx[4 * (x - g0[0])];
              double cx[4][4];
              for (int b = 0; b < 4; ++b)
                for (int e = 0; e < 4; ++e)
                  cx[b][e] = bx[0] * c[0][b][e] + bx[1] * c[1][b][e] + bx[2] * c[2][b][e] + bx[3] * c[3][b][e];
              for (int y = g0[1]; y <= g1[1]; ++y)
              {
                const double* by = &wy[4 * (y - g0[1])];
                double cy[4];
                for (int e = 0; e < 4; ++e)
                  cy[e] = by[0] * cx[0][e] + by[1] * cx[1][e] + by[2] * cx[2][e] + by[3] * cx[3][e];
                for (int z = g0[2]; z <= g1[2]; ++z)
                {
                  const double* bz = &wz[4 * (z - g0[2])];
                  const Coord q (x, y, z);
                  const double f = bz[0] * cy[0] + bz[1] * cy[1] + bz[2] * cy[2] + bz[3] * cy[3];
                  acc.setValue (q, on_face (q) ? fb : static_cast<float> (f));
                }
              }
            }
          }
    }, 1);
  }
  FloatGrid::Ptr values = make_grid ();
  for (FloatGrid::Ptr& g : values_local)
    values->tree ().merge (g->tree (), openvdb::MERGE_ACTIVE_STATES);

  // Stage 2: the band. A voxel is kept when |f| < band or f changes sign towards one of its six
  // neighbours, and then both are kept (a steep f can jump over the band between two samples; a
  // crossing seen from one side only would leave the flood fill inconsistent and the mesh open).
  // A neighbour that stage 1 did not sample lies in a cell without a zero: f there is evaluated.
  tbb::enumerable_thread_specific<FloatGrid::Ptr> band_local ([&] { return make_grid (); });
  openvdb::tree::LeafManager<const openvdb::FloatTree> leaves (values->tree ());
  leaves.foreach ([&] (const openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
    FloatGrid::Ptr& g = band_local.local ();
    auto out = g->getAccessor ();
    openvdb::FloatGrid::ConstAccessor in = values->getConstAccessor ();
    static const Coord kSteps[6] = {Coord (1, 0, 0), Coord (-1, 0, 0), Coord (0, 1, 0),
                                    Coord (0, -1, 0), Coord (0, 0, 1), Coord (0, 0, -1)};
    for (auto it = leaf.cbeginValueOn (); it; ++it)
    {
      const Coord p = it.getCoord ();
      const float v = *it;
      const bool neg = v < 0.0f;
      bool keep = std::abs (v) < fb;
      for (const Coord& step : kSteps)
      {
        const Coord q = p + step;
        bool inside = true;
        for (int a = 0; a < 3; ++a)
          inside = inside && q[a] >= first[a] && q[a] <= last[a];
        if (!inside)
          continue;
        float w;
        const bool sampled = in.probeValue (q, w);
        if (!sampled)
          w = on_face (q) ? fb
                          : static_cast<float> (spline.evaluate (Eigen::Vector3d (q[0] * voxel, q[1] * voxel, q[2] * voxel), nullptr, top));
        if ((w < 0.0f) != neg)
        {
          keep = true;
          if (!sampled)
            out.setValue (q, std::clamp (w, -fb, fb));
        }
      }
      if (keep)
        out.setValue (p, std::clamp (v, -fb, fb));
    }
  });
  FloatGrid::Ptr grid = make_grid ();
  for (FloatGrid::Ptr& g : band_local)
    grid->tree ().merge (g->tree (), openvdb::MERGE_ACTIVE_STATES);
  openvdb::tools::signedFloodFill (grid->tree ());
  return grid;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
