// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/core/types.h>

#include <cstddef>
#include <vector>

namespace pcl_ext {
namespace numerics {

/** \brief Bi-harmonic fairing of the vertices marked \a movable; the others stay fixed.
  *
  * Solves L^2 x = 0 at the movable vertices, with L the uniform ("umbrella") Laplacian
  * (L x)_i = mean of the neighbours of i - x_i, written in its symmetric form
  * (K D^-1 K) x = 0 (K = W - D the graph Laplacian, D the vertex degrees) and solved by a sparse
  * Cholesky factorisation. The movable patches become discrete thin-plate surfaces that meet the
  * fixed part with a continuous tangent plane, where a minimal surface (L x = 0) would meet it with
  * a crease. A component of the mesh without a fixed vertex has no boundary condition and is left
  * unchanged (its entries of \a movable are cleared).
  *
  * \param[in,out] mesh     its vertices move, its triangles do not change
  * \param[in,out] movable  #V flags; cleared where a vertex had to stay
  * \param[out]    moved    number of vertices placed by the solve
  * \note Kobbelt, Campagna, Vorsatz, Seidel, "Interactive multi-resolution modeling on arbitrary
  *       meshes", SIGGRAPH 1998 (umbrella operator); Liepa, "Filling holes in meshes", SGP 2003. */
Status fairVertices (IndexedMesh& mesh, std::vector<char>& movable, std::size_t& moved);

} // namespace numerics
} // namespace pcl_ext
