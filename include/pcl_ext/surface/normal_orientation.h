// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file normal_orientation.h
  * \brief Normals for methods that need them oriented (pcl::TVSpline): PCA estimation with
  * pcl::NormalEstimationOMP and a globally consistent outward orientation taken from a coarse
  * pcl::LevelSetPDE field, which needs no normals.
  */

#include <pcl_ext/core/types.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <functional>
#include <string>

namespace pcl_ext {

/** \brief Options of estimateOrientedNormals() and orientNormals(). */
struct NormalOrientationOptions
{
  /** Nearest neighbours of the PCA normal (pcl::NormalEstimationOMP::setKSearch) and of the
    * propagation graph. Default 16, range [3, 256]. */
  int k_neighbors = 16;
  /** Threads of pcl::NormalEstimationOMP; 0 = OpenMP's default. Default 2. */
  int threads = 2;
  /** Resolution of the coarse pcl::LevelSetPDE whose signed field orients the normals (cells
    * along the longest side of the bounding box). Default 128, range [16, 1024]. (At 64 the field
    * misses thin parts: on the 50 000-point elephant without normals 26 785 of the orientations
    * came from propagation and TVSpline returned chi -64; at 128, 11 301 and chi -4 as the truth.) */
  int field_resolution = 128;
  /** When the field's surface passes within 3 of its voxels of fewer than this share of the
    * points (most of a part thinner than its cells pinched off, and the points on it would be
    * oriented by propagation alone, across thin walls), compute it again at pcl::LevelSetPDE's
    * automatic resolution (the cells the samples ask for) and use that field when its surface
    * passes by more of the points; 0: never. Default 0.8, [0, 1]. Chosen on the corpus' 16 inputs without normals (TVSpline; doc/TUNING.md
    * "refine_field_coverage"): five are under 95 % at 128 (rotor 58.8 %, dino 87.3, elephant 89.7,
    * triceratops 90.9, couplingdown 92.9); refining all five lifts the rotor's F@1% from 0.875 to
    * 0.985 (its automatic field, 248, covers 98.3 %) but turns dino and triceratops wrong (chi -2
    * and 0 for 2: claws and horns thinner than TVSpline's cells then come with both sides'
    * normals); refining only where most of a part is lost keeps both. */
  double refine_field_coverage = 0.8;
  /** Levels of that level set; <= 0 keeps pcl::LevelSetPDE's default. Default -1. */
  int field_levels = -1;
  /** The field decides a point's orientation only where |cos| of the angle between the normal and
    * the field gradient is at least this; elsewhere (thin parts, creases, points outside the
    * field's band) the orientation is propagated from decided neighbours. Default 0.3, [0, 1). */
  double min_agreement = 0.3;
  /** Called with (fraction, phase); returning false cancels (the functions return false). */
  std::function<bool (double, const std::string&)> progress;
};

/** \brief What estimateOrientedNormals() / orientNormals() did. Counts are numbers of points. */
struct NormalOrientationResult
{
  std::size_t input_points = 0;      ///< points of the input cloud
  std::size_t non_finite_points = 0; ///< of those, with a non-finite x, y or z: dropped
  std::size_t output_points = 0;     ///< points written, each with a finite unit normal
  std::size_t estimated = 0;         ///< normals estimated by PCA (all, or the input's invalid ones)
  std::size_t invalid_pca = 0;       ///< PCA gave no usable normal (zero or NaN; isolated or coincident points)
  std::size_t replaced_by_field = 0; ///< of those, the normal was set to the field gradient
  std::size_t dropped = 0;           ///< of those, no usable field gradient either: the point was dropped
  std::size_t oriented_by_field = 0; ///< orientation decided by the field gradient
  std::size_t propagated = 0;        ///< orientation propagated from decided neighbours
  std::size_t unresolved = 0;        ///< neither: orientation left as PCA (or the input) gave it
  /** Why the coarse level set gave no field ("" when it did): an open scan encloses no volume.
    * The orientation was then propagated from seeds (\a seeded), not decided by a field. */
  std::string field_error;
  std::size_t seeded = 0;            ///< without a field: parts seeded by their point farthest from the centroid
  std::size_t flipped = 0;           ///< normals reversed (by the field or by propagation)
  int field_resolution = 0;          ///< resolution of the field used (0: no field)
  double field_coverage = 0.0;       ///< share of the points its surface passes by (LevelSetPDE's sample_coverage)
  bool field_refined = false;        ///< the field at the automatic resolution was used (refine_field_coverage)
  int refined_field_resolution = 0;  ///< resolution of the second field, when one was computed
  double refined_field_coverage = 0.0; ///< its coverage (0 when it failed)
  double field_seconds = 0.0;        ///< the level set(s)
  double estimation_seconds = 0.0;   ///< PCA normals
  double orientation_seconds = 0.0;  ///< field queries and propagation
};

/** \brief Estimate normals of \a cloud and orient them outward consistently over the whole cloud.
  *
  * 1. PCA normals with pcl::NormalEstimationOMP on the \a opts.k_neighbors nearest neighbours.
  * 2. A coarse pcl::LevelSetPDE (no normals needed) gives a signed distance field f, negative
  *    inside. A normal is flipped when its dot product with the central-difference gradient of f
  *    is negative; the field decides only where the point lies inside the field's band, |grad f|
  *    is not degenerate and the normal agrees with the gradient up to \a opts.min_agreement.
  *    A field whose surface leaves more than 20 % (\a opts.refine_field_coverage) of the points off it
  *    is computed again at the automatic resolution and replaced when that one passes by more.
  * 3. The remaining points take the orientation of their decided neighbours, propagated along the
  *    k-nearest-neighbour graph in order of decreasing |n_i . n_j| (a maximum spanning forest
  *    rooted at the decided points, as in Hoppe et al. 1992), except that an edge across (its
  *    direction within 45 degrees of the normal line of either end: the other side of a thin
  *    wall, as parallel as a neighbour on the same side and oriented the opposite way) is taken
  *    only when no other edge reaches the point. Points no decided point reaches are counted as
  *    unresolved and keep the PCA orientation.
  * When the level set fails (an open scan, a single sheet: they enclose no volume), step 2 is
  * skipped and result->field_error says why: each connected part of the k-NN graph is seeded by
  * its point farthest from the centroid of the cloud whose normal agrees with the direction away
  * from the centroid (|cos| >= min_agreement), turned away from it (right for the extreme point of
  * a shape seen from outside), and propagated as in 3; with no such point at all (a flat sheet)
  * the call fails.
  * A point whose PCA normal is zero or non-finite gets the normalised field gradient if that is
  * usable (replaced_by_field), otherwise it is dropped (dropped). Points with non-finite
  * coordinates are dropped. \a out has no NaN and every normal has unit length; its curvature is
  * PCL's surface variation (0 for a replaced normal).
  *
  * \param[in] cloud input points (any order; non-finite points allowed)
  * \param[out] out finite points with oriented unit normals (order of \a cloud kept)
  * \param[in] opts options
  * \param[out] result counts and times (may be null)
  * \return a failure (with the reason; \a out empty) when the cloud has fewer than 10 finite
  *         points, the level set failed and no seed was found (a flat sheet), the options are
  *         invalid or \a opts.progress cancelled.
  */
numerics::Status
estimateOrientedNormals (const pcl::PointCloud<pcl::PointXYZ>& cloud, pcl::PointCloud<pcl::PointNormal>& out,
                         const NormalOrientationOptions& opts = {}, NormalOrientationResult* result = nullptr);

/** \brief Re-orient the normals \a cloud already has, keeping their directions.
  *
  * Like estimateOrientedNormals(), but only the input's zero or non-finite normals are estimated
  * by PCA; every normal is then normalised and oriented as above. Points with non-finite
  * coordinates, and points whose normal can be neither estimated nor taken from the field, are
  * removed from \a cloud. On failure \a cloud is left unchanged.
  */
numerics::Status
orientNormals (pcl::PointCloud<pcl::PointNormal>& cloud, const NormalOrientationOptions& opts = {},
               NormalOrientationResult* result = nullptr);

/** \brief Where pcl::TVSpline's normals come from for a cloud (the one rule of pcd_to_mesh and the
  * benchmark). */
enum class NormalSource
{
  input,    ///< every finite point has a valid normal: used as given
  orient,   ///< some have none (TVSpline rejects a zero or non-finite normal), or re-orientation was
            ///< asked for: orientNormals() estimates the missing ones and orients all
  estimate  ///< no valid normal at all: estimateOrientedNormals()
};

/** \brief The rule above, from the counts of finite points and of those with a valid (finite,
  * non-zero) normal; \a reorient forces orient when there are normals. */
NormalSource chooseNormalSource (std::size_t finite_points, std::size_t valid_normals, bool reorient = false);

/** \brief Counts for chooseNormalSource(): finite points of \a cloud, and those with a finite
  * normal longer than 1e-6. */
void countNormals (const pcl::PointCloud<pcl::PointNormal>& cloud, std::size_t& finite_points,
                   std::size_t& valid_normals);

} // namespace pcl_ext
