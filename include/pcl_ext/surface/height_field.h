// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file height_field.h
  * \brief Close an open airborne scan (a terrain with buildings: a height field over x y, z up)
  * into a solid both methods can reconstruct, then open it again (issue 12, open scans).
  *
  * A single sheet encloses no volume: the level set shrinks it away ("the surface collapsed").
  * heightFieldSkirt returns the points of a floor below the lowest point, over the x y bounding
  * box, and of walls along the box's four sides up to the terrain; the scan plus the skirt bound
  * a slab, which is reconstructed like any closed object, and trimMesh with the skirt in
  * TrimOptions::remove takes the floor and walls off again, leaving the terrain with its border
  * as one boundary loop.
  */

#include <pcl_ext/core/types.h>

#include <vector>

namespace pcl_ext {

struct HeightFieldOptions
{
  /** Spacing of the added points, world units; <= 0: the scan's, sqrt (x y area / points), so
    * that the floor has about as many points as the scan. */
  double spacing = 0.0;
  /** Floor below the lowest point, world units; <= 0: kSkirtDepthFraction of the shorter side of
    * the x y box, at least kSkirtDepthSpacings spacings. */
  double depth = 0.0;
};

/** \brief The default floor depth: 5 % of the tile's shorter side (a square tile: thick enough at
  * any resolution over 40, two voxels at least), but at least 8 spacings. */
constexpr double kSkirtDepthFraction = 0.05;
constexpr double kSkirtDepthSpacings = 8.0;

/** \brief The skirt of \a points (see the file comment) in \a skirt.
  * \return a failure for fewer than 3 points or a degenerate x y extent. */
numerics::Status heightFieldSkirt (const std::vector<Eigen::Vector3d>& points, const HeightFieldOptions& opt,
                                   std::vector<Eigen::Vector3d>& skirt);

} // namespace pcl_ext
