// SPDX-License-Identifier: BSD-3-Clause
// TVSpline: the 1-D cubic B-spline basis and the 1-D matrices applied along the axes of a 3-D array (Kronecker products) (private to the numerics library).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

// ---- 1-D cubic B-spline basis (doc/TV_SPLINE.md section 2) --------------------------------------------

inline void
basisValues (double t, double* b)
{
  // Products by 1/6, not divisions (the fit evaluates this for every point in every PCG iteration).
  constexpr double sixth = 1.0 / 6.0;
  const double s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  b[0] = s * s * s * sixth;
  b[1] = (3.0 * t3 - 6.0 * t2 + 4.0) * sixth;
  b[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) * sixth;
  b[3] = t3 * sixth;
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

/// Arrays up to this many output elements are applied without a parallel loop.
constexpr long kSerialApplyElements = 1L << 15;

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
  auto row = [&] (long ar) {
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
  };
  // A block's small arrays (the TV operator applies them per block, already in parallel) in
  // this thread: a parallel loop costs more than their work.
  if (outer * n_out * inner <= kSerialApplyElements)
    for (long ar = 0; ar < outer * n_out; ++ar)
      row (ar);
  else
    detail::parallelFor (outer * n_out, row, std::max (1L, 4096 / std::max (1L, inner)));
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

/// Rows of the exact cubic B-spline refinement along one axis for fine coefficients lo .. hi, over
/// the coarse coefficients clo .. chi (columns 0 .. chi - clo; entries outside are dropped):
/// c'_{2j-1} = (c_{j-1} + 6 c_j + c_{j+1}) / 8, c'_{2j} = (c_j + c_{j+1}) / 2.
inline Mat1D
subdivisionRows (int lo, int hi, int clo, int chi)
{
  Mat1D r;
  r.cols = chi - clo + 1;
  auto add = [&] (int j, double v) {
    if (j >= clo && j <= chi)
      r.add (j - clo, v);
  };
  for (int k = lo; k <= hi; ++k)
  {
    if (k % 2 == 1)
    {
      const int j = (k + 1) / 2;
      add (j - 1, 0.125);
      add (j, 0.75);
      add (j + 1, 0.125);
    }
    else
    {
      add (k / 2, 0.5);
      add (k / 2 + 1, 0.5);
    }
    r.endRow ();
  }
  return r;
}

/// f(x) and, with \a gradient (3 values), its gradient for a tricubic B-spline on cells of side
/// \a h from \a origin, coefficient (i, j, k) given by \a coef_at (the cell's 64 must exist).
template <typename CoefAt> double
evaluateTensor (const double* origin, double h, const int* cells, const CoefAt& coef_at, const double* x,
                double* gradient)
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
  double f = 0.0, g[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
      {
        const double c = coef_at (base[0] + i, base[1] + j, base[2] + k);
        f += c * w[0][i] * w[1][j] * w[2][k];
        if (gradient)
        {
          g[0] += c * d[0][i] * w[1][j] * w[2][k];
          g[1] += c * w[0][i] * d[1][j] * w[2][k];
          g[2] += c * w[0][i] * w[1][j] * d[2][k];
        }
      }
  if (gradient)
    for (int a = 0; a < 3; ++a)
      gradient[a] = g[a] / h;
  return f;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
