// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file vertex_projection.h
  * \brief The one loop that moves mesh vertices onto the zero set of an implicit function by
  * Newton-type steps (LevelSetPDE: the RBF patches' projection step; TVSpline: f / |grad f|^2
  * along grad f). PCL-free. */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief What happens to a vertex that ends farther than the limit from where it started. */
enum class ProjectionOvershoot
{
  /** Checked after every iteration: the vertex is pulled back onto the sphere of radius limit
    * around its start and is not moved again (LevelSetPDE: the Newton iteration left the local
    * RBF patch). */
  clamp_and_stop,
  /** Checked after the last iteration: the vertex goes back to its start (TVSpline: the
    * marching-cubes vertex is within a voxel of f = 0, a longer path left the cell's polynomial). */
  restore_at_end
};

/** \brief One iteration's steps: for every vertex i with active[i], either set step[i] (added to
  * the vertex) or clear active[i] (the vertex stops where it is: no data support, flat gradient).
  * Called once per iteration with all vertices, so it can evaluate them in one batch and in
  * parallel; \a step has the size of \a vertices. */
using ProjectionStep = std::function<void (const std::vector<Eigen::Vector3d>& vertices, std::vector<char>& active,
                                           std::vector<Eigen::Vector3d>& step)>;

/** \brief \a iterations rounds of \a step on \a vertices (in place), with the overshoot rule
  * \a overshoot at distance \a limit (same units as the vertices). */
void projectVertices (std::vector<Eigen::Vector3d>& vertices, int iterations, double limit,
                      ProjectionOvershoot overshoot, const ProjectionStep& step);

/** \brief Settings of projectOntoSamples. */
struct SampleProjectionParameters
{
  /** Nearest samples that define the local surface at a vertex. Default 8. */
  int neighbors = 8;
  /** Support radius of the weights (1 - d^2 / r^2)^4, as a multiple of the distance to the
    * farthest of those samples. Default 1 (the farthest has weight 0). */
  double width = 1.0;
  /** A vertex whose nearest sample is farther than this (unit frame) has no data there (a filled
    * hole) and stays. */
  double support = 0.0;
  /** A vertex ends at most this far from where it started (unit frame): clamped. */
  double limit = 0.0;
  /** Steps. Default 2. */
  int iterations = 2;
};

/** \brief Moves mesh vertices onto the algebraic point set surface of oriented samples
  * (Guennebaud and Gross, "Algebraic point set surfaces", SIGGRAPH 2007): at each step the sphere
  * (or plane) s(y) = u0 + u . y + u4 |y|^2 fitted in closed form to the nearest samples' positions
  * and normals with weights (1 - d^2 / r^2)^4, and the vertex moved to its nearest point on it.
  * The fit is exact on spheres (an implicit MLS surface's offset grows with its kernel:
  * doc/TUNING.md). The samples' normals are taken on the side of \a reference[i] (the surface's
  * normal at the vertex), so their global orientation does not matter. Vertices without a sample
  * within \a params.support stay; a vertex's total move is clamped at \a params.limit.
  * \param[in,out] vertices #V mesh vertices (unit frame)
  * \param[in] reference  #V directions orienting the samples' normals at each vertex
  * \param[in] points, normals the samples and their unit normals; \a search queries \a points
  * \return the number of vertices moved */
std::size_t projectOntoSamples (std::vector<Eigen::Vector3d>& vertices, const std::vector<Eigen::Vector3d>& reference,
                                const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                const NeighborSearch& search, const SampleProjectionParameters& params);

} // namespace numerics
} // namespace pcl_ext
