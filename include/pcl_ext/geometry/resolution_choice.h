// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file resolution_choice.h
  * \brief The automatic finest cell of both methods (issue 21): derived from the samples - their
  * spacing, their noise and the thinnest parts and narrowest gaps they show - instead of a cell
  * count fixed before the data is seen. doc/ARCHITECTURE.md ("Resolution") gives the rule and
  * its reasons. */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Constants of the rule, in cells of the finest level (each method has its own:
  * LevelSetPDEParameters::auto_resolution, TVSplineParameters::auto_resolution; these defaults are
  * LevelSetPDE's). */
struct ResolutionRule
{
  /** Cells per mean nearest-sample spacing where nothing thin asks for more: the density's cell
    * is spacing / cells_per_spacing. */
  double cells_per_spacing = 0.85;
  /** Never finer than spacing / max_cells_per_spacing, whatever a thin part asks: cells much
    * smaller than the gaps between samples let the surface fall through them (LevelSetPDE's
    * vanish, kSparseSpacingCells) or grow handles between them (TVSpline). */
  double max_cells_per_spacing = 1.0;
  /** The thinnest part or narrowest gap the samples show gets at least this many cells across. */
  double feature_cells = 6.0;
  /** Bounds of the result (cells along the longest side of the unit frame); a maximum below the
    * minimum wins. */
  int min_resolution = 32;
  int max_resolution = 512;
  /** The result is rounded up to a multiple of this. */
  int multiple = 8;
  /** > 0: never more than min_resolution * sqrt(N / count_reference) cells for N samples (the
    * spacing of a surface of fixed size), that bound rounded to the nearest multiple (a few
    * samples short of the reference, 63.99, keep 64 instead of dropping a step to 56): a method
    * validated at min_resolution on inputs of count_reference samples keeps that resolution there,
    * whatever the shape's size in its box, and denser inputs get finer cells (fewer samples: see
    * sparse_min_resolution). 0 (default): no such bound. */
  double count_reference = 0.0;
  /** > 0 (with count_reference): below count_reference samples the minimum falls with the count
    * bound, min_resolution * sqrt(N / count_reference), down to this many cells: a sparse input
    * gets cells that fit its samples instead of the minimum validated on denser ones. 0 (default):
    * min_resolution holds whatever the count. */
  int sparse_min_resolution = 0;
};

/** \brief What chooseResolution decided, and from what (unit-frame lengths). */
struct ResolutionChoice
{
  int resolution = 0;           ///< the finest cells along the longest side (0: not chosen)
  double spacing = 0.0;         ///< mean distance from a sample to its nearest other sample
  double sigma = 0.0;           ///< noise: median RMS distance of neighbourhoods to their PCA plane
  /** Thinnest feature (thickness of a thin part or width of a gap) shown by enough samples; 0 when
    * none is thinner than feature_cells density cells. */
  double feature = 0.0;
  std::size_t feature_samples = 0; ///< sampled points that see such a feature across their normal
  int density_resolution = 0;   ///< cells_per_spacing / spacing
  int feature_resolution = 0;   ///< feature_cells / feature (0: no feature asked)
  int cap_resolution = 0;       ///< min(max_cells_per_spacing / spacing, max_resolution, count cap)
  int count_resolution = 0;     ///< min_resolution * sqrt(N / count_reference), to the nearest multiple (0: no count_reference)
  /** Which bound decided: "spacing", "feature", "density cap", "sample count", "max_resolution",
    * "min_resolution", "sparse minimum" (the count bound below min_resolution, at least
    * sparse_min_resolution). */
  std::string limited_by;
  double seconds = 0.0;         ///< wall time of the choice (set by the caller that times it)
  /** One line for summaries and warnings ("304 (automatic, limited by feature): samples 1.68 cells
    * apart, ..."): the resolution, spacing, feature and noise in its cells, the bound that decided. */
  std::string describe () const;
};

/** \brief Choose the finest resolution for \a points (unit frame) under \a rule.
  *
  * resolution = clamp(max(density, feature), min_resolution, min(cap, max_resolution)), rounded
  * up to rule.multiple (but not across the cap), with min_resolution lowered for a sparse input
  * (rule.sparse_min_resolution) and density = cells_per_spacing / spacing, cap = max_cells_per_spacing /
  * spacing, feature = feature_cells / f. f is the thinnest feature seen by at least
  * max(10, 0.2 %) of up to 20 000 evenly spread samples: a sample sees one when another sample
  * lies within 45 degrees of its normal line on a facing sheet (normal lines within 45 degrees:
  * the other side of a thin part, the far wall of a gap, the far side of a tube; not the other
  * wall of a concave crease), farther than max(spacing, 4 sigma) along it (closer is the sample's
  * own sheet and its noise); its feature is the median distance along the line of those samples.
  * \a normals: one per point, unit or not, any sign (only the normal line is used); empty: PCA
  * normals of the 10 nearest samples.
  * \a search answers in the same unit frame. */
ResolutionChoice chooseResolution (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                   const NeighborSearch& search, const ResolutionRule& rule);

/** \brief Check \a rule (positive constants, cap >= cells per spacing, bounds in [8, 1024]). */
Status validate (const ResolutionRule& rule);

} // namespace numerics
} // namespace pcl_ext
