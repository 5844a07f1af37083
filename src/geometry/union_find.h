// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <numeric>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** Disjoint sets over 0..n-1 with path halving (mesh components, boundary loops, trim regions). */
struct UnionFind
{
  std::vector<int> parent;
  explicit UnionFind (std::size_t n) : parent (n) { std::iota (parent.begin (), parent.end (), 0); }
  int find (int x)
  {
    while (parent[x] != x)
    {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void unite (int a, int b) { parent[find (a)] = find (b); }
};

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
