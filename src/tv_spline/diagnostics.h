// SPDX-License-Identifier: BSD-3-Clause
// TVSpline's diagnostics of the result (private to the numerics library).
#pragma once

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** Components of \a mesh (labels per triangle in \a label) and which of them too few input points
  * support (\a unsupported, one flag per component); returns the number of components. Each point
  * within \a distance of the mesh counts for the component of its nearest vertex, and a component
  * needs at least max(min_points, min_fraction * #points) of them. */
std::size_t countUnsupported (const IndexedMesh& mesh, const std::vector<Eigen::Vector3d>& points, double distance,
                              std::size_t min_points, double min_fraction, std::vector<int>& label,
                              std::vector<char>& unsupported);


} // namespace detail
} // namespace numerics
} // namespace pcl_ext
