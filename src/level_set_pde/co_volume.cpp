// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/level_set_pde/co_volume.h>
#include <pcl_ext/solvers/pcg.h>

#include <pcl_ext/core/parallel.h>

#include <cmath>

namespace pcl_ext {
namespace numerics {

const int kFaceOffsets[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

namespace {

inline int
stencilIndex (int i, int j, int k)
{
  return (i + 1) + 3 * (j + 1) + 9 * (k + 1);
}

} // namespace

namespace {

void
faceCornersImpl (int face, int l, int& c0, int& c1)
{
  // The face lies at +-h/2 along axis a; its four corners are visited cyclically in the two other
  // axes (b, c) as (-,-), (+,-), (+,+), (-,+), so consecutive corners differ along one face edge.
  static const int cyc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const int a = face / 2;
  const int positive = face % 2;
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  auto corner = [&] (int m) {
    return (positive << a) | (cyc[m][0] << b) | (cyc[m][1] << c);
  };
  c0 = corner (l);
  c1 = corner ((l + 1) % 4);
}

struct CornerTable
{
  int c[6][4][2];
  CornerTable ()
  {
    for (int z = 0; z < 6; ++z)
      for (int l = 0; l < 4; ++l)
        faceCornersImpl (z, l, c[z][l][0], c[z][l][1]);
  }
};

const CornerTable kCorners;

} // namespace

void
faceCorners (int face, int l, int& c0, int& c1)
{
  c0 = kCorners.c[face][l][0];
  c1 = kCorners.c[face][l][1];
}

double
cornerValue (const double u[27], int c)
{
  // Corner c sits at (+-1/2, +-1/2, +-1/2) voxels; bit set means the + side, so the voxels around
  // it have offsets {0, 1} on that axis and {-1, 0} otherwise.
  const int x0 = (c & 1) ? 0 : -1, y0 = (c & 2) ? 0 : -1, z0 = (c & 4) ? 0 : -1;
  double s = 0.0;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        s += u[stencilIndex (x0 + i, y0 + j, z0 + k)];
  return 0.125 * s;
}

void
computeStencil (const double u[27], double h, double eps, CoVolumeStencil& out)
{
  double corners[8];
  for (int c = 0; c < 8; ++c)
    corners[c] = cornerValue (u, c);
  const double up = u[13];
  const double inv_h2 = 1.0 / (h * h);
  const double eps2 = eps * eps;
  double sum_grad = 0.0;
  for (int z = 0; z < 6; ++z)
  {
    const double uq = u[stencilIndex (kFaceOffsets[z][0], kFaceOffsets[z][1], kFaceOffsets[z][2])];
    for (int l = 0; l < 4; ++l)
    {
      int c0, c1;
      faceCorners (z, l, c0, c1);
      const double s0 = corners[c0], s1 = corners[c1];
      const double d_normal = uq - up;
      const double d_edge = s1 - s0;
      const double d_cross = s0 + s1 - up - uq;
      const double G = (d_normal * d_normal + d_edge * d_edge + d_cross * d_cross) * inv_h2;
      out.grad[z][l] = std::sqrt (G);
      out.grad_eps[z][l] = std::sqrt (eps2 + G);
      sum_grad += out.grad[z][l];
    }
  }
  const double mean = sum_grad / 24.0;
  out.m = 1.0 / std::sqrt (eps2 + mean * mean);
}

namespace {

/// Row r of A x.
inline double
rowProduct (const BandSystem& A, const std::vector<float>& x, long r)
{
  double s = static_cast<double> (A.diag[r]) * x[r];
  const int32_t* nb = &A.nbr[6 * r];
  for (int a = 0; a < 3; ++a)
  {
    // Face 2a (-) is the + face of the neighbour below; face 2a + 1 (+) is row r's own.
    if (const int32_t q = nb[2 * a]; q >= 0)
      s -= A.off[3 * q + a] * x[q];
    if (const int32_t q = nb[2 * a + 1]; q >= 0)
      s -= A.off[3 * r + a] * x[q];
  }
  return s;
}

} // namespace

void
BandSystem::multiply (const std::vector<float>& x, std::vector<float>& y) const
{
  y.resize (diag.size ());
  detail::parallelFor (static_cast<long> (diag.size ()), [&] (long r) { y[r] = static_cast<float> (rowProduct (*this, x, r)); });
}

namespace {

constexpr long kGrain = 4096;

/** The band system as the operator of conjugateGradient (solvers/pcg.h), in float storage. */
struct BandOperator
{
  const BandSystem& A;

  long size () const { return static_cast<long> (A.size ()); }
  double rhsSquaredNorm () const
  {
    return detail::parallelSum<double> (size (), kGrain, [&] (long b, long e) {
      double acc = 0.0;
      for (long i = b; i < e; ++i)
        acc += static_cast<double> (A.rhs[i]) * A.rhs[i];
      return acc;
    });
  }
  void residual (const std::vector<float>& x, std::vector<float>& r) const
  {
    detail::parallelFor (size (), [&] (long i) { r[i] = static_cast<float> (static_cast<double> (A.rhs[i]) - rowProduct (A, x, i)); }, kGrain);
  }
  /// q = A p and p.q in one pass over the band.
  double applyAndDot (const std::vector<float>& p, std::vector<float>& q) const
  {
    return detail::parallelSum<double> (size (), kGrain, [&] (long b, long e) {
      double acc = 0.0;
      for (long i = b; i < e; ++i)
      {
        const double qi = rowProduct (A, p, i);
        q[i] = static_cast<float> (qi);
        acc += p[i] * qi;
      }
      return acc;
    });
  }
  double inverseDiagonal (long i) const { return 1.0 / A.diag[i]; }
};

} // namespace

SolverReport
solvePCG (const BandSystem& A, std::vector<float>& x, double tolerance, int max_iterations)
{
  PCGOptions options;
  options.tolerance = tolerance;
  options.max_iterations = max_iterations;
  options.grain = kGrain;
  const long n = static_cast<long> (A.size ());
  const PCGReport cg = conjugateGradient (BandOperator {A}, x, options);
  SolverReport report;
  report.iterations = cg.iterations;
  // The recurrence residual drifts from b - A x in float arithmetic: report the true one.
  const double true2 = detail::parallelSum<double> (n, kGrain, [&] (long b, long e) {
    double acc = 0.0;
    for (long i = b; i < e; ++i)
    {
      const double ri = static_cast<double> (A.rhs[i]) - rowProduct (A, x, i);
      acc += ri * ri;
    }
    return acc;
  });
  const double b2 = cg.rhs_squared_norm;
  const double bnorm2 = b2 > 0.0 ? b2 : 1.0;
  report.relative_residual = std::sqrt (true2 / bnorm2);
  report.converged = true2 <= tolerance * tolerance * bnorm2;
  return report;
}

} // namespace numerics
} // namespace pcl_ext
