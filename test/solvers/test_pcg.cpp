// SPDX-License-Identifier: BSD-3-Clause
// The library's one conjugate gradient (solvers/pcg.h) on systems with known solutions.
#include <pcl_ext/solvers/pcg.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

constexpr double kTolerance = 1e-10;       ///< requested relative residual (double storage)
constexpr double kFloatTolerance = 1e-5;   ///< reachable in float storage
constexpr double kSolutionError = 1e-7;    ///< max |x - x*| for the double solve (condition ~ n^2)

/** 1-D Laplacian with a varying positive diagonal shift, A = tridiag(-1, 2 + s_i, -1): SPD, with
  * a non-constant diagonal so that the Jacobi preconditioner matters. b = A x* for a known x*. */
template <typename T>
struct Tridiagonal
{
  std::vector<double> shift, b;
  explicit Tridiagonal (long n, const std::vector<double>& x_star) : shift (n), b (n)
  {
    for (long i = 0; i < n; ++i)
      shift[i] = 0.01 + 0.5 * (i % 7);
    for (long i = 0; i < n; ++i)
      b[i] = row (x_star, i);
  }
  template <typename V> double row (const V& x, long i) const
  {
    const long n = static_cast<long> (shift.size ());
    double s = (2.0 + shift[i]) * x[i];
    if (i > 0)
      s -= x[i - 1];
    if (i + 1 < n)
      s -= x[i + 1];
    return s;
  }
  long size () const { return static_cast<long> (shift.size ()); }
  double rhsSquaredNorm () const
  {
    double s = 0.0;
    for (double v : b)
      s += v * v;
    return s;
  }
  void residual (const std::vector<T>& x, std::vector<T>& r) const
  {
    for (long i = 0; i < size (); ++i)
      r[i] = static_cast<T> (b[i] - row (x, i));
  }
  double applyAndDot (const std::vector<T>& p, std::vector<T>& q) const
  {
    double d = 0.0;
    for (long i = 0; i < size (); ++i)
    {
      const double qi = row (p, i);
      q[i] = static_cast<T> (qi);
      d += p[i] * qi;
    }
    return d;
  }
  double inverseDiagonal (long i) const { return 1.0 / (2.0 + shift[i]); }
};

std::vector<double>
knownSolution (long n)
{
  std::vector<double> x (n);
  for (long i = 0; i < n; ++i)
    x[i] = std::sin (0.05 * i) + 0.1 * (i % 3);
  return x;
}

/// Cold-start PCG on the n x n system of knownSolution (n), storage type T.
template <typename T> pcl_ext::numerics::PCGReport
coldSolve (long n, double tolerance, int max_iterations)
{
  const Tridiagonal<T> A (n, knownSolution (n));
  std::vector<T> x;
  pcl_ext::numerics::PCGOptions o;
  o.tolerance = tolerance;
  o.max_iterations = max_iterations;
  return pcl_ext::numerics::conjugateGradient (A, x, o);
}

} // namespace

TEST (PCG, DoubleStorageReachesTheSolution)
{
  const long n = 2000;
  const std::vector<double> x_star = knownSolution (n);
  const Tridiagonal<double> A (n, x_star);
  std::vector<double> x; // cold start: resized, zeros
  pcl_ext::numerics::PCGOptions o;
  o.tolerance = kTolerance;
  o.max_iterations = 5000;
  const auto report = pcl_ext::numerics::conjugateGradient (A, x, o);
  EXPECT_TRUE (report.converged);
  EXPECT_LE (report.relative_residual, kTolerance);
  EXPECT_LT (report.iterations, n); // CG needs at most n in exact arithmetic
  ASSERT_EQ (static_cast<long> (x.size ()), n);
  double err = 0.0;
  for (long i = 0; i < n; ++i)
    err = std::max (err, std::abs (x[i] - x_star[i]));
  EXPECT_LT (err, kSolutionError);
  // The reported residual is the true one up to rounding (double storage).
  double r2 = 0.0;
  for (long i = 0; i < n; ++i)
    r2 += std::pow (A.b[i] - A.row (x, i), 2);
  EXPECT_NEAR (std::sqrt (r2 / A.rhsSquaredNorm ()), report.relative_residual, kTolerance);
}

TEST (PCG, FloatStorageConvergesToFloatAccuracy)
{
  const auto report = coldSolve<float> (2000, kFloatTolerance, 5000);
  EXPECT_TRUE (report.converged);
  EXPECT_LE (report.relative_residual, kFloatTolerance);
}

TEST (PCG, WarmStartWithinTheToleranceStopsAtOnceUnlessIterationsAreRequired)
{
  const long n = 500;
  const std::vector<double> x_star = knownSolution (n);
  const Tridiagonal<double> A (n, x_star);
  pcl_ext::numerics::PCGOptions o;
  o.tolerance = 1e-6;
  // A warm start off by 1e-9 relative: its residual is not zero but within the tolerance.
  std::vector<double> start = x_star;
  for (long i = 0; i < n; ++i)
    start[i] *= 1.0 + 1e-9 * ((i % 5) - 2);
  std::vector<double> x = start;
  const auto none = pcl_ext::numerics::conjugateGradient (A, x, o);
  EXPECT_EQ (none.iterations, 0);
  EXPECT_TRUE (none.converged);
  EXPECT_GT (none.relative_residual, 0.0);
  EXPECT_EQ (x, start); // untouched
  o.min_iterations = 1;
  x = start;
  const auto one = pcl_ext::numerics::conjugateGradient (A, x, o);
  EXPECT_EQ (one.iterations, 1);
  EXPECT_TRUE (one.converged);
  EXPECT_LT (one.relative_residual, none.relative_residual); // the iteration improved it
}

TEST (PCG, IterationLimitIsReportedAsNotConverged)
{
  const auto report = coldSolve<double> (2000, kTolerance, 3);
  EXPECT_EQ (report.iterations, 3);
  EXPECT_FALSE (report.converged);
  EXPECT_GT (report.relative_residual, kTolerance);
}
