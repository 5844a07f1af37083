// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/numerics/implicit_field.h>
#include <pcl_ext/numerics/level_set_pde_solver.h>
#include <pcl_ext/numerics/types.h>

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief A tricubic uniform B-spline function on a box (unit frame).
  *
  * f(x) = sum_ijk c_ijk B_i(x) B_j(y) B_k(z). The box has cells[a] cells of side h along axis a,
  * starting at origin; cells[a] + 3 coefficients per axis (z fastest in coef). In cell i with local
  * t in [0, 1) the four non-zero basis functions are those of coefficients i .. i + 3
  * (TV_SPLINE.md section 2).
  */
struct BSplineVolume
{
  Eigen::Vector3d origin = Eigen::Vector3d::Zero ();
  double h = 1.0;
  std::array<int, 3> cells {{1, 1, 1}};
  std::vector<double> coef;

  int size (int axis) const { return cells[axis] + 3; }
  std::size_t numCoefficients () const
  {
    return static_cast<std::size_t> (size (0)) * size (1) * size (2);
  }
  std::size_t index (int i, int j, int k) const
  {
    return (static_cast<std::size_t> (i) * size (1) + j) * size (2) + k;
  }
  /** \brief f(x), and its gradient if \a gradient is given. Points outside the box are evaluated
    * on the polynomial of the nearest cell. */
  double evaluate (const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr) const;
  /** \brief The same function on cells twice as small (exact cubic B-spline refinement, applied
    * separably: c'_{2j-1} = (c_{j-1} + 6 c_j + c_{j+1}) / 8, c'_{2j} = (c_j + c_{j+1}) / 2). */
  BSplineVolume subdivided () const;
};

/** \brief Parameters of the TVSpline fit, in the unit frame (longest side of the data's bounding
  * box = 1). Defaults follow TV_SPLINE.md section 6 where not measured otherwise. */
struct TVSplineParameters
{
  /** Spline cells along the longest side of the data's bounding box at the finest level.
    * Default 64, range [8, 256]. */
  int resolution = 64;
  /** Levels of the hierarchy: the coarsest has resolution / 2^(levels-1) cells. Default 3,
    * range [1, 6]; the coarsest must keep at least 4 cells. */
  int levels = 3;
  /** Weight alpha of the normal term (1/N) sum |grad f(p_i) - n_i|^2. Default 0.1, > 0. */
  double alpha = 0.1;
  /** Weight lambda of the total variation (1/|Omega|) int |grad f|. Default 0.05, >= 0
    * (0: plain least squares on points and normals, which grows spurious sheets). */
  double lambda = 0.05;
  /** Split Bregman penalty mu, in multiples of lambda. Default 10. */
  double mu_factor = 10.0;
  /** Split Bregman iterations at the coarsest level / at each finer level. Default 100 / 30. */
  int iterations_coarse = 100;
  int iterations_fine = 30;
  /** Stop a level when the relative change of the coefficients is below this. Default 1e-4. */
  double tolerance = 1e-4;
  /** PCG of the c-step: relative residual and iteration cap. Defaults 1e-6, 200. */
  double solver_tolerance = 1e-6;
  int solver_max_iterations = 200;
  /** Padding of the spline box around the data, in unit-frame lengths; at least 2 coarsest cells
    * are used. Default 0.1. */
  double padding = 0.1;
  /** Mesh sampling: voxels per spline cell of the finest level. Default 2, range [1, 8]. */
  int sampling = 2;
  /** Newton iterations moving the mesh vertices onto f = 0. Default 2, >= 0. */
  int projection_iterations = 2;
  /** A mesh component farther than this from every input point (in finest spline cells) is
    * unsupported: a spurious sheet. Default 2. */
  double support_distance = 2.0;
  /** Remove the unsupported components from the mesh. Default true. */
  bool remove_unsupported = true;
};

/** \brief What one level of the hierarchy did. */
struct TVSplineLevelStatistics
{
  int resolution = 0;                 ///< cells along the longest side of the data's box
  std::array<int, 3> cells {{0, 0, 0}}; ///< cells of the spline box per axis (with padding)
  int iterations = 0;                 ///< split Bregman iterations taken
  int solver_iterations = 0;          ///< PCG iterations summed over them
  double max_solver_residual = 0.0;   ///< worst final relative residual of the c-steps
  double last_change = 0.0;           ///< relative change of c at the last iteration
  bool converged = false;             ///< stopped by the tolerance (false: iteration limit)
  std::vector<double> energy;         ///< E(c) after each iteration (data + normal + lambda TV)
  double seconds = 0.0;
};

/** \brief Output of solveTVSpline. */
struct TVSplineResult
{
  BSplineVolume spline;               ///< the final f (unit frame)
  ImplicitField field;                ///< f sampled on the narrow band of the mesh grid (unit frame)
  IndexedMesh mesh;                   ///< f = 0, unit frame, outward
  std::vector<TVSplineLevelStatistics> levels;
  std::size_t unsupported_components = 0; ///< components with no input point near them (sheets)
  std::size_t removed_components = 0;     ///< of those, removed from the mesh
  double solve_seconds = 0.0, mesh_seconds = 0.0, projection_seconds = 0.0;
  bool cancelled = false;
};

/** \brief Fit f to points with oriented unit normals (unit frame) and mesh f = 0.
  *
  * Minimises E(c) = (1/N) sum f(p_i)^2 + (alpha/N) sum |grad f(p_i) - n_i|^2
  * + (lambda/|Omega|) int |grad f| (TV by 2x2x2 Gauss points per cell) by split Bregman; the c-step
  * (2H + mu sum_q w_q G_q^T G_q) c = rhs is solved by Jacobi-preconditioned CG, warm-started, with
  * the operator applied matrix-free: the data part point by point (64 coefficients each), the TV
  * part as a sum of Kronecker products of 1-D banded matrices. Coarse to fine by exact subdivision.
  * \note Based on "Implicit surface reconstruction with total variation regularization", CAGD
  *       52-53 (2017) 135-153; see TV_SPLINE.md. */
Status solveTVSpline (const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                      const NeighborSearch& search, const TVSplineParameters& params,
                      TVSplineResult& result, const ProgressCallback& progress = {});

/** \brief Check \a params (returns the first problem found). */
Status validate (const TVSplineParameters& params);

} // namespace numerics
} // namespace pcl_ext
