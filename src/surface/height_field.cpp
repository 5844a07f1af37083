// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/height_field.h>

#include <pcl_ext/surface/mesh_trimming.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_ext {

numerics::Status
heightFieldSkirt (const std::vector<Eigen::Vector3d>& points, const HeightFieldOptions& opt, std::vector<Eigen::Vector3d>& skirt)
{
  using numerics::Status;
  skirt.clear ();
  if (points.size () < 3)
    return Status::failure ("a height field needs at least 3 points");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant (std::numeric_limits<double>::infinity ()), hi = -lo;
  for (const auto& p : points)
    if (p.allFinite ())
    {
      lo = lo.cwiseMin (p);
      hi = hi.cwiseMax (p);
    }
  const double wx = hi.x () - lo.x (), wy = hi.y () - lo.y ();
  if (!(wx > 0.0) || !(wy > 0.0) || !std::isfinite (wx + wy))
    return Status::failure ("the points span no area in x and y: not a height field");
  // The scan's own spacing: its x y area per point (a median nearest-neighbour distance is half
  // that for random samples, and would make the floor four times as dense as the scan).
  double s = opt.spacing > 0.0 ? opt.spacing : std::sqrt (wx * wy / static_cast<double> (points.size ()));
  // At most 4 million skirt points (a floor of 2000 x 2000): coarser for huge sparse tiles.
  s = std::max ({s, std::sqrt (wx * wy / 4e6), 1e-9 * std::max (wx, wy)});
  const double depth = opt.depth > 0.0 ? opt.depth : std::max (kSkirtDepthFraction * std::min (wx, wy), kSkirtDepthSpacings * s);
  const double floor_z = lo.z () - depth;

  // The terrain's height along the border: the highest point of each border cell (cells of 2
  // spacings), searched inwards when the scan does not reach the box's edge there.
  const double c = 2.0 * s;
  const int nx = std::max (1, static_cast<int> (std::ceil (wx / c))), ny = std::max (1, static_cast<int> (std::ceil (wy / c)));
  std::vector<double> top (static_cast<std::size_t> (nx) * ny, -std::numeric_limits<double>::infinity ());
  for (const auto& p : points)
    if (p.allFinite ())
    {
      const int i = std::min (nx - 1, static_cast<int> ((p.x () - lo.x ()) / c));
      const int j = std::min (ny - 1, static_cast<int> ((p.y () - lo.y ()) / c));
      double& t = top[static_cast<std::size_t> (j) * nx + i];
      t = std::max (t, p.z ());
    }
  const auto heightAt = [&] (int i, int j, int di, int dj) {
    for (int k = 0; k < std::max (nx, ny); ++k, i += di, j += dj)
    {
      if (i < 0 || j < 0 || i >= nx || j >= ny)
        break;
      const double t = top[static_cast<std::size_t> (j) * nx + i];
      if (std::isfinite (t))
        return t;
    }
    return lo.z ();
  };

  // Floor over the box, one spacing beyond it on every side.
  const int fx = static_cast<int> (std::ceil (wx / s)) + 2, fy = static_cast<int> (std::ceil (wy / s)) + 2;
  for (int j = 0; j <= fy; ++j)
    for (int i = 0; i <= fx; ++i)
      skirt.emplace_back (lo.x () - s + i * s, lo.y () - s + j * s, floor_z);
  // Walls one spacing outside the box, from the floor up to one spacing below the terrain.
  // At most 2000 points per wall column (a deep floor under a long narrow tile).
  const auto wall = [&] (double x, double y, double height) {
    const double dz = std::max (s, (height - floor_z) / 2000.0);
    for (double z = floor_z + dz; z < height - s; z += dz)
      skirt.emplace_back (x, y, z);
  };
  for (int i = 0; i <= fx; ++i)
  {
    const double x = lo.x () - s + i * s;
    const int ci = std::clamp (static_cast<int> ((x - lo.x ()) / c), 0, nx - 1);
    wall (x, lo.y () - s, heightAt (ci, 0, 0, 1));
    wall (x, hi.y () + s, heightAt (ci, ny - 1, 0, -1));
  }
  for (int j = 1; j < fy; ++j)
  {
    const double y = lo.y () - s + j * s;
    const int cj = std::clamp (static_cast<int> ((y - lo.y ()) / c), 0, ny - 1);
    wall (lo.x () - s, y, heightAt (0, cj, 1, 0));
    wall (hi.x () + s, y, heightAt (nx - 1, cj, -1, 0));
  }
  return Status::success ();
}

} // namespace pcl_ext
