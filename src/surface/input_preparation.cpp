// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/input_preparation.h>

#include <Eigen/Eigenvalues>

namespace pcl_ext {

namespace detail {

numerics::Status
checkGeometry (const std::vector<Eigen::Vector3d>& points, std::size_t min_points)
{
  if (points.size () < min_points)
    return numerics::Status::failure ("the input has " + std::to_string (points.size ()) +
                                      " finite points; at least " + std::to_string (min_points) + " are needed");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (const auto& p : points)
    mean += p;
  mean /= static_cast<double> (points.size ());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (const auto& p : points)
    cov += (p - mean) * (p - mean).transpose ();
  cov /= static_cast<double> (points.size ());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es (cov);
  const Eigen::Vector3d ev = es.eigenvalues (); // ascending
  if (!(ev[2] > 1e-18))
    return numerics::Status::failure ("all input points coincide");
  if (ev[1] < 1e-12 * ev[2])
    return numerics::Status::failure ("the input points are collinear: they enclose no volume");
  if (ev[0] < 1e-12 * ev[2])
    return numerics::Status::failure ("the input points are coplanar: they enclose no volume");
  return numerics::Status::success ();
}

} // namespace detail

} // namespace pcl_ext
