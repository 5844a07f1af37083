// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: one level of the split Bregman fit (stencils, blocks, Kronecker apply, PCG, shrink) (private to the numerics library).
#pragma once

#include <pcl_ext/tv_spline/solver.h>

#include <pcl_ext/core/parallel.h>
#include <pcl_ext/solvers/pcg.h>
#include "tv_spline/basis.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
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
  /// \a active_margin < 0: the whole box (one block); otherwise blocks of kBlock^3 cells within
  /// active_margin cells of a cell holding a point, the other coefficients fixed.
  Level (const BSplineVolume& s, const std::vector<Eigen::Vector3d>& points,
         const std::vector<Eigen::Vector3d>& normals, const TVSplineParameters& p, double alpha,
         double lambda, int active_margin)
    : s_ (s), p_ (p), n_ (points.size ()), alpha_ (alpha)
  {
    dims_ = {s.size (0), s.size (1), s.size (2)};
    // (h^3 / 8) / |Omega| with Omega the whole box, active or not: energies compare across levels.
    w_hat_ = 1.0 / (8.0 * static_cast<double> (s.cells[0]) * s.cells[1] * s.cells[2]);
    lambda_ = lambda;
    mu_ = p.mu_factor * lambda;
    beta_ = kBeta;

    stencils_.resize (n_);
    for (std::size_t i = 0; i < n_; ++i)
    {
      Stencil& st = stencils_[i];
      for (int a = 0; a < 3; ++a)
      {
        double t;
        st.base[a] = locate (points[i][a], s.origin[a], s.h, s.cells[a], t);
        basisValues (t, st.w[a]);
        basisDerivatives (t, st.d[a]);
        for (double& v : st.d[a])
          v /= s.h;
      }
    }
    // Slabs of 4 cells along x: points of slabs two apart never share a coefficient.
    const int n_slabs = (s.cells[0] + 3) / 4;
    slabs_.assign (n_slabs, {});
    for (std::size_t i = 0; i < n_; ++i)
      slabs_[stencils_[i].base[0] / 4].push_back (static_cast<int> (i));
    // Within a slab, points in (y, z, x) cell order: consecutive points share coefficient rows
    // (the file order is arbitrary; measured 42 % of the fit in the data term before this).
    for (auto& slab : slabs_)
      std::sort (slab.begin (), slab.end (), [&] (int u, int v) {
        const Stencil& a = stencils_[u];
        const Stencil& b = stencils_[v];
        return std::tie (a.base[1], a.base[2], a.base[0]) < std::tie (b.base[1], b.base[2], b.base[0]);
      });

    // Right side of the data part, 2 g = (2 alpha / N) sum D^T n, and the Jacobi diagonal.
    data_rhs_.assign (s.numCoefficients (), 0.0);
    diag_.assign (s.numCoefficients (), 0.0);
    scatterPoints ([&] (std::size_t i, const Stencil& st, double* values) {
      (void) values;
      const Eigen::Vector3d& nrm = normals[i];
      forEach (st, [&] (std::size_t idx, double b, double dx, double dy, double dz) {
        data_rhs_[idx] += 2.0 * alpha_ / n_ * (dx * nrm.x () + dy * nrm.y () + dz * nrm.z ());
        diag_[idx] += 2.0 / n_ * (b * b + alpha_ * (dx * dx + dy * dy + dz * dz));
      });
    });
    buildBlocks (active_margin);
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
            diag_[s.index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2] + k)] += (mu_ + beta_) * w_hat_ * t;
          }
    }
    normals_ = &normals;
  }

  /// Fraction of the cells the level solves on (1 for the whole box).
  double activeFraction () const { return active_fraction_; }

  /// Split Bregman from the coefficients in \a c (warm start); records statistics.
  Status solve (std::vector<double>& c, int max_iterations, TVSplineLevelStatistics& stats,
                const std::function<bool (double)>& progress)
  {
    const std::size_t q = gauss_count_;
    std::vector<float> b[3], r[3];
    std::vector<float> g[3];
    gradientAtGauss (c, g);
    // d = shrink(G c), b = 0: the warm start's own split.
    for (int a = 0; a < 3; ++a)
    {
      b[a].assign (q, 0.0f);
      r[a].assign (q, 0.0f);
    }
    shrinkStep (g, b, r);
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
      gradientAtGauss (c, g);
      const double tv = tvOf (g);
      stats.energy.push_back (dataEnergy (c) + lambda_ * tv);
      shrinkStep (g, b, r);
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
    return detail::parallelSum<double> (static_cast<long> (n_), 1024, [&] (long b, long e) {
      double sum = 0.0;
      for (long i = b; i < e; ++i)
      {
        Eigen::Vector3d g;
        const double f = evalPoint (stencils_[i], c, g);
        sum += f * f + alpha_ * (g - (*normals_)[i]).squaredNorm ();
      }
      return sum;
    }) / static_cast<double> (n_);
  }

private:
  static constexpr double kBeta = 1e-6; ///< Dirichlet term int |grad f|^2 for conditioning only
  static constexpr int kBlock = 8;      ///< cells per block side at the sparse levels (>= 4: blocks of
                                        ///< one colour are a block apart and share no coefficient)

  template <typename F> void forEach (const Stencil& st, const F& f) const
  {
    for (int a = 0; a < 4; ++a)
      for (int bb = 0; bb < 4; ++bb)
      {
        const std::size_t row = s_.index (st.base[0] + a, st.base[1] + bb, st.base[2]);
        const double wxy = st.w[0][a] * st.w[1][bb];
        const double dxy = st.d[0][a] * st.w[1][bb], xdy = st.w[0][a] * st.d[1][bb];
        for (int k = 0; k < 4; ++k)
          f (row + k, wxy * st.w[2][k], dxy * st.w[2][k], xdy * st.w[2][k], wxy * st.d[2][k]);
      }
  }

  /// f and grad f at a point, by sum factorisation (z, then y, then x: 190 products, not 450).
  double evalPoint (const Stencil& st, const std::vector<double>& c, Eigen::Vector3d& g) const
  {
    double f = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
    for (int a = 0; a < 4; ++a)
    {
      double t00 = 0.0, t10 = 0.0, t01 = 0.0;
      for (int b = 0; b < 4; ++b)
      {
        const double* row = &c[s_.index (st.base[0] + a, st.base[1] + b, st.base[2])];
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

  /// y += cf * B + cg . D at the point's 64 coefficients (the transpose of evalPoint).
  void scatterPoint (const Stencil& st, double cf, const Eigen::Vector3d& cg, std::vector<double>& y) const
  {
    for (int a = 0; a < 4; ++a)
    {
      const double ax = cf * st.w[0][a] + cg.x () * st.d[0][a], bx = cg.y () * st.w[0][a], cx = cg.z () * st.w[0][a];
      for (int b = 0; b < 4; ++b)
      {
        double* row = &y[s_.index (st.base[0] + a, st.base[1] + b, st.base[2])];
        const double u = ax * st.w[1][b] + bx * st.d[1][b], v = cx * st.w[1][b];
        for (int k = 0; k < 4; ++k)
          row[k] += u * st.w[2][k] + v * st.d[2][k];
      }
    }
  }

  /// body(i, stencil, scratch) for every point, slabs two apart in parallel (no write conflicts).
  template <typename F> void scatterPoints (const F& body) const
  {
    for (int phase = 0; phase < 2; ++phase)
    {
      const long half = (static_cast<long> (slabs_.size ()) + 1 - phase) / 2;
      detail::parallelFor (half, [&] (long h) {
        const std::size_t sl = static_cast<std::size_t> (2 * h + phase);
        if (sl >= slabs_.size ())
          return;
        for (int i : slabs_[sl])
          body (static_cast<std::size_t> (i), stencils_[i], nullptr);
      }, 1);
    }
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
    // Data part, 2 H x.
    scatterPoints ([&] (std::size_t, const Stencil& st, double*) {
      Eigen::Vector3d g;
      const double f = evalPoint (st, x, g);
      scatterPoint (st, 2.0 / n_ * f, 2.0 * alpha_ / n_ * g, y);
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

  /// grad f at the Gauss points of the blocks, block after block in g[0..2].
  void gradientAtGauss (const std::vector<double>& c, std::vector<float>* g) const
  {
    for (int a = 0; a < 3; ++a)
      g[a].resize (gauss_count_);
    detail::parallelFor (static_cast<long> (blocks_.size ()), [&] (long bi) {
      const Block& bl = blocks_[bi];
      Scratch& w = scratch ();
      extract (bl, c, w.local);
      const Axis* ax[3] = {&axis (bl.nc[0]), &axis (bl.nc[1]), &axis (bl.nc[2])};
      const Dims d {bl.nc[0] + 3, bl.nc[1] + 3, bl.nc[2] + 3};
      Dims od;
      for (int a = 0; a < 3; ++a)
      {
        applyKron (a == 0 ? ax[0]->e1 : ax[0]->e0, a == 1 ? ax[1]->e1 : ax[1]->e0, a == 2 ? ax[2]->e1 : ax[2]->e0,
                   w.local, d, w.gauss, od, w.t[0], w.t[1]);
        std::copy (w.gauss.begin (), w.gauss.end (), g[a].begin () + bl.gauss_offset);
      }
    }, 1);
  }

  /// out = G^T v (v block after block as gradientAtGauss leaves it).
  void gradientTranspose (const std::vector<float>* v, std::vector<double>& out) const
  {
    out.assign (s_.numCoefficients (), 0.0);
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

  double tvOf (const std::vector<float>* g) const
  {
    return w_hat_ * detail::parallelSum<double> (static_cast<long> (g[0].size ()), 8192, [&] (long s, long e) {
      double acc = 0.0;
      for (long i = s; i < e; ++i)
        acc += std::sqrt (double (g[0][i]) * g[0][i] + double (g[1][i]) * g[1][i] + double (g[2][i]) * g[2][i]);
      return acc;
    });
  }

  /// s = G c + b; d = shrink(s, lambda / mu); b = s - d; r = d - b (r may alias g).
  void shrinkStep (const std::vector<float>* g, std::vector<float>* b, std::vector<float>* r) const
  {
    const double thr = mu_ > 0.0 ? lambda_ / mu_ : 0.0;
    detail::parallelFor (static_cast<long> (g[0].size ()), [&] (long i) {
      const Eigen::Vector3d s (g[0][i] + b[0][i], g[1][i] + b[1][i], g[2][i] + b[2][i]);
      const double sn = s.norm ();
      const Eigen::Vector3d d = sn > thr ? Eigen::Vector3d (s * ((sn - thr) / sn)) : Eigen::Vector3d::Zero ();
      const Eigen::Vector3d bn = s - d;
      for (int a = 0; a < 3; ++a)
      {
        b[a][i] = static_cast<float> (bn[a]);
        r[a][i] = static_cast<float> (d[a] - bn[a]);
      }
    });
  }

  const BSplineVolume& s_;
  const TVSplineParameters& p_;
  std::size_t n_;
  double alpha_;
  const std::vector<Eigen::Vector3d>* normals_ = nullptr;
  Dims dims_;
  double w_hat_ = 0.0, lambda_ = 0.0, mu_ = 0.0, beta_ = 0.0;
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
    std::vector<float> gauss, vq;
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
      {
        const double* src = &x[s_.index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2])];
        std::copy (src, src + n2, local.begin () + q);
        q += n2;
      }
  }

  void scatterAdd (const Block& bl, const std::vector<double>& local, std::vector<double>& y) const
  {
    const int n1 = bl.nc[1] + 3, n2 = bl.nc[2] + 3;
    std::size_t q = 0;
    for (int i = 0; i < bl.nc[0] + 3; ++i)
      for (int j = 0; j < n1; ++j)
      {
        double* dst = &y[s_.index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2])];
        for (int k = 0; k < n2; ++k)
          dst[k] += local[q + k];
        q += n2;
      }
  }

  void buildBlocks (int margin)
  {
    const int* cells = s_.cells.data ();
    const std::size_t n_cells = static_cast<std::size_t> (cells[0]) * cells[1] * cells[2];
    auto cell_index = [&] (int i, int j, int k) { return (static_cast<std::size_t> (i) * cells[1] + j) * cells[2] + k; };
    std::vector<char> is_free (s_.numCoefficients (), 1);
    active_fraction_ = 1.0;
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
    if (margin < 0)
    {
      blocks_.push_back (Block {{0, 0, 0}, {cells[0], cells[1], cells[2]}, 0, 0});
      for (int a = 0; a < 3; ++a)
        add_axis (cells[a]);
    }
    else
    {
      // Cells holding a point, dilated by margin cells (separable, one axis at a time).
      std::vector<char> near (n_cells, 0);
      for (const Stencil& st : stencils_)
        near[cell_index (st.base[0], st.base[1], st.base[2])] = 1;
      std::vector<char> tmp (n_cells);
      for (int a = 0; a < 3; ++a)
      {
        tmp = near;
        for (int i = 0; i < cells[0]; ++i)
          for (int j = 0; j < cells[1]; ++j)
            for (int k = 0; k < cells[2]; ++k)
            {
              if (!tmp[cell_index (i, j, k)])
                continue;
              int c[3] = {i, j, k};
              const int lo = std::max (0, c[a] - margin), hi = std::min (cells[a] - 1, c[a] + margin);
              for (int m = lo; m <= hi; ++m)
              {
                c[a] = m;
                near[cell_index (c[0], c[1], c[2])] = 1;
              }
            }
      }
      // Blocks of kBlock^3 cells (the last along an axis may be smaller) touching a near cell.
      int nb[3];
      for (int a = 0; a < 3; ++a)
        nb[a] = (cells[a] + kBlock - 1) / kBlock;
      std::vector<char> cell_active (n_cells, 0);
      std::size_t active_cells = 0;
      for (int bx = 0; bx < nb[0]; ++bx)
        for (int by = 0; by < nb[1]; ++by)
          for (int bz = 0; bz < nb[2]; ++bz)
          {
            Block bl {{bx * kBlock, by * kBlock, bz * kBlock}, {0, 0, 0}, (bx & 1) | ((by & 1) << 1) | ((bz & 1) << 2), 0};
            for (int a = 0; a < 3; ++a)
              bl.nc[a] = std::min (kBlock, cells[a] - bl.c0[a]);
            bool any = false;
            for (int i = 0; i < bl.nc[0] && !any; ++i)
              for (int j = 0; j < bl.nc[1] && !any; ++j)
                for (int k = 0; k < bl.nc[2] && !any; ++k)
                  any = near[cell_index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2] + k)] != 0;
            if (!any)
              continue;
            for (int i = 0; i < bl.nc[0]; ++i)
              for (int j = 0; j < bl.nc[1]; ++j)
                for (int k = 0; k < bl.nc[2]; ++k)
                  cell_active[cell_index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2] + k)] = 1;
            active_cells += static_cast<std::size_t> (bl.nc[0]) * bl.nc[1] * bl.nc[2];
            for (int a = 0; a < 3; ++a)
              add_axis (bl.nc[a]);
            blocks_.push_back (bl);
          }
      active_fraction_ = static_cast<double> (active_cells) / static_cast<double> (n_cells);
      // A coefficient is free when every cell its basis function reaches (cells m-3 .. m) is
      // active: f then changes only where the level's energy sees it.
      for (int i = 0; i < dims_[0]; ++i)
        for (int j = 0; j < dims_[1]; ++j)
          for (int k = 0; k < dims_[2]; ++k)
          {
            bool ok = true;
            for (int ci = std::max (0, i - 3); ci <= std::min (cells[0] - 1, i) && ok; ++ci)
              for (int cj = std::max (0, j - 3); cj <= std::min (cells[1] - 1, j) && ok; ++cj)
                for (int ck = std::max (0, k - 3); ck <= std::min (cells[2] - 1, k) && ok; ++ck)
                  ok = cell_active[cell_index (ci, cj, ck)] != 0;
            is_free[s_.index (i, j, k)] = ok;
          }
    }
    std::size_t offset = 0;
    for (std::size_t b = 0; b < blocks_.size (); ++b)
    {
      blocks_[b].gauss_offset = offset;
      offset += 8 * static_cast<std::size_t> (blocks_[b].nc[0]) * blocks_[b].nc[1] * blocks_[b].nc[2];
      by_colour_[blocks_[b].colour].push_back (static_cast<int> (b));
    }
    gauss_count_ = offset;
    // Index lists of the free coefficients and of those the blocks reach (the solver's support).
    std::vector<char> touched (s_.numCoefficients (), 0);
    for (const Block& bl : blocks_)
      for (int i = 0; i < bl.nc[0] + 3; ++i)
        for (int j = 0; j < bl.nc[1] + 3; ++j)
        {
          const std::size_t row = s_.index (bl.c0[0] + i, bl.c0[1] + j, bl.c0[2]);
          std::fill (touched.begin () + row, touched.begin () + row + bl.nc[2] + 3, 1);
        }
    free_list_.clear ();
    touched_list_.clear ();
    for (std::size_t i = 0; i < is_free.size (); ++i)
    {
      if (is_free[i])
        free_list_.push_back (i);
      if (touched[i])
        touched_list_.push_back (i);
    }
  }

  std::vector<Stencil> stencils_;
  std::vector<std::vector<int>> slabs_;
  std::vector<double> data_rhs_, diag_;
};

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
