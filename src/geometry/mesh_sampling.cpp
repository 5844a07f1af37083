// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/mesh_sampling.h>
#include <pcl_ext/geometry/mesh_topology.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

namespace pcl_ext {
namespace numerics {

namespace {

constexpr double kPi = 3.14159265358979323846;

/** Uniform double in [0, 1) from two 32-bit outputs (53 random bits), fully specified. */
double uniform01 (std::mt19937& rng)
{
  const std::uint32_t a = rng () >> 5; // 27 bits
  const std::uint32_t b = rng () >> 6; // 26 bits
  return (a * 67108864.0 + b) / 9007199254740992.0;
}

/** Standard normal by Box-Muller (one value per two uniforms, so the draw count is fixed). */
double gaussian (std::mt19937& rng)
{
  const double u1 = 1.0 - uniform01 (rng); // (0, 1]: log stays finite
  const double u2 = uniform01 (rng);
  return std::sqrt (-2.0 * std::log (u1)) * std::cos (2.0 * kPi * u2);
}

/** Uniform direction on the unit sphere (Archimedes: z uniform in [-1, 1]). */
Eigen::Vector3d randomDirection (std::mt19937& rng)
{
  const double z = 2.0 * uniform01 (rng) - 1.0;
  const double phi = 2.0 * kPi * uniform01 (rng);
  const double r = std::sqrt (std::max (0.0, 1.0 - z * z));
  return {r * std::cos (phi), r * std::sin (phi), z};
}

/** Any unit vector orthogonal to the unit vector \a n (deterministic). */
Eigen::Vector3d orthogonal (const Eigen::Vector3d& n)
{
  const Eigen::Vector3d axis = std::abs (n.x ()) < 0.9 ? Eigen::Vector3d::UnitX () : Eigen::Vector3d::UnitY ();
  return n.cross (axis).normalized ();
}

} // namespace

Status sampleMesh (const IndexedMesh& mesh, const SamplingOptions& options, SampledCloud& cloud)
{
  cloud = SampledCloud ();
  if (options.num_points == 0)
    return Status::failure ("the number of points must be positive");
  if (!(options.noise >= 0.0) || !(options.normal_noise_degrees >= 0.0 && options.normal_noise_degrees <= 180.0) ||
      options.holes < 0 || !(options.hole_radius >= 0.0) || !(options.outliers >= 0.0 && options.outliers <= 10.0) ||
      !(options.outlier_margin >= 0.0 && options.outlier_margin <= 100.0))
    return Status::failure ("noise, normal noise (degrees, [0, 180]), holes, hole radius, outliers ([0, 10]) and "
                            "outlier margin must be non-negative");

  // Face normals and the cumulative area table (area-weighted choice of the triangle).
  const std::size_t num_faces = mesh.triangles.size ();
  std::vector<double> cumulative (num_faces);
  std::vector<Eigen::Vector3d> face_normals (num_faces);
  double total = 0.0;
  for (std::size_t f = 0; f < num_faces; ++f)
  {
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d c = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross (mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double twice_area = c.norm ();
    face_normals[f] = twice_area > 0.0 ? Eigen::Vector3d (c / twice_area) : Eigen::Vector3d::Zero ();
    total += 0.5 * twice_area;
    cumulative[f] = total;
  }
  if (!(total > 0.0) || !std::isfinite (total))
    return Status::failure ("the mesh has no area");

  std::mt19937 rng (options.seed);
  const std::size_t n = options.num_points;
  std::vector<Eigen::Vector3d> clean (n);
  std::vector<Eigen::Vector3d> normals (n);

  // Phase 1: 3 uniforms per point. Triangle by area; (1 - sqrt r1, sqrt r1 (1 - r2), sqrt r1 r2)
  // is uniform over the triangle.
  for (std::size_t i = 0; i < n; ++i)
  {
    const double target = uniform01 (rng) * total;
    std::size_t f = static_cast<std::size_t> (std::upper_bound (cumulative.begin (), cumulative.end (), target) - cumulative.begin ());
    f = std::min (f, num_faces - 1);
    while (face_normals[f].isZero () && f > 0) // only reachable by rounding at target == total
      --f;
    const double s = std::sqrt (uniform01 (rng));
    const double r2 = uniform01 (rng);
    const Eigen::Vector3i& t = mesh.triangles[f];
    clean[i] = (1.0 - s) * mesh.vertices[t[0]] + s * (1.0 - r2) * mesh.vertices[t[1]] + s * r2 * mesh.vertices[t[2]];
    normals[i] = face_normals[f];
  }

  const double diagonal = boundingBoxDiagonal (mesh);

  // Phase 2: one uniform for the first hole seed, then farthest-point spreading (no randomness).
  std::vector<char> keep (n, 1);
  const std::size_t first_seed = std::min (n - 1, static_cast<std::size_t> (uniform01 (rng) * static_cast<double> (n)));
  if (options.holes > 0)
  {
    std::vector<double> sq_to_seeds (n, std::numeric_limits<double>::infinity ());
    std::size_t seed = first_seed;
    for (int h = 0; h < options.holes; ++h)
    {
      cloud.hole_centers.push_back (clean[seed]);
      std::size_t farthest = 0;
      for (std::size_t i = 0; i < n; ++i)
      {
        sq_to_seeds[i] = std::min (sq_to_seeds[i], (clean[i] - clean[seed]).squaredNorm ());
        if (sq_to_seeds[i] > sq_to_seeds[farthest])
          farthest = i;
      }
      seed = farthest;
    }
    const double r = options.hole_radius * diagonal;
    for (std::size_t i = 0; i < n; ++i)
      if (sq_to_seeds[i] <= r * r)
        keep[i] = 0;
  }

  // Phase 3: 4 uniforms per point (direction, Gaussian magnitude).
  const double sigma = options.noise * diagonal;
  std::vector<Eigen::Vector3d> noisy (clean);
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3d dir = randomDirection (rng);
    const double g = gaussian (rng);
    noisy[i] += sigma * g * dir;
  }

  // Phase 4: 2 uniforms per point: a direction uniform (by area) in the cap of half-angle max.
  const double cos_max = std::cos (options.normal_noise_degrees * kPi / 180.0);
  for (std::size_t i = 0; i < n; ++i)
  {
    const double cos_t = 1.0 - uniform01 (rng) * (1.0 - cos_max);
    const double phi = 2.0 * kPi * uniform01 (rng);
    if (options.normal_noise_degrees > 0.0)
    {
      const Eigen::Vector3d& nrm = normals[i];
      const Eigen::Vector3d t1 = orthogonal (nrm);
      const Eigen::Vector3d t2 = nrm.cross (t1);
      const double sin_t = std::sqrt (std::max (0.0, 1.0 - cos_t * cos_t));
      normals[i] = (cos_t * nrm + sin_t * (std::cos (phi) * t1 + std::sin (phi) * t2)).normalized ();
    }
  }

  cloud.drawn = n;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i])
    {
      cloud.points.push_back (noisy[i].cast<float> ());
      cloud.normals.push_back (normals[i].cast<float> ());
    }

  // Phase 5 (after every other phase, so the surface samples do not depend on it): 3 uniforms
  // for the position and a random direction per outlier.
  if (options.outliers > 0.0)
  {
    Eigen::Vector3d lo = mesh.vertices.front (), hi = lo;
    for (const auto& v : mesh.vertices)
    {
      lo = lo.cwiseMin (v);
      hi = hi.cwiseMax (v);
    }
    const Eigen::Vector3d pad = options.outlier_margin * (hi - lo);
    lo -= pad;
    hi += pad;
    const std::size_t count = static_cast<std::size_t> (std::llround (options.outliers * static_cast<double> (cloud.points.size ())));
    for (std::size_t i = 0; i < count; ++i)
    {
      Eigen::Vector3d q;
      for (int a = 0; a < 3; ++a)
        q[a] = lo[a] + uniform01 (rng) * (hi[a] - lo[a]);
      cloud.points.push_back (q.cast<float> ());
      cloud.normals.push_back (randomDirection (rng).cast<float> ());
    }
    cloud.outliers = count;
  }
  return Status::success ();
}

} // namespace numerics
} // namespace pcl_ext
