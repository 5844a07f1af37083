// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: tricubic B-spline fitted to points and normals with a total-variation penalty, solved
// by split Bregman coarse to fine (doc/TV_SPLINE.md sections 1-5).
#include <pcl_ext/numerics/mesh_topology.h>
#include <pcl_ext/numerics/timing.h>
#include <pcl_ext/numerics/point_statistics.h>
#include <pcl_ext/numerics/tv_spline.h>

#include "parallel.h"

#include <tbb/enumerable_thread_specific.h>

#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>

namespace pcl_ext {
namespace numerics {

namespace {

using Clock = std::chrono::steady_clock;
// ---- 1-D cubic B-spline basis (doc/TV_SPLINE.md section 2) --------------------------------------------

inline void
basisValues (double t, double* b)
{
  const double s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  b[0] = s * s * s / 6.0;
  b[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  b[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  b[3] = t3 / 6.0;
}

/// Derivatives with respect to t (divide by h for space).
inline void
basisDerivatives (double t, double* d)
{
  const double s = 1.0 - t;
  d[0] = -0.5 * s * s;
  d[1] = 0.5 * (3.0 * t * t - 4.0 * t);
  d[2] = 0.5 * (-3.0 * t * t + 2.0 * t + 1.0);
  d[3] = 0.5 * t * t;
}

/// Cell and local coordinate of x along one axis (clamped to the box's cells).
inline int
locate (double x, double origin, double h, int cells, double& t)
{
  const double s = (x - origin) / h;
  const int i = std::clamp (static_cast<int> (std::floor (s)), 0, cells - 1);
  t = s - i;
  return i;
}

// ---- 1-D sparse matrices applied along one axis of a 3-D array ------------------------------------

struct Mat1D
{
  int rows = 0, cols = 0;
  std::vector<int> start {0};
  std::vector<int> col;
  std::vector<double> val;

  void add (int c, double v)
  {
    col.push_back (c);
    val.push_back (v);
  }
  void endRow ()
  {
    start.push_back (static_cast<int> (col.size ()));
    ++rows;
  }
  Mat1D transposed () const
  {
    Mat1D t;
    t.cols = rows;
    std::vector<std::vector<std::pair<int, double>>> by_col (cols);
    for (int r = 0; r < rows; ++r)
      for (int e = start[r]; e < start[r + 1]; ++e)
        by_col[col[e]].emplace_back (r, val[e]);
    for (int c = 0; c < cols; ++c)
    {
      for (const auto& [r, v] : by_col[c])
        t.add (r, v);
      t.endRow ();
    }
    return t;
  }
  /// this^T * this (cols x cols)
  Mat1D gram () const
  {
    std::vector<std::vector<double>> dense (cols, std::vector<double> (cols, 0.0));
    for (int r = 0; r < rows; ++r)
      for (int a = start[r]; a < start[r + 1]; ++a)
        for (int b = start[r]; b < start[r + 1]; ++b)
          dense[col[a]][col[b]] += val[a] * val[b];
    Mat1D g;
    g.cols = cols;
    for (int i = 0; i < cols; ++i)
    {
      for (int j = std::max (0, i - 3); j <= std::min (cols - 1, i + 3); ++j)
        if (dense[i][j] != 0.0)
          g.add (j, dense[i][j]);
      g.endRow ();
    }
    return g;
  }
  double diagonal (int i) const
  {
    for (int e = start[i]; e < start[i + 1]; ++e)
      if (col[e] == i)
        return val[e];
    return 0.0;
  }
};

using Dims = std::array<int, 3>;

inline std::size_t
count (const Dims& d)
{
  return static_cast<std::size_t> (d[0]) * d[1] * d[2];
}

/// out = m applied along \a axis of \a in (dims \a d); out has d[axis] replaced by m.rows. \a out
/// keeps its capacity between calls (no fresh pages in the solver's inner loop).
template <typename In, typename Out> void
applyAxis (const Mat1D& m, int axis, const std::vector<In>& in, const Dims& d, std::vector<Out>& out,
           Dims& out_dims)
{
  long outer = 1, inner = 1;
  for (int a = 0; a < axis; ++a)
    outer *= d[a];
  for (int a = axis + 1; a < 3; ++a)
    inner *= d[a];
  const long n_in = d[axis], n_out = m.rows;
  out_dims = d;
  out_dims[axis] = m.rows;
  out.resize (static_cast<std::size_t> (outer * n_out * inner));
  detail::parallelFor (outer * n_out, [&] (long ar) {
    const long a = ar / n_out, r = ar % n_out;
    Out* o = &out[static_cast<std::size_t> ((a * n_out + r) * inner)];
    const int e0 = m.start[r], e1 = m.start[r + 1];
    if (e0 == e1)
    {
      std::fill (o, o + inner, Out (0));
      return;
    }
    {
      const In* src = &in[static_cast<std::size_t> ((a * n_in + m.col[e0]) * inner)];
      const double v = m.val[e0];
      for (long b = 0; b < inner; ++b)
        o[b] = static_cast<Out> (v * src[b]);
    }
    for (int e = e0 + 1; e < e1; ++e)
    {
      const In* src = &in[static_cast<std::size_t> ((a * n_in + m.col[e]) * inner)];
      const double v = m.val[e];
      for (long b = 0; b < inner; ++b)
        o[b] += static_cast<Out> (v * src[b]);
    }
  }, std::max (1L, 4096 / std::max (1L, inner)));
}

/// m_x (x) m_y (x) m_z applied to \a in; \a a, \a b are scratch.
template <typename In, typename Out> void
applyKron (const Mat1D& mx, const Mat1D& my, const Mat1D& mz, const std::vector<In>& in, const Dims& d,
           std::vector<Out>& out, Dims& out_dims, std::vector<double>& a, std::vector<double>& b)
{
  Dims da, db;
  applyAxis (mz, 2, in, d, a, da);
  applyAxis (my, 1, a, da, b, db);
  applyAxis (mx, 0, b, db, out, out_dims);
}

template <typename In, typename Out> void
applyKron (const Mat1D& mx, const Mat1D& my, const Mat1D& mz, const std::vector<In>& in, const Dims& d,
           std::vector<Out>& out, Dims& out_dims)
{
  std::vector<double> a, b;
  applyKron (mx, my, mz, in, d, out, out_dims, a, b);
}

// ---- one level of the fit ---------------------------------------------------------------------

/// Value and derivative rows of the 1-D basis at the two Gauss points of every cell.
void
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

  /// Jacobi PCG on the free coefficients only (vectors over free_list_; the fixed ones keep x).
  void pcg (const std::vector<double>& b, std::vector<double>& x, int& iterations, double& residual) const
  {
    const std::size_t nf = free_list_.size ();
    const long lf = static_cast<long> (nf);
    std::vector<double> r (nf), z (nf), p (nf), ap (nf), dinv (nf);
    if (xfull_.size () != x.size ())
      xfull_.assign (x.size (), 0.0); // zero off the free coefficients, for good
    apply (x, yfull_);
    detail::parallelFor (lf, [&] (long k) {
      const std::size_t i = free_list_[k];
      r[k] = b[i] - yfull_[i];
      dinv[k] = 1.0 / diag_[i];
    });
    auto dot = [lf] (const std::vector<double>& u, const std::vector<double>& v) {
      return detail::parallelSum<double> (lf, 8192, [&] (long s, long e) {
        double acc = 0.0;
        for (long i = s; i < e; ++i)
          acc += u[i] * v[i];
        return acc;
      });
    };
    double bn = std::sqrt (detail::parallelSum<double> (lf, 8192, [&] (long s, long e) {
      double acc = 0.0;
      for (long k = s; k < e; ++k)
        acc += b[free_list_[k]] * b[free_list_[k]];
      return acc;
    }));
    if (bn == 0.0)
      bn = 1.0;
    for (std::size_t k = 0; k < nf; ++k)
      z[k] = r[k] * dinv[k];
    p = z;
    double rz = dot (r, z);
    residual = std::sqrt (dot (r, r)) / bn;
    iterations = 0;
    // At least one iteration: a warm start already within the tolerance would otherwise leave c
    // unchanged and end the split Bregman loop on a false "converged".
    while ((residual > p_.solver_tolerance || iterations == 0) && iterations < p_.solver_max_iterations &&
           residual > 0.0)
    {
      detail::parallelFor (lf, [&] (long k) { xfull_[free_list_[k]] = p[k]; });
      apply (xfull_, yfull_);
      detail::parallelFor (lf, [&] (long k) { ap[k] = yfull_[free_list_[k]]; });
      const double alpha = rz / dot (p, ap);
      detail::parallelFor (lf, [&] (long k) {
        x[free_list_[k]] += alpha * p[k];
        r[k] -= alpha * ap[k];
        z[k] = r[k] * dinv[k];
      });
      const double rz_new = dot (r, z);
      const double beta = rz_new / rz;
      rz = rz_new;
      detail::parallelFor (lf, [&] (long k) { p[k] = z[k] + beta * p[k]; });
      residual = std::sqrt (dot (r, r)) / bn;
      ++iterations;
    }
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

/// Sample f at the voxels of \a xform within \a band (unit lengths) of its zero set.
openvdb::FloatGrid::Ptr
sampleNarrowBand (const BSplineVolume& s, double voxel, double band)
{
  auto grid = openvdb::FloatGrid::create (static_cast<float> (band));
  grid->setTransform (openvdb::math::Transform::createLinearTransform (voxel));
  grid->setGridClass (openvdb::GRID_LEVEL_SET);
  // 1-D value matrices at the sample coordinates i * voxel inside the box.
  Mat1D m[3];
  int first[3];
  for (int a = 0; a < 3; ++a)
  {
    const double lo = s.origin[a], hi = s.origin[a] + s.cells[a] * s.h;
    first[a] = static_cast<int> (std::ceil (lo / voxel));
    const int last = static_cast<int> (std::floor (hi / voxel));
    m[a].cols = s.size (a);
    for (int i = first[a]; i <= last; ++i)
    {
      double t, b[4];
      const int cell = locate (i * voxel, s.origin[a], s.h, s.cells[a], t);
      basisValues (t, b);
      for (int k = 0; k < 4; ++k)
        m[a].add (cell + k, b[k]);
      m[a].endRow ();
    }
  }
  // x and y passes on the whole box (coefficients along z stay), z per sample row.
  const Dims d {s.size (0), s.size (1), s.size (2)};
  std::vector<double> a, xy;
  Dims da, dxy;
  applyAxis (m[1], 1, s.coef, d, a, da);
  applyAxis (m[0], 0, a, da, xy, dxy);
  a.clear ();
  a.shrink_to_fit ();
  // Slabs of constant x, three at a time, so that a sign change to any of the six neighbours puts
  // both voxels in the band (a steep f can jump over the band between two samples; a crossing
  // seen along one axis only would leave the flood fill inconsistent and the mesh open). Samples
  // on the faces of the box are forced outside: f is not defined beyond it, and a zero set that
  // reaches the box closes there instead of leaving the mesh open.
  auto acc = grid->getAccessor ();
  const int nx = dxy[0], ny = dxy[1], nz = m[2].rows;
  const float fb = static_cast<float> (band);
  const std::size_t slab_size = static_cast<std::size_t> (ny) * nz;
  std::vector<float> slab[3];
  for (auto& v : slab)
    v.resize (slab_size);
  auto compute = [&] (int i, std::vector<float>& out) {
    for (int j = 0; j < ny; ++j)
    {
      const double* src = &xy[(static_cast<std::size_t> (i) * ny + j) * dxy[2]];
      for (int k = 0; k < nz; ++k)
      {
        double f = 0.0;
        for (int e = m[2].start[k]; e < m[2].start[k + 1]; ++e)
          f += m[2].val[e] * src[m[2].col[e]];
        const bool face = i == 0 || i == nx - 1 || j == 0 || j == ny - 1 || k == 0 || k == nz - 1;
        out[static_cast<std::size_t> (j) * nz + k] = face ? fb : static_cast<float> (f);
      }
    }
  };
  if (nx > 0)
    compute (0, slab[2]);
  for (int i = 0; i < nx; ++i)
  {
    // previous <- current, current <- next; slab[2] is then free for the next slab
    std::swap (slab[0], slab[1]);
    std::swap (slab[1], slab[2]);
    if (i + 1 < nx)
      compute (i + 1, slab[2]);
    const std::vector<float>& cur = slab[1];
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
      {
        const std::size_t q = static_cast<std::size_t> (j) * nz + k;
        const float v = cur[q];
        const bool neg = v < 0.0f;
        bool crossing = (k > 0 && (cur[q - 1] < 0.0f) != neg) || (k + 1 < nz && (cur[q + 1] < 0.0f) != neg) ||
                        (j > 0 && (cur[q - nz] < 0.0f) != neg) || (j + 1 < ny && (cur[q + nz] < 0.0f) != neg) ||
                        (i > 0 && (slab[0][q] < 0.0f) != neg) || (i + 1 < nx && (slab[2][q] < 0.0f) != neg);
        if (std::abs (v) < fb || crossing)
          acc.setValue (openvdb::Coord (first[0] + i, first[1] + j, first[2] + k), std::clamp (v, -fb, fb));
      }
  }
  openvdb::tools::signedFloodFill (grid->tree ());
  return grid;
}

/// Components of \a mesh (labels per triangle in \a label) and which of them too few input points
/// support (\a unsupported, one flag per component): each point within \a distance of the mesh
/// counts for the component of its nearest vertex, and a component needs at least
/// max(min_points, min_fraction * #points) of them. A sheet far from the data gets none; a bubble
/// or fragment grown on a few outliers next to the real surface gets only those few, because the
/// surface's own samples are nearer to the surface's vertices.
struct CoordHash
{
  std::size_t operator() (const openvdb::Coord& c) const
  {
    return static_cast<std::size_t> (c[0]) * 73856093u ^ static_cast<std::size_t> (c[1]) * 19349663u ^
           static_cast<std::size_t> (c[2]) * 83492791u;
  }
};

std::size_t
countUnsupported (const IndexedMesh& mesh, const std::vector<Eigen::Vector3d>& points, double distance,
                  std::size_t min_points, double min_fraction, std::vector<int>& label,
                  std::vector<char>& unsupported)
{
  const std::size_t n = labelComponents (mesh, label);
  std::vector<int> vertex_component (mesh.vertices.size (), -1);
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    for (int c = 0; c < 3; ++c)
      vertex_component[mesh.triangles[t][c]] = label[t];
  // Vertices hashed in cubes of side distance: a point's nearest vertex within distance lies in
  // the 27 cubes around it.
  auto key = [distance] (const Eigen::Vector3d& x) {
    return openvdb::Coord (static_cast<int> (std::floor (x.x () / distance)), static_cast<int> (std::floor (x.y () / distance)),
                           static_cast<int> (std::floor (x.z () / distance)));
  };
  std::unordered_map<openvdb::Coord, std::vector<int>, CoordHash> cells;
  for (std::size_t v = 0; v < mesh.vertices.size (); ++v)
    if (vertex_component[v] >= 0)
      cells[key (mesh.vertices[v])].push_back (static_cast<int> (v));
  std::vector<int> owner (points.size (), -1);
  const double near2 = distance * distance;
  detail::parallelFor (static_cast<long> (points.size ()), [&] (long i) {
    const openvdb::Coord c = key (points[i]);
    double best = near2;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const auto it = cells.find (c.offsetBy (dx, dy, dz));
          if (it == cells.end ())
            continue;
          for (int v : it->second)
          {
            const double d2 = (mesh.vertices[v] - points[i]).squaredNorm ();
            if (d2 <= best)
            {
              best = d2;
              owner[i] = vertex_component[v];
            }
          }
        }
  });
  std::vector<std::size_t> support (n, 0);
  for (int o : owner)
    if (o >= 0)
      ++support[static_cast<std::size_t> (o)];
  const std::size_t needed =
    std::max (min_points, static_cast<std::size_t> (std::ceil (min_fraction * static_cast<double> (points.size ()))));
  unsupported.assign (n, 0);
  for (std::size_t k = 0; k < n; ++k)
    unsupported[k] = support[k] < needed;
  return n;
}

/// Of the pairs (sample, one of its 8 nearest neighbours) whose normals are nearly parallel as
/// lines (|cos| > 0.7), the fraction pointing opposite ways; over at most 4096 samples.
double
orientationDisagreement (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const NeighborSearch& search)
{
  const long stride = std::max<long> (1, static_cast<long> (points.size ()) / 4096);
  const long samples = static_cast<long> (points.size ()) / stride;
  std::vector<std::array<long, 2>> counts (samples);
  detail::parallelFor (samples, [&] (long s) {
    std::vector<int> idx;
    std::vector<double> sqd;
    const std::size_t i = static_cast<std::size_t> (s * stride);
    search.knn (points[i], 9, idx, sqd);
    long parallel = 0, opposite = 0;
    for (int j : idx)
    {
      if (static_cast<std::size_t> (j) == i)
        continue;
      const double c = normals[i].dot (normals[j]);
      if (std::abs (c) > 0.7)
      {
        ++parallel;
        opposite += c < 0.0;
      }
    }
    counts[s] = {parallel, opposite};
  }, 64);
  long parallel = 0, opposite = 0;
  for (const auto& c : counts)
  {
    parallel += c[0];
    opposite += c[1];
  }
  return parallel > 0 ? static_cast<double> (opposite) / static_cast<double> (parallel) : 0.0;
}

} // namespace

// ---- BSplineVolume --------------------------------------------------------------------------

double
BSplineVolume::evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient) const
{
  int base[3];
  double w[3][4], d[3][4];
  for (int a = 0; a < 3; ++a)
  {
    double t;
    base[a] = locate (x[a], origin[a], h, cells[a], t);
    basisValues (t, w[a]);
    basisDerivatives (t, d[a]);
  }
  double f = 0.0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero ();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
    {
      const std::size_t row = index (base[0] + i, base[1] + j, base[2]);
      for (int k = 0; k < 4; ++k)
      {
        const double c = coef[row + k];
        f += c * w[0][i] * w[1][j] * w[2][k];
        if (gradient)
          g += c * Eigen::Vector3d (d[0][i] * w[1][j] * w[2][k], w[0][i] * d[1][j] * w[2][k],
                                    w[0][i] * w[1][j] * d[2][k]);
      }
    }
  if (gradient)
    *gradient = g / h;
  return f;
}

BSplineVolume
BSplineVolume::subdivided () const
{
  BSplineVolume fine;
  fine.origin = origin;
  fine.h = 0.5 * h;
  Mat1D r[3];
  for (int a = 0; a < 3; ++a)
  {
    fine.cells[a] = 2 * cells[a];
    r[a].cols = size (a);
    // fine k: odd k = 2j - 1 <- (c_{j-1} + 6 c_j + c_{j+1}) / 8, even k = 2j <- (c_j + c_{j+1}) / 2
    for (int k = 0; k < fine.size (a); ++k)
    {
      if (k % 2 == 1)
      {
        const int j = (k + 1) / 2;
        r[a].add (j - 1, 0.125);
        r[a].add (j, 0.75);
        r[a].add (j + 1, 0.125);
      }
      else
      {
        const int j = k / 2;
        r[a].add (j, 0.5);
        r[a].add (j + 1, 0.5);
      }
      r[a].endRow ();
    }
  }
  Dims od;
  applyKron (r[0], r[1], r[2], coef, Dims {size (0), size (1), size (2)}, fine.coef, od);
  return fine;
}

// ---- solver ---------------------------------------------------------------------------------

Status
validate (const TVSplineParameters& p)
{
  if (p.resolution < 8 || p.resolution > 256)
    return Status::failure ("resolution must be in [8, 256]");
  if (p.levels < 1 || p.levels > 6)
    return Status::failure ("levels must be in [1, 6]");
  if ((p.resolution >> (p.levels - 1)) < 4)
    return Status::failure ("the coarsest level needs at least 4 cells (fewer levels or a higher resolution)");
  if (!std::isfinite (p.alpha) || !(p.alpha_length > 0.0 && std::isfinite (p.alpha_length)))
    return Status::failure ("alpha must be finite (<= 0: automatic) and alpha length > 0");
  if (!std::isfinite (p.lambda) || !(p.lambda_ratio >= 0.0 && std::isfinite (p.lambda_ratio)))
    return Status::failure ("lambda must be finite (< 0: automatic) and lambda ratio >= 0");
  if (!(p.mu_factor > 0.0 && std::isfinite (p.mu_factor)))
    return Status::failure ("mu factor must be > 0");
  if (p.iterations_coarse < 1 || p.iterations_fine < 0)
    return Status::failure ("iterations must be >= 1 (coarsest) and >= 0 (finer levels)");
  if (!(p.tolerance >= 0.0))
    return Status::failure ("tolerance must be >= 0");
  if (!(p.solver_tolerance > 0.0 && p.solver_tolerance < 1.0) || p.solver_max_iterations < 1)
    return Status::failure ("solver tolerance must be in (0, 1) and iterations >= 1");
  if (!(p.padding >= 0.0 && p.padding <= 1.0))
    return Status::failure ("padding must be in [0, 1]");
  if (p.sampling < 1 || p.sampling > 8)
    return Status::failure ("sampling must be in [1, 8]");
  if (p.active_margin > 64)
    return Status::failure ("active margin must be <= 64 cells (< 0: whole box)");
  if (p.projection_iterations < 0)
    return Status::failure ("projection iterations must be >= 0");
  if (!(p.support_distance > 0.0))
    return Status::failure ("support distance must be > 0");
  if (!(p.min_support_fraction >= 0.0 && p.min_support_fraction < 0.5))
    return Status::failure ("min support fraction must be in [0, 0.5)");
  return Status::success ();
}

Status
solveTVSpline (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
               const NeighborSearch& search, const TVSplineParameters& p, TVSplineResult& result,
               const ProgressCallback& progress)
{
  openvdb::initialize ();
  result = TVSplineResult ();
  if (Status s = validate (p); !s.ok)
    return s;
  if (points.empty () || normals.size () != points.size ())
    return Status::failure ("TVSpline needs one oriented normal per point");
  for (const auto& n : normals)
    if (!n.allFinite () || std::abs (n.norm () - 1.0) > 1e-3)
      return Status::failure ("TVSpline needs unit normals (a normal is zero, non-finite or not normalised)");
  auto report = [&] (double fraction, const std::string& phase) {
    if (progress && !progress (std::clamp (fraction, 0.0, 1.0), phase))
    {
      result.cancelled = true;
      return false;
    }
    return true;
  };
  const auto t_solve = Clock::now ();

  // The coarsest box: the data's box plus padding (whole coarse cells, at least two).
  Eigen::Vector3d lo = points.front (), hi = lo;
  for (const auto& x : points)
  {
    lo = lo.cwiseMin (x);
    hi = hi.cwiseMax (x);
  }
  const int coarse = p.resolution >> (p.levels - 1);
  const double spacing = nearestSpacing (points, search);
  result.orientation_disagreement = orientationDisagreement (points, normals, search);
  BSplineVolume spline;
  spline.h = 1.0 / coarse;
  const int pad = std::max (2, static_cast<int> (std::ceil (p.padding / spline.h - 1e-9)));
  for (int a = 0; a < 3; ++a)
  {
    spline.cells[a] = std::max (1, static_cast<int> (std::ceil ((hi[a] - lo[a]) / spline.h - 1e-9))) + 2 * pad;
    spline.origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * spline.cells[a] * spline.h;
  }
  spline.coef.assign (spline.numCoefficients (), 0.0);

  double done = 0.0, total = 0.0;
  for (int l = 0; l < p.levels; ++l)
    total += std::pow (8.0, l);
  for (int l = 0; l < p.levels; ++l)
  {
    if (l > 0)
      spline = spline.subdivided ();
    const auto t_level = Clock::now ();
    TVSplineLevelStatistics stats;
    stats.resolution = coarse << l;
    stats.cells = spline.cells;
    const double weight = std::pow (8.0, l) / total;
    stats.alpha = p.alpha > 0.0 ? p.alpha : std::pow (p.alpha_length * std::max (spline.h, spacing), 2);
    stats.lambda = p.lambda >= 0.0 ? p.lambda : p.lambda_ratio * stats.alpha;
    Level level (spline, points, normals, p, stats.alpha, stats.lambda, l == 0 ? -1 : p.active_margin);
    stats.active_fraction = level.activeFraction ();
    const int iterations = l == 0 ? p.iterations_coarse : p.iterations_fine;
    if (iterations > 0)
    {
      Status s = level.solve (spline.coef, iterations, stats, [&] (double f) {
        return report (0.9 * (done + weight * f), "fit " + std::to_string (stats.resolution));
      });
      if (!s.ok)
        return s;
    }
    done += weight;
    stats.seconds = secondsSince (t_level);
    // Sheets at the coarser levels: the level's zero set sampled once per cell (cheap next to the
    // solve), components counted, nothing removed. The finest level gets the final mesh's counts.
    if (l + 1 < p.levels && p.level_diagnostics)
    {
      IndexedMesh coarse_mesh;
      openvdb::FloatGrid::Ptr g = sampleNarrowBand (spline, spline.h, 3.0 * spline.h);
      meshNarrowBand (*g, coarse_mesh);
      std::vector<int> label;
      std::vector<char> unsupported;
      stats.components = countUnsupported (coarse_mesh, points, p.support_distance * spline.h, p.min_support_points,
                                           p.min_support_fraction, label, unsupported);
      stats.unsupported_components = std::count (unsupported.begin (), unsupported.end (), 1);
    }
    result.levels.push_back (stats);
  }
  result.solve_seconds = secondsSince (t_solve);

  if (!report (0.9, "mesh"))
    return Status::failure ("cancelled");
  const auto t_mesh = Clock::now ();
  const double voxel = spline.h / p.sampling;
  openvdb::FloatGrid::Ptr grid = sampleNarrowBand (spline, voxel, 3.0 * voxel);
  meshNarrowBand (*grid, result.mesh);
  if (result.mesh.empty ())
    return Status::failure ("f has no zero level set inside the box");

  // Bubbles under two spline cells across are below what the spline resolves (noise leaves a few
  // next to the surface).
  result.small_components = removeSmallComponents (result.mesh, 2.0 * spline.h);
  // Spurious sheets and outlier bubbles: components too few input points support.
  {
    std::vector<int> label;
    std::vector<char> unsupported;
    const std::size_t n = countUnsupported (result.mesh, points, p.support_distance * spline.h, p.min_support_points,
                                            p.min_support_fraction, label, unsupported);
    result.unsupported_components = std::count (unsupported.begin (), unsupported.end (), 1);
    if (p.remove_unsupported && result.unsupported_components < n)
      result.removed_components = removeComponents (result.mesh, label, unsupported);
    TVSplineLevelStatistics& finest = result.levels.back ();
    finest.components = n;
    finest.unsupported_components = result.unsupported_components;
    finest.removed_components = result.removed_components;
  }
  result.mesh_seconds = secondsSince (t_mesh);

  if (p.projection_iterations > 0)
  {
    if (!report (0.95, "project"))
      return Status::failure ("cancelled");
    const auto t_proj = Clock::now ();
    std::vector<Eigen::Vector3d>& v = result.mesh.vertices;
    detail::parallelFor (static_cast<long> (v.size ()), [&] (long i) {
      const Eigen::Vector3d start = v[i];
      for (int it = 0; it < p.projection_iterations; ++it)
      {
        Eigen::Vector3d g;
        const double f = spline.evaluate (v[i], &g);
        const double g2 = g.squaredNorm ();
        if (!(g2 > 1e-12))
          break;
        v[i] -= (f / g2) * g;
      }
      // The marching-cubes vertex is within a voxel of f = 0; a longer step left the cell's
      // polynomial: keep the original.
      if (!((v[i] - start).norm () <= voxel))
        v[i] = start;
    });
    result.projection_seconds = secondsSince (t_proj);
  }
  result.field = ImplicitField (grid, Frame {});
  result.spline = std::move (spline);
  report (1.0, "done");
  return Status::success ();
}

} // namespace numerics
} // namespace pcl_ext
