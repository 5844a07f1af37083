// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/geometry/point_statistics.h>
#include <pcl_ext/core/types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Wendland C2 kernel phi(r) = (1 - r)^4_+ (4 r + 1), positive definite in R^3. */
inline double wendlandC2 (double r) { if (r >= 1.0) return 0.0; const double a = 1.0 - r; return a * a * a * a * (4.0 * r + 1.0); }

/** \brief Parameters of the local RBF distance (doc/LEVEL_SET_PDE.md section 2). */
struct RbfDistanceParameters
{
  /** Neighbours per local patch, including the centre. Default 12, range [4, 64]. */
  int k_neighbors = 12;
  /** Kernel support delta as a multiple of the patch radius (distance to the farthest neighbour).
    * Default 2.0, range [1.2, 4]. */
  double support_factor = 2.0;
  /** Off-surface offset eta as a multiple of the local spacing (mean neighbour distance).
    * Default 0.75, range [0.25, 1]. */
  double offset_factor = 0.75;
  /** Radius of the partition-of-unity weight of a patch, as a multiple of its radius.
    * Default 1.5, must stay below support_factor. */
  double blend_factor = 1.5;
  /** Number of nearest patches blended at a query point. Default 6, range [1, 16]
    * (doc/TUNING.md). */
  int blend_patches = 6;
  /** Tikhonov regularisation of the local systems, relative to the diagonal. Default 1e-9. */
  double regularization = 1e-9;
};

/** \brief What the distance field says at one point. */
struct RbfSample
{
  /** Smooth unsigned distance to the underlying surface (unit frame). */
  double distance = 0.0;
  /** Mean curvature (sum of principal curvatures, 1/length) of the data: the blend of the patches'
    * zero-set curvatures at their centres, each oriented so that the normal points along the
    * reference direction passed to evaluate(); 0 if unsupported. */
  double curvature = 0.0;
  /** Newton step x <- x + step onto the zero set of the local interpolants (orientation free). */
  Eigen::Vector3d projection_step = Eigen::Vector3d::Zero ();
  /** True when at least one patch covers the point (distance comes from the RBF, not from the
    * Euclidean distance to the nearest sample). */
  bool supported = false;
};

/** \brief Smooth distance to the data from local RBF interpolants blended by a partition of unity.
  *
  * Every input point is the centre of a patch made of its k nearest neighbours p_j. On each patch
  * F_i(x) = sum_j lambda_j phi(|x - x_j| / delta_i) interpolates F = 0 at p_j and F = +-eta at
  * p_j +- eta n_j, with n_j the given normal or a PCA normal flipped to agree with the centre's
  * (only |F| and orientation-free quantities are used, so no global orientation is needed).
  * d(x) = sum_i w_i |F_i| / |grad F_i| / sum_i w_i near the data, the Euclidean distance to the
  * nearest sample elsewhere (and never more than it).
  * \note Based on Franchini, Morigi, Sgallari, NMTMA 3(4) 2010, section on local RBF interpolants;
  * Wendland, Adv. Comput. Math. 4 (1995) for the kernel.
  */
class RbfDistance
{
public:
  /** \brief Build all patches.
    * \param[in] points  #P points in the unit frame
    * \param[in] normals #P normals (need not be oriented, may be empty: PCA normals are used;
    *                    zero or non-finite entries are replaced by PCA normals)
    * \param[in] search  neighbour queries on \a points (kept by reference for evaluate())
    * \param[in] params  see RbfDistanceParameters
    * \param[in] progress called between blocks of points with (fraction, "rbf patches") on the
    *                     calling thread; returning false stops the build (Status "cancelled") */
  Status build (const std::vector<Eigen::Vector3d>& points,
                const std::vector<Eigen::Vector3d>& normals,
                const NeighborSearch& search,
                const RbfDistanceParameters& params,
                const ProgressCallback& progress = {});

  /** \brief Evaluate at \a x (unit frame). \a reference orients the curvature (e.g. grad u);
    * with \a want_curvature false the Hessians are skipped. Thread safe. */
  RbfSample evaluate (const Eigen::Vector3d& x, const Eigen::Vector3d& reference,
                      bool want_curvature) const;

  /** \brief evaluate() at many points. Points are grouped in cubes of side \a block and each cube
    * asks the search once for its candidate points (radius query) instead of one kNN query per
    * point; results are identical to evaluate() except where a point's nearest sample lies outside
    * the cube's candidate radius, where it falls back to evaluate().
    * \param[in] x  #X points;  reference  #X orientations or empty;  out  #X samples. */
  void evaluateBatch (const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& reference,
                      bool want_curvature, double block, std::vector<RbfSample>& out) const;

  /** \brief Distance only (cheaper). */
  double distance (const Eigen::Vector3d& x) const;

  /** \brief Value and gradient of patch \a i at \a x (for tests of the interpolation conditions). */
  double patchValue (std::size_t i, const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr) const;

  /** \brief The samples the field was built on (unit frame). */
  const std::vector<Eigen::Vector3d>& points () const { return *points_; }
  /** \brief The neighbour queries the field was built with. */
  const NeighborSearch& search () const { return *search_; }
  /** \brief Mean spacing between neighbouring samples (unit frame). */
  double meanSpacing () const { return mean_spacing_; }
  std::size_t numPatches () const { return patches_.size (); }
  /** \brief The (patch-consistent) normal used at point \a i. */
  const Eigen::Vector3d& normal (std::size_t i) const { return normals_[i]; }

private:
  struct Patch
  {
    int first = 0;       ///< offset into weights_ (3 k per patch; members_ at first / 3)
    int count = 0;       ///< number of points in the patch
    double delta = 0.0;  ///< kernel support radius
    double radius = 0.0; ///< partition-of-unity support radius
    double curvature = 0.0; ///< mean curvature of the zero set at the centre, w.r.t. its normal
    double eta = 0.0;       ///< off-surface offset
  };
  /** The three nodes p, p + eta n, p - eta n of member 2 j + flip (n the normal of j, negated if flip). */
  void patchNodes (int32_t member, double eta, Eigen::Vector3d* node) const
  {
    const Eigen::Vector3d& p = (*points_)[member >> 1];
    const Eigen::Vector3d n = (member & 1) ? Eigen::Vector3d (-normals_[member >> 1]) : normals_[member >> 1];
    node[0] = p;
    node[1] = p + eta * n;
    node[2] = p - eta * n;
  }

  /** Blend the patches of the candidate points \a idx (nearest first, squared distances \a sqd). */
  RbfSample blend (const Eigen::Vector3d& x, const Eigen::Vector3d& reference, bool want_curvature,
                   const int* idx, const double* sqd, std::size_t count) const;
  void evalPatch (const Patch& patch, const Eigen::Vector3d& x, double& f, Eigen::Vector3d& grad,
                  Eigen::Matrix3d* hessian) const;

  const std::vector<Eigen::Vector3d>* points_ = nullptr;
  const NeighborSearch* search_ = nullptr;
  RbfDistanceParameters params_;
  std::vector<Patch> patches_;
  std::vector<int32_t> members_;         ///< k per patch: 2 * point index + normal flip (the nodes are rebuilt)
  std::vector<float> weights_;           ///< lambda per node (float: the peak memory is here and in the band)
  std::vector<Eigen::Vector3d> normals_; ///< normal used at each point
  double mean_spacing_ = 0.0;
  double max_radius_ = 0.0;     ///< largest partition-of-unity radius
  double typical_radius_ = 0.0; ///< 90th percentile of the radii (sizes the batch candidate radius)
};

} // namespace numerics
} // namespace pcl_ext
