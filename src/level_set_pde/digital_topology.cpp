// SPDX-License-Identifier: BSD-3-Clause
#include "level_set_pde/digital_topology.h"

#include <cstdlib>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

namespace {

struct Tables
{
  /// Per neighbour (not the centre): its 26-adjacent and its 6-adjacent neighbours within the block.
  std::array<std::vector<int>, 27> adj26, adj6;
  std::array<bool, 27> in18 {}, face {}, all {};

  Tables ()
  {
    for (int a = 0; a < 27; ++a)
    {
      if (a == 13)
        continue;
      const int ai = a % 3 - 1, aj = (a / 3) % 3 - 1, ak = a / 9 - 1;
      const int manhattan = std::abs (ai) + std::abs (aj) + std::abs (ak);
      in18[a] = manhattan <= 2;
      all[a] = true;
      face[a] = manhattan == 1;
      for (int b = 0; b < 27; ++b)
      {
        if (b == 13 || b == a)
          continue;
        const int di = std::abs (b % 3 - 1 - ai), dj = std::abs ((b / 3) % 3 - 1 - aj), dk = std::abs (b / 9 - 1 - ak);
        if (di <= 1 && dj <= 1 && dk <= 1)
        {
          adj26[a].push_back (b);
          if (di + dj + dk == 1)
            adj6[a].push_back (b);
        }
      }
    }
  }
};

const Tables&
tables ()
{
  static const Tables t;
  return t;
}

/// Components of the voxels m with member[m] and within[m], linked by \a adjacency, counting only
/// those that hold a voxel with seed[m]; stops at 2.
int
components (const Neighbourhood& member, const std::array<bool, 27>& within, const std::array<bool, 27>& seed,
             const std::array<std::vector<int>, 27>& adjacency)
{
  std::array<bool, 27> seen {};
  int stack[27];
  int count = 0;
  for (int s = 0; s < 27 && count < 2; ++s)
  {
    if (s == 13 || !seed[s] || !member[s] || !within[s] || seen[s])
      continue;
    ++count;
    int top = 0;
    stack[top++] = s;
    seen[s] = true;
    while (top > 0)
      for (int b : adjacency[stack[--top]])
        if (member[b] && within[b] && !seen[b])
        {
          seen[b] = true;
          stack[top++] = b;
        }
  }
  return count;
}

} // namespace

bool
isSimplePoint (const Neighbourhood& inside)
{
  const Tables& t = tables ();
  // T26 of the set among the 26 neighbours; T6 of the complement among the 18 neighbours, over
  // the components 6-adjacent to the centre (holding one of its face neighbours).
  if (components (inside, t.all, t.all, t.adj26) != 1)
    return false;
  Neighbourhood outside;
  for (int m = 0; m < 27; ++m)
    outside[m] = !inside[m];
  return components (outside, t.in18, t.face, t.adj6) == 1;
}

bool
joinsOnePart (const Neighbourhood& inside)
{
  const Tables& t = tables ();
  return components (inside, t.all, t.all, t.adj26) == 1 && components (inside, t.in18, t.face, t.adj6) == 1;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
