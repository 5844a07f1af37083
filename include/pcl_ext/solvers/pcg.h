// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file pcg.h
  * \brief The library's one preconditioned conjugate gradient: Jacobi-preconditioned, matrix-free,
  * TBB-parallel, for both methods' linear systems (LevelSetPDE's co-volume step in float, TVSpline's
  * split Bregman fit in double). PCL-free.
  *
  * The operator is a class with
  * \code
  *   long size () const;                                          // unknowns
  *   double rhsSquaredNorm () const;                              // |b|^2 (the tolerance is relative to |b|)
  *   void residual (const std::vector<T>& x, std::vector<T>& r) const; // r = b - A x
  *   double applyAndDot (const std::vector<T>& p, std::vector<T>& q) const; // q = A p, returns p.q
  *   double inverseDiagonal (long i) const;                       // 1 / A_ii (the Jacobi preconditioner)
  * \endcode
  * A must be symmetric positive definite on the unknowns. T (float or double) is the storage of
  * the vectors; every dot product and update is computed in double. Deterministic: the same input
  * gives the same iterates on every run and thread count (parallelSum's fixed split).
  *
  * Why not OpenVDB's math::pcg::solve (ConjGradient.h, OpenVDB 10): it keeps its own Vector type
  * (a copy of each band vector), accumulates the dot products in the vector's value type (float
  * for the co-volume band, whose 10^6-10^7 terms then lose the digits the tolerance needs) and
  * stores z = M^-1 r as a further vector; here the band is the memory peak of LevelSetPDE, so z
  * is recomputed where it is needed and q = A p comes with p.q in one pass.
  */

#include <pcl_ext/core/parallel.h>

#include <cmath>
#include <vector>

namespace pcl_ext {
namespace numerics {

struct PCGOptions
{
  double tolerance = 1e-6;  ///< stop when |r| <= tolerance |b| (the recurrence's residual)
  int max_iterations = 100; ///< iteration limit
  int min_iterations = 0;   ///< iterations done even when the warm start already meets the tolerance
  long grain = 4096;        ///< entries per parallel chunk
};

struct PCGReport
{
  int iterations = 0;
  double relative_residual = 0.0; ///< |r| / |b| of the recurrence (in float storage it drifts from b - A x)
  bool converged = false;
  double rhs_squared_norm = 0.0;  ///< |b|^2 as the operator gave it (for a caller's own residual)
};

/** \brief Solve A x = b from the warm start \a x (resized to A.size (), new entries 0). */
template <typename T, typename Operator>
PCGReport
conjugateGradient (const Operator& A, std::vector<T>& x, const PCGOptions& options)
{
  struct Sums
  {
    double rz = 0.0, rr = 0.0;
    Sums operator+ (const Sums& o) const { return {rz + o.rz, rr + o.rr}; }
  };
  const long n = A.size ();
  const long grain = options.grain;
  x.resize (n, T (0));
  std::vector<T> r (n), p (n), q (n);
  A.residual (x, r);
  const Sums s0 = detail::parallelSum<Sums> (n, grain, [&] (long b, long e) {
    Sums s;
    for (long i = b; i < e; ++i)
    {
      const double ri = r[i], zi = ri * A.inverseDiagonal (i);
      p[i] = static_cast<T> (zi);
      s.rz += ri * zi;
      s.rr += ri * ri;
    }
    return s;
  });
  const double b2 = A.rhsSquaredNorm ();
  const double bnorm2 = b2 > 0.0 ? b2 : 1.0;
  const double target = options.tolerance * options.tolerance * bnorm2;
  double rz = s0.rz, rr = s0.rr;
  int it = 0;
  while ((it < options.min_iterations || rr > target) && it < options.max_iterations && rr > 0.0)
  {
    const double pq = A.applyAndDot (p, q);
    if (!(pq > 0.0))
      break;
    const double alpha = rz / pq;
    const Sums s1 = detail::parallelSum<Sums> (n, grain, [&] (long b, long e) {
      Sums s;
      for (long i = b; i < e; ++i)
      {
        x[i] = static_cast<T> (x[i] + alpha * p[i]);
        const double ri = r[i] - alpha * q[i];
        r[i] = static_cast<T> (ri);
        s.rz += ri * ri * A.inverseDiagonal (i);
        s.rr += ri * ri;
      }
      return s;
    });
    const double beta = s1.rz / rz;
    rz = s1.rz;
    rr = s1.rr;
    detail::parallelFor (n, [&] (long i) {
      p[i] = static_cast<T> (static_cast<double> (r[i]) * A.inverseDiagonal (i) + beta * p[i]);
    }, grain);
    ++it;
  }
  PCGReport report;
  report.iterations = it;
  report.relative_residual = std::sqrt (rr / bnorm2);
  report.converged = rr <= target;
  report.rhs_squared_norm = b2;
  return report;
}

} // namespace numerics
} // namespace pcl_ext
