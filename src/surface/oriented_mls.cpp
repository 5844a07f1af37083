// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/core/parallel.h>
#include <pcl_ext/surface/mls_smoothing.h>

#include <Eigen/Dense>

#include <cmath>

namespace pcl_ext {
namespace detail {

void
smoothOrientedByMLS (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                     const numerics::NeighborSearch& search, double radius, std::vector<Eigen::Vector3d>& smoothed,
                     std::vector<Eigen::Vector3d>& smoothed_normals)
{
  const std::size_t n = points.size ();
  smoothed = points;
  smoothed_normals = normals;
  if (normals.size () != n || !(radius > 0.0))
    return;
  const double min_dot = std::cos (numerics::kSameSheetDegrees * M_PI / 180.0);
  const double inv_r2 = 1.0 / (radius * radius);
  // The quadric's basis in (u, v) / radius, O(1) within the radius: the conditioning test then
  // compares like with like.
  const double ir = 1.0 / radius;
  numerics::detail::parallelChunks (static_cast<long> (n), 256, [&] (long b, long e) {
    std::vector<int> idx;
    std::vector<double> sqd;
    for (long i = b; i < e; ++i)
    {
      const Eigen::Vector3d& p = points[i];
      const Eigen::Vector3d& ni = normals[i];
      search.radius (p, radius, idx, sqd);
      // The same sheet's neighbours (the point itself among them) and their weighted mean normal.
      Eigen::Vector3d m = Eigen::Vector3d::Zero ();
      int same = 0;
      for (std::size_t j = 0; j < idx.size (); ++j)
        if (normals[idx[j]].dot (ni) >= min_dot)
        {
          m += std::exp (-sqd[j] * inv_r2) * normals[idx[j]];
          ++same;
        }
      if (same < kMinSameSheet || m.squaredNorm () < 1e-24)
        continue;
      m.normalize ();
      // Heights h(u, v) along m in the tangent frame (t1, t2) at p: the weighted plane (order 1)
      // and quadric (order 2) fits.
      const Eigen::Vector3d a = std::abs (m.x ()) < 0.9 ? Eigen::Vector3d::UnitX () : Eigen::Vector3d::UnitY ();
      const Eigen::Vector3d t1 = m.cross (a).normalized ();
      const Eigen::Vector3d t2 = m.cross (t1);
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero ();
      Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero ();
      for (std::size_t j = 0; j < idx.size (); ++j)
      {
        if (normals[idx[j]].dot (ni) < min_dot)
          continue;
        const Eigen::Vector3d d = points[idx[j]] - p;
        const double u = d.dot (t1) * ir, v = d.dot (t2) * ir, h = d.dot (m);
        const double w = std::exp (-sqd[j] * inv_r2);
        Eigen::Matrix<double, 6, 1> phi;
        phi << 1.0, u, v, u * u, u * v, v * v;
        A.noalias () += w * phi * phi.transpose ();
        rhs.noalias () += w * h * phi;
      }
      double c0 = rhs (0) / A (0, 0); // the plane's height at p
      Eigen::Vector3d normal = m;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig (A, Eigen::EigenvaluesOnly);
      if (eig.eigenvalues ()(0) > kMinConditioning * eig.eigenvalues ()(5))
      {
        const Eigen::Matrix<double, 6, 1> c = A.ldlt ().solve (rhs); // in the scaled basis
        // A fit that would move the point farther than the radius is not the sheet's.
        if (std::abs (c (0)) < radius)
        {
          c0 = c (0);
          normal = (m - c (1) * ir * t1 - c (2) * ir * t2).normalized ();
        }
      }
      smoothed[i] = p + c0 * m;
      smoothed_normals[i] = normal;
    }
  });
}

} // namespace detail
} // namespace pcl_ext
