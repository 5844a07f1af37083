// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file sample_coverage.h
  * \brief How much of its data a reconstructed surface passes by (PCL-free): the classes' warning
  * "part of the data is not on it" and LevelSetPDE's choice between a free and a simple-point flow
  * (level_set_pde/solver.h simple_erosion_on_lost_data) both read it.
  */

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Share of \a samples within \a distance of a vertex of \a vertices (the same frame):
  * how much of the data a surface passes by. Each sample is taken as the centroid of its
  * kCoverageNeighbours nearest samples (itself included), so that noise across the surface, which
  * a reconstruction is meant to smooth away, does not count as data off it, while a part the
  * surface lost, whose samples are off it together, does. Measured on every stride-th sample, at
  * most about kCoverageQueries of them. 0 without vertices. */
double sampleCoverage (const std::vector<Eigen::Vector3d>& samples, const std::vector<Eigen::Vector3d>& vertices,
                       double distance);

/** Distance, in finest voxels (LevelSetPDE's cell, TVSpline's mesh voxel), within which a sample
  * counts as on the surface: the classes' kMinCoverage / kIncompleteCoverage (surface/
  * vertex_attributes.h, with the reasons for 3). */
constexpr double kCoverageVoxels = 3.0;
/** Samples averaged per point by sampleCoverage (itself and its 7 nearest): Gaussian noise
  * across the surface shrinks by sqrt(8). The 20 000-point unit sphere with noisy normals of
  * ../shared/data (radial noise 4 % of the radius) read 88.6 % point by point within 3 voxels of
  * TVSpline's surface at 40 cells, which lies within 0.034 of the sphere on 98 % of its vertices,
  * and warned; averaged, 97.3 %. doc/TUNING.md "kIncompleteCoverage". */
constexpr int kCoverageNeighbours = 8;
/** sampleCoverage measures the share on at most about this many evenly strided samples (a share
  * to within a few tenths of a per cent; 10^6 samples cost 10^5 queries). */
constexpr long kCoverageQueries = 100000;

} // namespace numerics
} // namespace pcl_ext
