// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

/** \file mesh_sampling.h
  * \brief Reproducible point clouds sampled from triangle meshes (the `sample_mesh` tool, the
  * benchmark's inputs and metrics, the tests' fixtures can use it too). PCL-free; writing the
  * samples to a file: io/cloud_io.h (saveSamples).
  *
  * Reproducibility: every random number comes from one std::mt19937 seeded with the user's seed
  * and is turned into doubles by code in this file (not by std::*_distribution, whose output is
  * implementation-defined), so the same arguments give the same points on every standard library.
  * Every phase draws the same number of values whatever the options, so e.g. the clean positions
  * and the hole locations do not change when only the noise level changes.
  */

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief What to sample and how to perturb it. */
struct SamplingOptions
{
  /** Points drawn before holes are cut (area-weighted, uniform barycentric). Must be > 0. */
  std::size_t num_points = 10000;
  /** Seed of the std::mt19937. */
  std::uint32_t seed = 1;
  /** Standard deviation of the position noise as a fraction of the bounding-box diagonal: each
    * point moves by N(0, noise * diagonal) along a uniformly random direction. 0 = none. */
  double noise = 0.0;
  /** Normals are tilted uniformly within a spherical cap of this half-angle (degrees, [0, 180]).
    * 0 = exact face normals. */
  double normal_noise_degrees = 0.0;
  /** Number of holes: all points within hole_radius of a seed are removed. Seeds are spread by
    * farthest-point sampling from a random first sample, so holes do not overlap. */
  int holes = 0;
  /** Hole radius as a fraction of the bounding-box diagonal. */
  double hole_radius = 0.06;
  /** Outliers added after the surface samples, as a fraction of the points kept: positions
    * uniform in the mesh's bounding box enlarged by outlier_margin of its size on every side,
    * normals uniformly random. 0 = none. */
  double outliers = 0.0;
  /** Enlargement of the box the outliers are drawn in, fraction of the box size per side. */
  double outlier_margin = 0.1;
};

/** \brief Sampled points. P  #P positions;  N  #P unit normals (outward face normals, perturbed). */
struct SampledCloud
{
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  /** Positions (before noise) of the hole seeds, for reports and tests. */
  std::vector<Eigen::Vector3d> hole_centers;
  /** Points drawn before the holes were cut. */
  std::size_t drawn = 0;
  /** Outliers appended (the last \a outliers entries of points/normals). */
  std::size_t outliers = 0;
};

/** \brief Sample \a options.num_points points from \a mesh (see the file comment for the
  * reproducibility guarantees). Fails on bad options or a mesh without area. */
Status sampleMesh (const IndexedMesh& mesh, const SamplingOptions& options, SampledCloud& cloud);

} // namespace numerics
} // namespace pcl_ext
