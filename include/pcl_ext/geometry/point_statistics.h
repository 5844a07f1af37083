// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file point_statistics.h
  * \brief Statistics of a point set through the NeighborSearch: sample spacing and noise. Used by
  * both methods (LevelSetPDE's smoothing decision and fairing distance, TVSpline's weights). */

#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Sample spacing and noise of a point set, from the PCA of neighbourhoods. */
struct NoiseEstimate
{
  double spacing = 0.0; ///< median distance to the neighbours (unit frame)
  double sigma = 0.0;   ///< median RMS distance of the neighbours to their PCA plane (unit frame)
  double ratio () const { return spacing > 0.0 ? sigma / spacing : 0.0; }
};

/** Two samples lie on the same sheet (for the oriented noise estimate and LevelSetPDE's
  * sheet-by-sheet smoothing) when their normals differ by at most this. The corpus' noisy normals
  * lie within 15 degrees of the truth, a thin part's two sides within 180. */
constexpr double kSameSheetDegrees = 60.0;

/** \brief Estimate spacing and noise on up to \a samples evenly spread points, k neighbours each.
  * On a smooth clean surface sigma / spacing is a few hundredths (curvature only); noise of the
  * order of the spacing gives a ratio of the order of 0.5. With oriented \a normals (one per
  * point, or null), sigma is measured over the neighbours whose normals lie within kSameSheetDegrees of
  * the point's only: the two sides of a wall thinner than the neighbourhood (a sparse blade) are
  * then not read as noise. */
NoiseEstimate estimateNoise (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search,
                             int k = 16, int samples = 2000, const std::vector<Eigen::Vector3d>* normals = nullptr);

/** \brief Unit normal of the least-squares plane through \a points[\a indices] (the eigenvector of
  * the smallest eigenvalue of their covariance; either sign). */
Eigen::Vector3d pcaNormal (const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices);

/** \brief Mean distance from a point to its nearest other point, over every \a stride-th point
  * (unit frame; 0 for fewer than two points). */
double nearestSpacing (const std::vector<Eigen::Vector3d>& points, const NeighborSearch& search,
                       int stride = 7);

/** \brief How consistently \a normals are oriented: among the nearly parallel (|cos| > 0.7) pairs
  * of a point and its 8 nearest neighbours (up to 4096 evenly spread points), the fraction that
  * point opposite ways. About 0 for oriented normals of a smooth surface, about 0.5 for random
  * signs; thin parts sampled sparsely give some (neighbours across the part). */
double orientationDisagreement (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                const NeighborSearch& search);

/// orientationDisagreement above which the methods warn that the normals look unoriented. The
/// validation corpus (bench/results/corpus_unified_pcg.md inputs, normals oriented) stays under it
/// on 95 of 96 inputs; rotor-sparse (thin blades, 4 000 points) gives 0.22.
constexpr double kOrientationDisagreementWarning = 0.1;
/// orientationDisagreement above which the normals are treated as unoriented: pcl::TVSpline refuses
/// them and pcl::LevelSetPDE ignores them (PCA normals instead). Random signs give about 0.5; the
/// corpus' highest, rotor-sparse, 0.22.
constexpr double kOrientationDisagreementUnoriented = 0.35;

} // namespace numerics
} // namespace pcl_ext
