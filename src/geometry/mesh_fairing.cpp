// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/geometry/mesh_fairing.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <numeric>

namespace pcl_ext {
namespace numerics {

Status
fairVertices (IndexedMesh& mesh, std::vector<char>& movable, std::size_t& moved)
{
  moved = 0;
  const std::size_t n = mesh.vertices.size ();
  if (movable.size () != n)
    return Status::failure ("fairing: one flag per vertex expected");
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c)
      if (t[c] < 0 || static_cast<std::size_t> (t[c]) >= n)
        return Status::failure ("fairing: triangle index out of range");

  // Vertex adjacency (CSR) from the triangles' corners: each corner lists its two other vertices,
  // then every vertex's list is sorted and made unique (an interior edge is seen twice).
  std::vector<int> start (n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c)
      start[t[c] + 1] += 2;
  std::partial_sum (start.begin (), start.end (), start.begin ());
  std::vector<int> nbr (start[n]);
  {
    std::vector<int> fill (start.begin (), start.end () - 1);
    for (const auto& t : mesh.triangles)
      for (int c = 0; c < 3; ++c)
      {
        nbr[fill[t[c]]++] = t[(c + 1) % 3];
        nbr[fill[t[c]]++] = t[(c + 2) % 3];
      }
  }
  int out = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const auto b = nbr.begin () + start[i], e = nbr.begin () + start[i + 1];
    std::sort (b, e);
    const int first = out;
    int previous = -1;
    for (auto it = b; it != e; ++it) // compacts in place: out never passes it
    {
      const int j = *it;
      if (j != previous && j != static_cast<int> (i))
        nbr[out++] = j;
      previous = j;
    }
    start[i] = first;
  }
  start[n] = out;
  nbr.resize (out);
  auto degree = [&] (int i) { return start[i + 1] - start[i]; };

  // Components without a fixed vertex keep their shape (no boundary condition there).
  {
    std::vector<int> comp (n, -1), stack;
    for (std::size_t s = 0; s < n; ++s)
    {
      if (comp[s] >= 0 || !movable[s])
        continue;
      std::vector<int> members;
      bool anchored = false;
      comp[s] = static_cast<int> (s);
      stack.assign (1, static_cast<int> (s));
      while (!stack.empty ())
      {
        const int i = stack.back ();
        stack.pop_back ();
        members.push_back (i);
        for (int e = start[i]; e < start[i + 1]; ++e)
        {
          const int j = nbr[e];
          if (!movable[j])
            anchored = true;
          else if (comp[j] < 0)
          {
            comp[j] = static_cast<int> (s);
            stack.push_back (j);
          }
        }
      }
      if (!anchored || degree (static_cast<int> (s)) == 0)
        for (int i : members)
          movable[i] = 0;
    }
  }
  std::vector<int> unknown (n, -1);
  int m = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (movable[i] && degree (static_cast<int> (i)) > 0)
      unknown[i] = m++;
    else
      movable[i] = 0;
  if (m == 0)
    return Status::success ();

  // Rows of A = K D^-1 K at the unknowns: A_ij = sum_k K_ik K_kj / d_k over k in {i} + N(i),
  // j in {k} + N(k), with K_kk = -d_k and K_kj = 1 for neighbours. Fixed j go to the right side.
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero (m, 3);
  auto add = [&] (int row, int j, double value) {
    if (unknown[j] >= 0)
      entries.emplace_back (row, unknown[j], value);
    else
      rhs.row (row) -= value * mesh.vertices[j].transpose ();
  };
  for (std::size_t i = 0; i < n; ++i)
  {
    const int row = unknown[i];
    if (row < 0)
      continue;
    auto visit = [&] (int k, double k_ik) {
      const double dk = degree (k);
      add (row, k, -k_ik); // K_ik K_kk / d_k
      for (int e = start[k]; e < start[k + 1]; ++e)
        add (row, nbr[e], k_ik / dk);
    };
    visit (static_cast<int> (i), -static_cast<double> (degree (static_cast<int> (i))));
    for (int e = start[i]; e < start[i + 1]; ++e)
      visit (nbr[e], 1.0);
  }
  Eigen::SparseMatrix<double> a (m, m);
  a.setFromTriplets (entries.begin (), entries.end ());
  entries.clear ();
  entries.shrink_to_fit ();

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt (a);
  if (ldlt.info () != Eigen::Success)
    return Status::failure ("fairing: factorisation failed");
  const Eigen::MatrixXd x = ldlt.solve (rhs);
  if (ldlt.info () != Eigen::Success || !x.allFinite ())
    return Status::failure ("fairing: solve failed");
  for (std::size_t i = 0; i < n; ++i)
    if (unknown[i] >= 0)
      mesh.vertices[i] = x.row (unknown[i]).transpose ();
  moved = static_cast<std::size_t> (m);
  return Status::success ();
}

} // namespace numerics
} // namespace pcl_ext
