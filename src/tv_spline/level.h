// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: one level of the split Bregman fit (stencils, blocks, Kronecker apply, PCG, shrink) (private to the numerics library).
#pragma once

#include <pcl_ext/tv_spline/solver.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/solvers/pcg.h>
#include "tv_spline/basis.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

// ---- one level of the fit ---------------------------------------------------------------------

/// Value and derivative rows of the 1-D basis at the two Gauss points of every cell.
inline void
gaussMatrices (int cells, double h, Mat1D& e0, Mat1D& e1)
{
  const double g[2] = {0.5 - 0.5 / std::sqrt (3.0), 0.5 + 0.5 / std::sqrt (3.0)};
  e0 = Mat1D ();
  e1 = Mat1D ();
  e0.cols = e1.cols = cells + 3;
  for (int i = 0; i < cells; ++i)
    for (double t : g)
    {
      double b[4], db[4];
      basisValues (t, b);
      basisDerivatives (t, db);
      for (int k = 0; k < 4; ++k)
      {
        e0.add (i + k, b[k]);
        e1.add (i + k, db[k] / h);
      }
      e0.endRow ();
      e1.endRow ();
    }
}

/// The basis functions of one point: first coefficient per axis, values and derivatives.
struct Stencil
{
  int base[3];
  double w[3][4];
  double d[3][4];
};

class Level
{
public:
  /// Solves on the blocks \a s covers (one block of the whole box when s.block_active is empty);
  /// the other coefficients stored in \a s stay fixed. Every point must lie in a covered cell, and
  /// \a s must store the coefficients of every covered block (chooseActiveBlocks, subdivideInto).
  /// \a data_count > 0: the data terms are divided by it instead of by the number of points (a
  /// refinement level fits the samples of its cells only, weighted as in a fit of all of them).
  Level (const SplineLevel& s, const std::vector<Eigen::Vector3d>& points,
         const std::vector<Eigen::Vector3d>& normals, const TVSplineParameters& p, double alpha,
         double lambda, double data_count = 0.0)
    : s_ (s), p_ (p), n_ (points.size ()),
      norm_ (data_count > 0.0 ? data_count : static_cast<double> (points.size ())), alpha_ (alpha)
  {
    // (h^3 / 8) / |Omega| with Omega the whole box, active or not: energies compare across levels.
    w_hat_ = 1.0 / (8.0 * static_cast<double> (s.cells[0]) * s.cells[1] * s.cells[2]);
    lambda_ = lambda;
    mu_ = p.mu_factor * lambda;
    beta_ = kBeta;

    normals_ = &normals;
    inv_h_ = 1.0 / s.h;
    groupPoints (points);
    buildDenseCells ();

    // Right side of the data part, 2 g = (2 alpha / N) sum D^T n, and the Jacobi diagonal.
    data_rhs_.assign (s.coef.size (), 0.0);
    diag_.assign (s.coef.size (), 0.0);
    forCellsDisjoint ([&] (const DataCell& cell) {
      for (int q = cell.first; q < cell.first + cell.count; ++q)
      {
        const Eigen::Vector3d& nrm = normals[order_[q]];
        forEach (stencil (cell, q), [&] (std::size_t idx, double b, double dx, double dy, double dz) {
          data_rhs_[idx] += 2.0 * alpha_ / norm_ * (dx * nrm.x () + dy * nrm.y () + dz * nrm.z ());
          diag_[idx] += 2.0 / norm_ * (b * b + alpha_ * (dx * dx + dy * dy + dz * dz));
        });
      }
    });
    buildBlocks ();
    // TV (and conditioning) part of the Jacobi diagonal, block by block.
    for (const Block& bl : blocks_)
    {
      const Axis* ax[3] = {&axis (bl.nc[0]), &axis (bl.nc[1]), &axis (bl.nc[2])};
      for (int i = 0; i < bl.nc[0] + 3; ++i)
        for (int j = 0; j < bl.nc[1] + 3; ++j)
          for (int k = 0; k < bl.nc[2] + 3; ++k)
          {
            const double t = ax[0]->stiff.diagonal (i) * ax[1]->mass.diagonal (j) * ax[2]->mass.diagonal (k) +
                             ax[0]->mass.diagonal (i) * ax[1]->stiff.diagonal (j) * ax[2]->mass.diagonal (k) +
                             ax[0]->mass.diagonal (i) * ax[1]->mass.diagonal (j) * ax[2]->stiff.diagonal (k);
            diag_[at (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2] + k)] += (mu_ + beta_) * w_hat_ * t;
          }
    }
  }

  /// Fraction of the cells the level solves on (1 for the whole box).
  double activeFraction () const { return active_fraction_; }

  /// Split Bregman from the coefficients in \a c (warm start); records statistics.
  Status solve (std::vector<double>& c, int max_iterations, TVSplineLevelStatistics& stats,
                const std::function<bool (double)>& progress)
  {
    const std::size_t q = gauss_count_;
    std::vector<float> b[3], r[3];
    // d = shrink(G c), b = 0: the warm start's own split.
    for (int a = 0; a < 3; ++a)
    {
      b[a].assign (q, 0.0f);
      r[a].assign (q, 0.0f);
    }
    gradientShrink (c, b, r);
    std::vector<double> rhs, prev;
    for (int it = 0; it < max_iterations; ++it)
    {
      if (progress && !progress (static_cast<double> (it) / max_iterations))
        return Status::failure ("cancelled");
      // rhs = 2 g + mu w G^T (d - b)
      rhs = data_rhs_;
      if (mu_ > 0.0)
      {
        std::vector<double> gt;
        gradientTranspose (r, gt);
        for (std::size_t i = 0; i < rhs.size (); ++i)
          rhs[i] += mu_ * w_hat_ * gt[i];
      }
      prev = c;
      int iters = 0;
      double residual = 0.0;
      pcg (rhs, c, iters, residual);
      stats.solver_iterations += iters;
      stats.max_solver_residual = std::max (stats.max_solver_residual, residual);
      const double tv = gradientShrink (c, b, r);
      stats.energy.push_back (dataEnergy (c) + lambda_ * tv);
      double dc = 0.0, cn = 0.0;
      for (std::size_t i = 0; i < c.size (); ++i)
      {
        dc += (c[i] - prev[i]) * (c[i] - prev[i]);
        cn += c[i] * c[i];
      }
      stats.iterations = it + 1;
      stats.last_change = cn > 0.0 ? std::sqrt (dc / cn) : 0.0;
      if (!std::isfinite (stats.last_change))
        return Status::failure ("the split Bregman iteration diverged");
      if (stats.last_change < p_.tolerance || lambda_ == 0.0)
      {
        stats.converged = true;
        break;
      }
    }
    return Status::success ();
  }

  /// E(c) = (1/N) sum f^2 + (alpha/N) sum |grad f - n|^2 (without TV).
  double dataEnergy (const std::vector<double>& c) const
  {
    return detail::parallelSum<double> (static_cast<long> (cells_.size ()), 64, [&] (long b, long e) {
      double sum = 0.0;
      for (long ci = b; ci < e; ++ci)
      {
        const DataCell& cell = cells_[ci];
        Rows rows;
        rowsOf (cell.base, rows);
        double xl[64];
        gather (rows, c, xl);
        for (int q = cell.first; q < cell.first + cell.count; ++q)
        {
          Eigen::Vector3d g;
          const double f = evalLocal (stencil (cell, q), xl, g);
          sum += f * f + alpha_ * (g - (*normals_)[order_[q]]).squaredNorm ();
        }
      }
      return sum;
    }) / norm_;
  }

private:
  static constexpr double kBeta = 1e-6; ///< Dirichlet term int |grad f|^2 for conditioning only
  /// cells per block side at the sparse levels (>= 4: blocks of one colour are a block apart and
  /// share no coefficient)
  static constexpr int kBlock = SplineLevel::kBlock;

  /// Position of a stored coefficient in the level's vectors.
  std::size_t at (int i, int j, int k) const { return static_cast<std::size_t> (s_.index (i, j, k)); }

  /// Positions of coefficients (i, j, k .. k + 3): one run unless it crosses a brick.
  void zrow (int i, int j, int k, std::size_t* r) const
  {
    const std::size_t b = at (i, j, k);
    if (k % SplineLevel::kBrick <= SplineLevel::kBrick - 4)
      for (int t = 0; t < 4; ++t)
        r[t] = b + t;
    else
    {
      r[0] = b;
      for (int t = 1; t < 4; ++t)
        r[t] = at (i, j, k + t);
    }
  }

  /// The points of one cell of the level (order_[first .. first + count)) and its first
  /// coefficient per axis.
  struct DataCell
  {
    int base[3];
    int first, count;
    int dense; ///< slot of the cell's matrix in dense_ (units of kPacked), -1: point by point
  };

  /// Sorts the points by cell, cells in tiles of kTile x kTile cells across (x, y) (columns along
  /// z): tiles of one colour (the parities of the tile coordinates) share no coefficient, since
  /// a cell reaches 4 coefficients per axis (kTile + 3 <= 2 kTile). Within a tile the cells run
  /// in (x, y, z) order, so consecutive cells share coefficient rows.
  void groupPoints (const std::vector<Eigen::Vector3d>& points)
  {
    const int* cells = s_.cells.data ();
    const int tiles_y = (cells[1] + kTile - 1) / kTile;
    std::vector<std::uint64_t> key (n_);
    t_.resize (n_);
    for (std::size_t i = 0; i < n_; ++i)
    {
      int c[3];
      for (int a = 0; a < 3; ++a)
      {
        double t;
        c[a] = locate (points[i][a], s_.origin[a], s_.h, cells[a], t);
        t_[i][a] = static_cast<float> (t);
      }
      const std::uint64_t tile = static_cast<std::uint64_t> (c[0] / kTile) * tiles_y + c[1] / kTile;
      const std::uint64_t cell = (static_cast<std::uint64_t> (c[0]) * cells[1] + c[1]) * cells[2] + c[2];
      key[i] = tile * static_cast<std::uint64_t> (cells[0]) * cells[1] * cells[2] + cell;
    }
    order_.resize (n_);
    for (std::size_t i = 0; i < n_; ++i)
      order_[i] = static_cast<int> (i);
    std::sort (order_.begin (), order_.end (), [&] (int u, int v) { return key[u] < key[v]; });
    // t_ in the sorted order.
    std::vector<std::array<float, 3>> sorted (n_);
    for (std::size_t q = 0; q < n_; ++q)
      sorted[q] = t_[order_[q]];
    t_.swap (sorted);
    sorted = {};
    const std::uint64_t n_cells = static_cast<std::uint64_t> (cells[0]) * cells[1] * cells[2];
    cells_.clear ();
    std::vector<int> tile_first;
    std::vector<std::uint64_t> tile_id;
    for (std::size_t q = 0; q < n_;)
    {
      const std::uint64_t k = key[order_[q]];
      std::size_t e = q + 1;
      while (e < n_ && key[order_[e]] == k)
        ++e;
      const std::uint64_t tile = k / n_cells, cell = k % n_cells;
      if (tile_id.empty () || tile_id.back () != tile)
      {
        tile_id.push_back (tile);
        tile_first.push_back (static_cast<int> (cells_.size ()));
      }
      DataCell dc;
      dc.base[2] = static_cast<int> (cell % cells[2]);
      dc.base[1] = static_cast<int> ((cell / cells[2]) % cells[1]);
      dc.base[0] = static_cast<int> (cell / (static_cast<std::uint64_t> (cells[2]) * cells[1]));
      dc.first = static_cast<int> (q);
      dc.count = static_cast<int> (e - q);
      dc.dense = -1;
      cells_.push_back (dc);
      q = e;
    }
    tile_first.push_back (static_cast<int> (cells_.size ()));
    for (auto& list : tiles_by_colour_)
      list.clear ();
    for (std::size_t t = 0; t + 1 < tile_first.size (); ++t)
    {
      const int tx = static_cast<int> (tile_id[t] / tiles_y), ty = static_cast<int> (tile_id[t] % tiles_y);
      tiles_by_colour_[(tx & 1) | ((ty & 1) << 1)].push_back ({tile_first[t], tile_first[t + 1]});
    }
  }

  /// The basis functions of the q-th point (in order_) of \a cell: values, derivatives in space.
  Stencil stencil (const DataCell& cell, int q) const
  {
    Stencil st;
    for (int a = 0; a < 3; ++a)
    {
      st.base[a] = cell.base[a];
      basisValues (t_[q][a], st.w[a]);
      basisDerivatives (t_[q][a], st.d[a]);
      for (double& v : st.d[a])
        v *= inv_h_;
    }
    return st;
  }

  template <typename F> void forEach (const Stencil& st, const F& f) const
  {
    for (int a = 0; a < 4; ++a)
      for (int bb = 0; bb < 4; ++bb)
      {
        std::size_t row[4];
        zrow (st.base[0] + a, st.base[1] + bb, st.base[2], row);
        const double wxy = st.w[0][a] * st.w[1][bb];
        const double dxy = st.d[0][a] * st.w[1][bb], xdy = st.w[0][a] * st.d[1][bb];
        for (int k = 0; k < 4; ++k)
          f (row[k], wxy * st.w[2][k], dxy * st.w[2][k], xdy * st.w[2][k], wxy * st.d[2][k]);
      }
  }

  /// Positions of a cell's 64 coefficients, rows (a, b) of four along z.
  struct Rows
  {
    std::size_t r[4][4][4];
  };
  void rowsOf (const int* base, Rows& rows) const
  {
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        zrow (base[0] + a, base[1] + b, base[2], rows.r[a][b]);
  }
  /// local[(a * 4 + b) * 4 + k] = c at rows.r[a][b][k].
  static void gather (const Rows& rows, const std::vector<double>& c, double* local)
  {
    const std::size_t* r = &rows.r[0][0][0];
    for (int i = 0; i < 64; ++i)
      local[i] = c[r[i]];
  }

  /// f and grad f at a point from its cell's 64 coefficients (gather), by sum factorisation
  /// (z, then y, then x: 190 products, not 450).
  static double evalLocal (const Stencil& st, const double* local, Eigen::Vector3d& g)
  {
    double f = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
    for (int a = 0; a < 4; ++a)
    {
      double t00 = 0.0, t10 = 0.0, t01 = 0.0;
      for (int b = 0; b < 4; ++b)
      {
        const double* row = local + (a * 4 + b) * 4;
        const double s0 = st.w[2][0] * row[0] + st.w[2][1] * row[1] + st.w[2][2] * row[2] + st.w[2][3] * row[3];
        const double s1 = st.d[2][0] * row[0] + st.d[2][1] * row[1] + st.d[2][2] * row[2] + st.d[2][3] * row[3];
        t00 += st.w[1][b] * s0;
        t10 += st.d[1][b] * s0;
        t01 += st.w[1][b] * s1;
      }
      f += st.w[0][a] * t00;
      gx += st.d[0][a] * t00;
      gy += st.w[0][a] * t10;
      gz += st.w[0][a] * t01;
    }
    g = Eigen::Vector3d (gx, gy, gz);
    return f;
  }

  /// local += cf * B + cg . D at the point's 64 coefficients (the transpose of evalLocal).
  static void scatterLocal (const Stencil& st, double cf, const Eigen::Vector3d& cg, double* local)
  {
    for (int a = 0; a < 4; ++a)
    {
      const double ax = cf * st.w[0][a] + cg.x () * st.d[0][a], bx = cg.y () * st.w[0][a], cx = cg.z () * st.w[0][a];
      for (int b = 0; b < 4; ++b)
      {
        double* row = local + (a * 4 + b) * 4;
        const double u = ax * st.w[1][b] + bx * st.d[1][b], v = cx * st.w[1][b];
        for (int k = 0; k < 4; ++k)
          row[k] += u * st.w[2][k] + v * st.d[2][k];
      }
    }
  }

  /// The data part of the operator of every cell with at least kDenseCellPoints points, as one
  /// symmetric 64 x 64 matrix (upper triangle, packed): (2 / N) sum over its points of
  /// B B^T + alpha (Dx Dx^T + Dy Dy^T + Dz Dz^T). A product with it costs what about 18 points
  /// cost one by one, its assembly what 37 applications of one point do; coarse levels hold up to
  /// hundreds of points a cell (clean elephant at 16 cells: 100 on average).
  void buildDenseCells ()
  {
    std::vector<int> dense;
    for (std::size_t ci = 0; ci < cells_.size (); ++ci)
      if (cells_[ci].count >= kDenseCellPoints)
        dense.push_back (static_cast<int> (ci));
    // Within kDenseBaseBytes + kDenseBytesPerPoint a point of the level, the fullest cells first
    // (they gain most): 10^7 points at 128 cells would otherwise hold ~50 000 of them, 0.8 GB.
    const std::size_t budget = static_cast<std::size_t> (kDenseBaseBytes + kDenseBytesPerPoint * static_cast<double> (n_)) /
                               (kPacked * sizeof (double));
    if (dense.size () > budget)
    {
      std::nth_element (dense.begin (), dense.begin () + static_cast<long> (budget), dense.end (),
                        [&] (int u, int v) { return cells_[u].count > cells_[v].count; });
      dense.resize (budget);
      std::sort (dense.begin (), dense.end ());
    }
    for (std::size_t di = 0; di < dense.size (); ++di)
      cells_[dense[di]].dense = static_cast<int> (di);
    dense_.assign (dense.size () * kPacked, 0.0);
    const double sb = 2.0 / norm_, sd = 2.0 * alpha_ / norm_;
    detail::parallelFor (static_cast<long> (dense.size ()), [&] (long di) {
      const DataCell& cell = cells_[dense[di]];
      double* h = dense_.data () + static_cast<std::size_t> (di) * kPacked;
      double v[4][64];
      for (int q = cell.first; q < cell.first + cell.count; ++q)
      {
        const Stencil st = stencil (cell, q);
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b)
            for (int k = 0; k < 4; ++k)
            {
              const int i = (a * 4 + b) * 4 + k;
              v[0][i] = st.w[0][a] * st.w[1][b] * st.w[2][k];
              v[1][i] = st.d[0][a] * st.w[1][b] * st.w[2][k];
              v[2][i] = st.w[0][a] * st.d[1][b] * st.w[2][k];
              v[3][i] = st.w[0][a] * st.w[1][b] * st.d[2][k];
            }
        std::size_t e = 0;
        for (int i = 0; i < 64; ++i)
        {
          const double b0 = sb * v[0][i], b1 = sd * v[1][i], b2 = sd * v[2][i], b3 = sd * v[3][i];
          for (int j = i; j < 64; ++j)
            h[e++] += b0 * v[0][j] + b1 * v[1][j] + b2 * v[2][j] + b3 * v[3][j];
        }
      }
    }, 1);
  }

  /// local_y += H local_x with a cell's packed symmetric matrix.
  static void denseProduct (const double* h, const double* x, double* y)
  {
    for (int i = 0; i < 64; ++i)
    {
      double acc = h[0] * x[i];
      const double xi = x[i];
      for (int j = i + 1; j < 64; ++j)
      {
        acc += h[j - i] * x[j];
        y[j] += h[j - i] * xi;
      }
      y[i] += acc;
      h += 64 - i;
    }
  }

  /// body(cell) for every cell with points, tiles of one colour in parallel (no write conflicts).
  template <typename F> void forCellsDisjoint (const F& body) const
  {
    for (const auto& list : tiles_by_colour_)
      detail::parallelFor (static_cast<long> (list.size ()), [&] (long t) {
        for (int ci = list[t].first; ci < list[t].second; ++ci)
          body (cells_[ci]);
      }, 1);
  }

  /// y = A x = 2 H x + (mu + beta) w sum_d (kron) x for the level's energy. Only the coefficients
  /// of the blocks (touched_list_) are written: \a y must be zero elsewhere (it is when apply()
  /// is the only writer, as for the solver's scratch).
  void apply (const std::vector<double>& x, std::vector<double>& y) const
  {
    if (y.size () != x.size ())
      y.assign (x.size (), 0.0);
    else
      detail::parallelFor (static_cast<long> (touched_list_.size ()), [&] (long i) { y[touched_list_[i]] = 0.0; });
    const double k = (mu_ + beta_) * w_hat_;
    // TV part per block: S (x) M (x) M + M (x) S (x) M + M (x) M (x) S, sharing the z pass.
    forBlocks ([&] (const Block& bl, Scratch& w) {
      extract (bl, x, w.local);
      const Axis& ax = axis (bl.nc[0]);
      const Axis& ay = axis (bl.nc[1]);
      const Axis& az = axis (bl.nc[2]);
      const Dims d {bl.nc[0] + 3, bl.nc[1] + 3, bl.nc[2] + 3};
      Dims od, da, db;
      applyAxis (az.mass, 2, w.local, d, w.t[0], da);
      applyAxis (az.stiff, 2, w.local, d, w.t[1], da);
      applyAxis (ay.mass, 1, w.t[0], da, w.t[2], db);
      applyAxis (ay.stiff, 1, w.t[0], da, w.t[3], db);
      applyAxis (ay.mass, 1, w.t[1], da, w.t[4], db);
      applyAxis (ax.stiff, 0, w.t[2], db, w.t[5], od);
      applyAxis (ax.mass, 0, w.t[3], db, w.t[6], od);
      applyAxis (ax.mass, 0, w.t[4], db, w.t[7], od);
      for (std::size_t i = 0; i < w.t[5].size (); ++i)
        w.t[5][i] = k * (w.t[5][i] + w.t[6][i] + w.t[7][i]);
      scatterAdd (bl, w.t[5], y);
    });
    // Data part, 2 H x, cell by cell: the cell's coefficients gathered once for its points.
    const double cf = 2.0 / norm_, cg = 2.0 * alpha_ / norm_;
    forCellsDisjoint ([&] (const DataCell& cell) {
      Rows rows;
      rowsOf (cell.base, rows);
      double xl[64], yl[64] = {};
      gather (rows, x, xl);
      if (cell.dense >= 0)
        denseProduct (dense_.data () + static_cast<std::size_t> (cell.dense) * kPacked, xl, yl);
      else
        for (int q = cell.first; q < cell.first + cell.count; ++q)
        {
          const Stencil st = stencil (cell, q);
          Eigen::Vector3d g;
          const double f = evalLocal (st, xl, g);
          scatterLocal (st, cf * f, cg * g, yl);
        }
      const std::size_t* r = &rows.r[0][0][0];
      for (int i = 0; i < 64; ++i)
        y[r[i]] += yl[i];
    });
  }

  /// The level's normal equations restricted to the free coefficients, as the operator of
  /// conjugateGradient (solvers/pcg.h); the fixed coefficients keep their values in \a x_full.
  struct FreeOperator
  {
    const Level& level;
    const std::vector<double>& b;
    const std::vector<double>& x_full;

    long size () const { return static_cast<long> (level.free_list_.size ()); }
    double rhsSquaredNorm () const
    {
      return detail::parallelSum<double> (size (), 8192, [&] (long s, long e) {
        double acc = 0.0;
        for (long k = s; k < e; ++k)
          acc += b[level.free_list_[k]] * b[level.free_list_[k]];
        return acc;
      });
    }
    /// r = b - A x over the free coefficients, A applied to the full vector (fixed ones included).
    void residual (const std::vector<double>& x_free, std::vector<double>& r) const
    {
      std::vector<double> full = x_full;
      detail::parallelFor (size (), [&] (long k) { full[level.free_list_[k]] = x_free[k]; });
      level.apply (full, level.yfull_);
      detail::parallelFor (size (), [&] (long k) {
        const std::size_t i = level.free_list_[k];
        r[k] = b[i] - level.yfull_[i];
      });
    }
    double applyAndDot (const std::vector<double>& p, std::vector<double>& q) const
    {
      detail::parallelFor (size (), [&] (long k) { level.xfull_[level.free_list_[k]] = p[k]; });
      level.apply (level.xfull_, level.yfull_);
      detail::parallelFor (size (), [&] (long k) { q[k] = level.yfull_[level.free_list_[k]]; });
      return detail::parallelSum<double> (size (), 8192, [&] (long s, long e) {
        double acc = 0.0;
        for (long k = s; k < e; ++k)
          acc += p[k] * q[k];
        return acc;
      });
    }
    double inverseDiagonal (long k) const { return 1.0 / level.diag_[level.free_list_[k]]; }
  };

  /// Jacobi PCG on the free coefficients only (the fixed ones keep x).
  void pcg (const std::vector<double>& b, std::vector<double>& x, int& iterations, double& residual) const
  {
    const long nf = static_cast<long> (free_list_.size ());
    if (xfull_.size () != x.size ())
      xfull_.assign (x.size (), 0.0); // zero off the free coefficients, for good
    std::vector<double> x_free (nf);
    detail::parallelFor (nf, [&] (long k) { x_free[k] = x[free_list_[k]]; });
    PCGOptions options;
    options.tolerance = p_.solver_tolerance;
    options.max_iterations = p_.solver_max_iterations;
    // At least one iteration: a warm start already within the tolerance would otherwise leave c
    // unchanged and end the split Bregman loop on a false "converged".
    options.min_iterations = 1;
    options.grain = 8192;
    const PCGReport report = conjugateGradient (FreeOperator {*this, b, x}, x_free, options);
    detail::parallelFor (nf, [&] (long k) { x[free_list_[k]] = x_free[k]; });
    iterations = report.iterations;
    residual = report.relative_residual;
  }

  /// g = grad f at the Gauss points of each block (not stored); s = g + b; d = shrink(s, lambda / mu);
  /// b = s - d; r = d - b, block after block. Returns TV(f) = w sum |g| (the g of \a c).
  double gradientShrink (const std::vector<double>& c, std::vector<float>* b, std::vector<float>* r) const
  {
    const double thr = mu_ > 0.0 ? lambda_ / mu_ : 0.0;
    const double sum = detail::parallelSum<double> (static_cast<long> (blocks_.size ()), 1, [&] (long first, long end) {
      double acc = 0.0;
      for (long bi = first; bi < end; ++bi)
      {
        const Block& bl = blocks_[bi];
        Scratch& w = scratch ();
        extract (bl, c, w.local);
        const Axis* ax[3] = {&axis (bl.nc[0]), &axis (bl.nc[1]), &axis (bl.nc[2])};
        const Dims d {bl.nc[0] + 3, bl.nc[1] + 3, bl.nc[2] + 3};
        Dims od;
        for (int a = 0; a < 3; ++a)
          applyKron (a == 0 ? ax[0]->e1 : ax[0]->e0, a == 1 ? ax[1]->e1 : ax[1]->e0, a == 2 ? ax[2]->e1 : ax[2]->e0,
                     w.local, d, w.grad[a], od, w.t[0], w.t[1]);
        const std::size_t nq = w.grad[0].size ();
        for (std::size_t k = 0; k < nq; ++k)
        {
          const std::size_t i = bl.gauss_offset + k;
          const Eigen::Vector3d g (w.grad[0][k], w.grad[1][k], w.grad[2][k]);
          acc += g.norm ();
          const Eigen::Vector3d sv (g.x () + b[0][i], g.y () + b[1][i], g.z () + b[2][i]);
          const double sn = sv.norm ();
          const Eigen::Vector3d dv = sn > thr ? Eigen::Vector3d (sv * ((sn - thr) / sn)) : Eigen::Vector3d::Zero ();
          const Eigen::Vector3d bn = sv - dv;
          for (int a = 0; a < 3; ++a)
          {
            b[a][i] = static_cast<float> (bn[a]);
            r[a][i] = static_cast<float> (dv[a] - bn[a]);
          }
        }
      }
      return acc;
    });
    return w_hat_ * sum;
  }

  /// out = G^T v (v block after block, as gradientShrink leaves b and r).
  void gradientTranspose (const std::vector<float>* v, std::vector<double>& out) const
  {
    out.assign (s_.coef.size (), 0.0);
    forBlocks ([&] (const Block& bl, Scratch& w) {
      const Axis* ax[3] = {&axis (bl.nc[0]), &axis (bl.nc[1]), &axis (bl.nc[2])};
      const Dims dq {2 * bl.nc[0], 2 * bl.nc[1], 2 * bl.nc[2]};
      const std::size_t nq = count (dq);
      Dims od;
      for (int a = 0; a < 3; ++a)
      {
        w.vq.assign (v[a].begin () + bl.gauss_offset, v[a].begin () + bl.gauss_offset + nq);
        applyKron (a == 0 ? ax[0]->e1t : ax[0]->e0t, a == 1 ? ax[1]->e1t : ax[1]->e0t,
                   a == 2 ? ax[2]->e1t : ax[2]->e0t, w.vq, dq, w.t[2 + a], od, w.t[0], w.t[1]);
      }
      for (std::size_t i = 0; i < w.t[2].size (); ++i)
        w.t[2][i] += w.t[3][i] + w.t[4][i];
      scatterAdd (bl, w.t[2], out);
    });
  }

  const SplineLevel& s_;
  const TVSplineParameters& p_;
  std::size_t n_;
  double norm_; ///< the data terms' divisor (N)
  double alpha_;
  const std::vector<Eigen::Vector3d>* normals_ = nullptr;
  double w_hat_ = 0.0, lambda_ = 0.0, mu_ = 0.0, beta_ = 0.0;
  double inv_h_ = 1.0; ///< 1 / cell size
  /// 1-D Gauss, mass and stiffness matrices of a run of nc cells (the same for every run of nc
  /// cells: the knots are uniform).
  struct Axis
  {
    Mat1D e0, e1, e0t, e1t, mass, stiff;
  };
  std::map<int, Axis> axes_;
  const Axis& axis (int nc) const { return axes_.at (nc); }
  /// A box of cells the level solves on: first cell, cells per axis, where its Gauss values start.
  struct Block
  {
    int c0[3];
    int nc[3];
    int colour;            ///< parity of the block coordinates: blocks of one colour share no coefficient
    std::size_t gauss_offset;
  };
  std::vector<Block> blocks_;
  std::vector<int> by_colour_[8];
  std::size_t gauss_count_ = 0;
  /// Coefficients the level solves for (the others keep their subdivided values; the solver's
  /// vectors run over these only).
  std::vector<std::size_t> free_list_;
  std::vector<std::size_t> touched_list_; ///< coefficients of the blocks (what apply() writes)
  mutable std::vector<double> xfull_, yfull_; ///< the solver's full-size scratch
  double active_fraction_ = 1.0;
  struct Scratch
  {
    std::vector<double> local, t[8];
    std::vector<float> vq;
    std::vector<double> grad[3];
  };
  mutable tbb::enumerable_thread_specific<Scratch> scratch_;
  Scratch& scratch () const { return scratch_.local (); }

  template <typename F> void forBlocks (const F& body) const
  {
    for (const auto& list : by_colour_)
      detail::parallelFor (static_cast<long> (list.size ()), [&] (long i) { body (blocks_[list[i]], scratch ()); }, 1);
  }

  void extract (const Block& bl, const std::vector<double>& x, std::vector<double>& local) const
  {
    const int n1 = bl.nc[1] + 3, n2 = bl.nc[2] + 3;
    local.resize (static_cast<std::size_t> (bl.nc[0] + 3) * n1 * n2);
    std::size_t q = 0;
    for (int i = 0; i < bl.nc[0] + 3; ++i)
      for (int j = 0; j < n1; ++j)
        forRun (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2], n2, [&] (int, std::size_t idx) { local[q++] = x[idx]; });
  }

  void scatterAdd (const Block& bl, const std::vector<double>& local, std::vector<double>& y) const
  {
    const int n1 = bl.nc[1] + 3, n2 = bl.nc[2] + 3;
    std::size_t q = 0;
    for (int i = 0; i < bl.nc[0] + 3; ++i)
      for (int j = 0; j < n1; ++j)
        forRun (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2], n2, [&] (int, std::size_t idx) { y[idx] += local[q++]; });
  }

  /// body(t, position) for coefficients (i, j, k0 + t), t < n, brick run by brick run.
  template <typename F> void forRun (int i, int j, int k0, int n, const F& body) const
  {
    for (int t = 0; t < n;)
    {
      const int k = k0 + t;
      const std::size_t b = at (i, j, k);
      const int run = std::min (n - t, SplineLevel::kBrick - k % SplineLevel::kBrick);
      for (int u = 0; u < run; ++u)
        body (t + u, b + u);
      t += run;
    }
  }

  void buildBlocks ()
  {
    const int* cells = s_.cells.data ();
    const std::size_t n_cells = static_cast<std::size_t> (cells[0]) * cells[1] * cells[2];
    auto add_axis = [&] (int nc) {
      if (axes_.count (nc))
        return;
      Axis& a = axes_[nc];
      gaussMatrices (nc, s_.h, a.e0, a.e1);
      a.e0t = a.e0.transposed ();
      a.e1t = a.e1.transposed ();
      a.mass = a.e0.gram ();
      a.stiff = a.e1.gram ();
    };
    const bool whole = s_.block_active.empty ();
    if (whole)
    {
      blocks_.push_back (Block {{0, 0, 0}, {cells[0], cells[1], cells[2]}, 0, 0});
      for (int a = 0; a < 3; ++a)
        add_axis (cells[a]);
      active_fraction_ = 1.0;
    }
    else
    {
      std::size_t active_cells = 0;
      for (int bx = 0; bx < s_.blocks[0]; ++bx)
        for (int by = 0; by < s_.blocks[1]; ++by)
          for (int bz = 0; bz < s_.blocks[2]; ++bz)
          {
            if (!s_.block_active[s_.blockIndex (bx, by, bz)])
              continue;
            Block bl {{bx * kBlock, by * kBlock, bz * kBlock}, {0, 0, 0}, (bx & 1) | ((by & 1) << 1) | ((bz & 1) << 2), 0};
            for (int a = 0; a < 3; ++a)
            {
              bl.nc[a] = std::min (kBlock, cells[a] - bl.c0[a]);
              add_axis (bl.nc[a]);
            }
            active_cells += static_cast<std::size_t> (bl.nc[0]) * bl.nc[1] * bl.nc[2];
            blocks_.push_back (bl);
          }
      active_fraction_ = static_cast<double> (active_cells) / static_cast<double> (n_cells);
    }
    std::size_t offset = 0;
    for (std::size_t b = 0; b < blocks_.size (); ++b)
    {
      blocks_[b].gauss_offset = offset;
      offset += 8 * static_cast<std::size_t> (blocks_[b].nc[0]) * blocks_[b].nc[1] * blocks_[b].nc[2];
      by_colour_[blocks_[b].colour].push_back (static_cast<int> (b));
    }
    gauss_count_ = offset;
    // The coefficients the blocks reach (the solver's support) and the free ones among them: a
    // coefficient is free when every cell its basis function reaches (cells m-3 .. m) is covered,
    // so that f changes only where the level's energy sees it.
    std::vector<char> seen (s_.coef.size (), 0);
    free_list_.clear ();
    touched_list_.clear ();
    auto covered = [&] (int a, int m, int& lo, int& hi) {
      lo = std::max (0, m - 3) / kBlock;
      hi = std::min (cells[a] - 1, m) / kBlock;
    };
    for (const Block& bl : blocks_)
      for (int i = 0; i < bl.nc[0] + 3; ++i)
        for (int j = 0; j < bl.nc[1] + 3; ++j)
          forRun (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2], bl.nc[2] + 3, [&] (int t, std::size_t idx) {
            if (seen[idx])
              return;
            seen[idx] = 1;
            touched_list_.push_back (idx);
            bool ok = true;
            if (!whole)
            {
              const int m[3] = {bl.c0[0] + i, bl.c0[1] + j, bl.c0[2] + t};
              int lo[3], hi[3];
              for (int a = 0; a < 3; ++a)
                covered (a, m[a], lo[a], hi[a]);
              for (int x = lo[0]; x <= hi[0] && ok; ++x)
                for (int y = lo[1]; y <= hi[1] && ok; ++y)
                  for (int z = lo[2]; z <= hi[2] && ok; ++z)
                    ok = s_.block_active[s_.blockIndex (x, y, z)] != 0;
            }
            if (ok)
              free_list_.push_back (idx);
          });
    std::sort (free_list_.begin (), free_list_.end ());
    std::sort (touched_list_.begin (), touched_list_.end ());
  }

  /// cells per tile side across (x, y) for the data term's parallel scatter (>= 3; see groupPoints)
  static constexpr int kTile = 3;
  std::vector<int> order_;                 ///< point indices, cell by cell
  std::vector<std::array<float, 3>> t_;    ///< local coordinates in the cell of order_[q]
  std::vector<DataCell> cells_;            ///< the cells with points, tile by tile
  std::vector<std::pair<int, int>> tiles_by_colour_[4]; ///< cells_ ranges of the tiles, per colour
  /// points in a cell from which its data term is one assembled matrix (buildDenseCells)
  static constexpr int kDenseCellPoints = 32;
  /// memory of the level's cell matrices at most: 16 MB and 16 bytes a point (10^6 points: 32 MB)
  static constexpr double kDenseBaseBytes = 16e6;
  static constexpr double kDenseBytesPerPoint = 16.0;
  static constexpr int kPacked = 64 * 65 / 2; ///< entries of a packed symmetric 64 x 64 matrix
  std::vector<double> dense_;              ///< the cells' matrices, kPacked per dense cell
  std::vector<double> data_rhs_, diag_;
};

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
