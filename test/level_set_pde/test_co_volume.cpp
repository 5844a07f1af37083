// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/level_set_pde/co_volume.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace pcl_ext::numerics;

namespace {

constexpr double kExact = 1e-12;    ///< round-off level for hand-computed values
constexpr double kSolverTol = 1e-5; ///< PCG relative residual asked for (float vectors: ~1e-6 is the floor)
constexpr double kResidualAgreement = 1e-6; ///< |recurrence residual - true residual|, float round-off

int
at (int i, int j, int k)
{
  return (i + 1) + 3 * (j + 1) + 9 * (k + 1);
}

} // namespace

TEST (CoVolume, FaceCornersLieOnTheFaceAndAreAdjacent)
{
  for (int z = 0; z < 6; ++z)
  {
    const int axis = z / 2, positive = z % 2;
    for (int l = 0; l < 4; ++l)
    {
      int c0, c1;
      faceCorners (z, l, c0, c1);
      EXPECT_EQ ((c0 >> axis) & 1, positive);
      EXPECT_EQ ((c1 >> axis) & 1, positive);
      // Consecutive corners of a face differ along exactly one face edge.
      const int diff = c0 ^ c1;
      EXPECT_TRUE (diff == 1 || diff == 2 || diff == 4) << z << " " << l;
      EXPECT_EQ ((diff >> axis) & 1, 0);
    }
  }
}

TEST (CoVolume, LinearFunctionGivesItsGradientOnEveryTetrahedron)
{
  // u = a . x is reproduced exactly by the piecewise-linear interpolant: G = |a|^2 on all 24.
  const double h = 0.25, a[3] = {0.3, -1.2, 0.7};
  double u[27];
  for (int k = -1; k <= 1; ++k)
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i)
        u[at (i, j, k)] = h * (a[0] * i + a[1] * j + a[2] * k);
  CoVolumeStencil st;
  const double eps = 0.1;
  computeStencil (u, h, eps, st);
  const double g2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
  for (int z = 0; z < 6; ++z)
    for (int l = 0; l < 4; ++l)
    {
      EXPECT_NEAR (st.grad[z][l], std::sqrt (g2), kExact);
      EXPECT_NEAR (st.grad_eps[z][l], std::sqrt (eps * eps + g2), kExact);
    }
  EXPECT_NEAR (st.m, 1.0 / std::sqrt (eps * eps + g2), kExact);
}

TEST (CoVolume, SpikeMatchesHandComputation)
{
  // u = 1 at p, 0 elsewhere: every corner is 1/8; on each tetrahedron
  // G = ((0 - 1)/h)^2 + 0 + ((1/8 + 1/8 - 1 - 0)/h)^2 = (1 + 9/16) / h^2.
  const double h = 0.5, eps = 0.2;
  double u[27] = {};
  u[13] = 1.0;
  for (int c = 0; c < 8; ++c)
    EXPECT_NEAR (cornerValue (u, c), 0.125, kExact);
  CoVolumeStencil st;
  computeStencil (u, h, eps, st);
  const double G = (1.0 + 9.0 / 16.0) / (h * h);
  for (int z = 0; z < 6; ++z)
    for (int l = 0; l < 4; ++l)
      EXPECT_NEAR (st.grad[z][l], std::sqrt (G), kExact);
  EXPECT_NEAR (st.m, 1.0 / std::sqrt (eps * eps + G), kExact);
}

TEST (CoVolume, PcgSolvesBandSystemToTolerance)
{
  // A 1D chain with 7-point layout (two neighbours used), diagonally dominant like the scheme:
  // coupling coefficients up to kMaxCouplingOverMass times the m h^2 term, as the weight cap allows
  // (a = tau g / |grad u| ~ h g, g <= max_hole_fill h = 8 h, against m h^2 ~ h^2).
  const int n = 500;
  BandSystem sys;
  sys.diag.assign (n, 0.f);
  sys.off.assign (3 * n, 0.f); // the + faces' weights (co_volume.h)
  sys.nbr.assign (6 * n, -1);
  sys.rhs.assign (n, 0.f);
  std::mt19937 rng (3);
  std::uniform_real_distribution<double> U (0.1, 1.0);
  constexpr double kMaxCouplingOverMass = 8.0;
  for (int r = 0; r + 1 < n; ++r)
  {
    const float a = static_cast<float> (kMaxCouplingOverMass * U (rng));
    sys.off[3 * r + 0] = a; // the +x face of r is the -x face of r + 1
    sys.nbr[6 * r + 1] = r + 1;
    sys.nbr[6 * (r + 1) + 0] = r;
    sys.diag[r] += a;
    sys.diag[r + 1] += a;
  }
  for (int r = 0; r < n; ++r)
  {
    sys.diag[r] += 1.f; // the m h^2 term
    sys.rhs[r] = static_cast<float> (U (rng) - 0.5);
  }
  std::vector<float> x (n, 0.f), y;
  const SolverReport rep = solvePCG (sys, x, kSolverTol, 5000);
  ASSERT_TRUE (rep.converged);
  sys.multiply (x, y);
  double res = 0.0, b = 0.0;
  for (int r = 0; r < n; ++r)
  {
    const double e = static_cast<double> (y[r]) - sys.rhs[r];
    res += e * e;
    b += static_cast<double> (sys.rhs[r]) * sys.rhs[r];
  }
  EXPECT_LE (std::sqrt (res / b), 1.01 * kSolverTol);
  EXPECT_NEAR (rep.relative_residual, std::sqrt (res / b), kResidualAgreement);
}

TEST (CoVolume, MultiplyUsesEachFaceWeightFromBothSides)
{
  // Only the + faces' weights are stored; a - face takes its neighbour's. A 3 x 2 x 1 block of
  // rows with every face weight distinct, against the product written out face by face.
  const int nx = 3, ny = 2, n = nx * ny;
  auto row = [&] (int i, int j) { return i < 0 || j < 0 || i >= nx || j >= ny ? -1 : i + nx * j; };
  BandSystem sys;
  sys.diag.assign (n, 0.f);
  sys.off.assign (3 * n, 0.f);
  sys.nbr.assign (6 * n, -1);
  sys.rhs.assign (n, 0.f);
  std::vector<float> x (n);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
    {
      const int r = row (i, j);
      sys.diag[r] = 10.f + r;
      sys.off[3 * r + 0] = row (i + 1, j) >= 0 ? 1.f + 0.1f * r : 0.f;
      sys.off[3 * r + 1] = row (i, j + 1) >= 0 ? 2.f + 0.1f * r : 0.f;
      sys.nbr[6 * r + 0] = row (i - 1, j);
      sys.nbr[6 * r + 1] = row (i + 1, j);
      sys.nbr[6 * r + 2] = row (i, j - 1);
      sys.nbr[6 * r + 3] = row (i, j + 1);
      x[r] = 0.5f + 0.25f * r;
    }
  std::vector<float> y;
  sys.multiply (x, y);
  ASSERT_EQ (y.size (), static_cast<std::size_t> (n));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
    {
      const int r = row (i, j);
      double expected = sys.diag[r] * x[r];
      if (const int q = row (i + 1, j); q >= 0)
        expected -= sys.off[3 * r + 0] * x[q];
      if (const int q = row (i - 1, j); q >= 0)
        expected -= sys.off[3 * q + 0] * x[q];
      if (const int q = row (i, j + 1); q >= 0)
        expected -= sys.off[3 * r + 1] * x[q];
      if (const int q = row (i, j - 1); q >= 0)
        expected -= sys.off[3 * q + 1] * x[q];
      EXPECT_NEAR (y[r], expected, 1e-5) << "row " << r;
    }
}
