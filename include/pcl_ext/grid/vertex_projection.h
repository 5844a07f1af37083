// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file vertex_projection.h
  * \brief The one loop that moves mesh vertices onto the zero set of an implicit function by
  * Newton-type steps (LevelSetPDE: the RBF patches' projection step; TVSpline: f / |grad f|^2
  * along grad f). PCL-free. */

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

} // namespace numerics
} // namespace pcl_ext
