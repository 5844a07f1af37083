// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mesh_trimming.h
  * \brief Open a watertight reconstruction where there is no data: controlled hole filling and
  * trimming of open scans (issue 12).
  *
  * Every reconstruction is closed; a scan of a terrain, a room or a half-scanned object is not.
  * trimMesh cuts the surface along the line where the distance to the nearest sample reaches
  * \a distance (the cut runs through the triangles, the distance interpolated linearly along
  * their edges, so the boundary is a clean manifold loop, not a staircase of removed triangles),
  * and only in the regions it should open: a connected region of the surface farther than
  * \a distance from the data is a hole of diameter about twice its largest distance to the data
  * (the middle of a hole of radius R is R from its rim); holes up to \a max_hole_size stay
  * closed, larger ones are opened. Vertex fields (normals, colours, confidence) are interpolated
  * at the new boundary vertices.
  */

#include <pcl_ext/core/types.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <vector>

namespace pcl_ext {

struct TrimOptions
{
  /** World distance from the data beyond which the surface is removed (> 0). It must exceed the
    * gaps between neighbouring samples, or the surface between them goes too: kTrimSpacings
    * median nearest-neighbour spacings is a safe choice (defaultTrimDistance). */
  double distance = 0.0;
  /** World diameter up to which a hole stays closed; 0: every hole (a region beyond \a distance
    * deeper than kMinHoleDepth x distance) is opened (a plain trim). */
  double max_hole_size = 0.0;
  /** Points the surface must not keep (added only to close it, e.g. heightFieldSkirt): a region
    * beyond \a distance with a vertex nearer to one of them than to the data is opened whatever
    * its size. They do not count as data. */
  std::vector<Eigen::Vector3d> remove;
};

struct TrimResult
{
  std::size_t regions = 0;        ///< connected regions of the surface beyond the distance
  std::size_t opened = 0;         ///< of them, removed (larger than max_hole_size)
  std::size_t boundary_loops = 0; ///< boundary loops of the trimmed mesh
  std::size_t removed_triangles = 0; ///< triangles removed whole (cut ones not counted)
};

/** \brief Median nearest-neighbour spacings of the default trim distance. For uniform random
  * samples of density L the median distance between neighbours is 0.47 / sqrt(L) and the largest
  * gap of n samples has its middle about sqrt(ln n / pi) / sqrt(L) from them (1.66 / sqrt(L) for
  * n = 6000, 3.5 median spacings): 4 spacings keeps the sampled surface whole and cuts about as
  * far beyond the last samples. A judgement, not tuned on the corpus. */
constexpr double kTrimSpacings = 4.0;

/** \brief A region beyond the trim distance D is a hole only when its largest distance to the
  * data exceeds this many D (its middle well away from every sample): shallower regions are the
  * gaps of the sampling itself, never opened. */
constexpr double kMinHoleDepth = 1.5;

/** \brief kTrimSpacings x the median distance of the samples to their nearest neighbour. */
double defaultTrimDistance (const std::vector<Eigen::Vector3d>& samples);

/** \brief Trim \a mesh (world coordinates, triangles) as described in the file comment.
  * \return a failure (the mesh untouched) for no samples, a non-positive or non-finite distance,
  * a negative hole size, or a mesh that is not triangles; when the whole surface is beyond the
  * distance ("nothing is left"). */
numerics::Status trimMesh (const std::vector<Eigen::Vector3d>& samples, const TrimOptions& opt, pcl::PolygonMesh& mesh,
                           TrimResult* result = nullptr);

} // namespace pcl_ext
