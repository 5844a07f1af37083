// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Local quantities of the 24-tetrahedra finite co-volume scheme around one voxel.
  *
  * Layout of the 3x3x3 neighbourhood: index (i + 1) + 3 (j + 1) + 9 (k + 1) for offsets
  * i, j, k in {-1, 0, 1}; entry 13 is the voxel p itself. Faces are ordered
  * w (-x), e (+x), s (-y), n (+y), b (-z), t (+z).
  * Corner values are the mean of the 8 voxels around the corner; on the tetrahedron with vertices
  * p, q (the neighbour across the face) and the face corners c_l, c_{l+1}, u is linear and
  *   G = ((u_q - u_p)/h)^2 + ((s_{l+1} - s_l)/h)^2 + ((s_l + s_{l+1} - u_p - u_q)/h)^2.
  * \note Based on the co-volume scheme of Mikula, Sarti, Sgallari and Corsaro (Comput. Visual. Sci.
  * 2004; SIAM J. Sci. Comput. 28(6) 2006) as used by Franchini, Morigi, Sgallari (NMTMA 2010).
  */
struct CoVolumeStencil
{
  /** sqrt(eps^2 + G) for face z, tetrahedron l. */
  std::array<std::array<double, 4>, 6> grad_eps{};
  /** sqrt(G) for face z, tetrahedron l. */
  std::array<std::array<double, 4>, 6> grad{};
  /** 1 / sqrt(eps^2 + (mean over the 24 tetrahedra of sqrt(G))^2). */
  double m = 0.0;
};

/** \brief Offsets (di, dj, dk) of the six face neighbours in CoVolumeStencil face order. */
extern const int kFaceOffsets[6][3];

/** \brief Compute the stencil quantities of voxel p from its 3x3x3 neighbourhood \a u.
  * \param[in] u    27 values, layout as above
  * \param[in] h    voxel size
  * \param[in] eps  regularisation of |grad u|
  * \param[out] out  the stencil (the corners of each face's tetrahedra: faceCorners()). */
void computeStencil (const double u[27], double h, double eps, CoVolumeStencil& out);

/** \brief The two corners (ids 0..7, bit0 +x, bit1 +y, bit2 +z) of tetrahedron l of face z. */
void faceCorners (int face, int l, int& c0, int& c1);

/** \brief Mean of the 8 voxels around corner \a c (id as in faceCorners) of the centre voxel. */
double cornerValue (const double u[27], int c);

/** \brief Symmetric 7-point system A x = b on an index set (the narrow band).
  *
  * Row r: diag[r] x_r - sum_z w(r, z) x_{nbr[6 r + z]} = rhs[r] over the faces z of
  * kFaceOffsets; nbr < 0 marks a Dirichlet neighbour whose contribution is already in rhs. Only
  * the + faces' weights are stored (A is symmetric): w(r, 2a + 1) = off[3 r + a] and
  * w(r, 2a) = off[3 q + a] with q = nbr[6 r + 2a], 12 bytes a row less at the memory peak.
  * off >= 0, so A is an M-matrix when diagonally dominant.
  */
struct BandSystem
{
  // float: coefficients and the solution need no more (u is a FloatGrid), and the band is the
  // memory peak; every sum is accumulated in double.
  std::vector<float> diag;
  std::vector<float> off;
  std::vector<int32_t> nbr;
  std::vector<float> rhs;
  std::size_t size () const { return diag.size (); }
  void multiply (const std::vector<float>& x, std::vector<float>& y) const;
};

/** \brief Result of solvePCG. */
struct SolverReport
{
  int iterations = 0;
  double relative_residual = 0.0; ///< ||b - A x|| / ||b||
  bool converged = false;
};

/** \brief Jacobi-preconditioned conjugate gradients, warm-started from \a x, TBB parallel. The
  * vectors are float (dot products in double): relative residuals below about 1e-6 are out of
  * reach. */
SolverReport solvePCG (const BandSystem& system, std::vector<float>& x, double tolerance,
                       int max_iterations);

} // namespace numerics
} // namespace pcl_ext
