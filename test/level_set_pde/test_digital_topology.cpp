// SPDX-License-Identifier: BSD-3-Clause
// The simple-point test that keeps LevelSetPDE's flow from eroding through thin parts.
#include "level_set_pde/digital_topology.h"

#include <gtest/gtest.h>

#include <functional>

using pcl_ext::numerics::detail::isSimplePoint;
using pcl_ext::numerics::detail::Neighbourhood;

namespace {

/// The neighbourhood where \a in (offsets i, j, k in {-1, 0, 1}) holds; the centre inside.
Neighbourhood
where (const std::function<bool (int, int, int)>& in)
{
  Neighbourhood n {};
  for (int k = -1, m = 0; k <= 1; ++k)
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i, ++m)
        n[m] = (i == 0 && j == 0 && k == 0) || in (i, j, k);
  return n;
}

} // namespace

TEST (DigitalTopology, AVoxelOfAFlatSurfaceIsSimple)
{
  // The top layer of a half space: removing or adding it moves the surface, nothing else.
  EXPECT_TRUE (isSimplePoint (where ([] (int, int, int k) { return k <= 0; })));
  // The tip of a rod: shortening it keeps one part.
  EXPECT_TRUE (isSimplePoint (where ([] (int i, int j, int k) { return i == -1 && j == 0 && k == 0; })));
  // A corner of a cube.
  EXPECT_TRUE (isSimplePoint (where ([] (int i, int j, int k) { return i <= 0 && j <= 0 && k <= 0; })));
}

TEST (DigitalTopology, ErosionThroughThinPartsIsNotSimple)
{
  // A wall one voxel thick: removing the centre punches a hole (the outside above and below meet).
  EXPECT_FALSE (isSimplePoint (where ([] (int, int, int k) { return k == 0; })));
  // A rod one voxel thick: removing the centre splits it (or, the rod being part of a ring, cuts
  // the handle: locally the same).
  EXPECT_FALSE (isSimplePoint (where ([] (int i, int j, int k) { return i != 0 && j == 0 && k == 0; })));
  // A diagonal rod (26-connected through the centre only): the same.
  EXPECT_FALSE (isSimplePoint (where ([] (int i, int j, int k) { return i != 0 && i == j && j == k; })));
  // A lone voxel: removing it deletes a part.
  EXPECT_FALSE (isSimplePoint (where ([] (int, int, int) { return false; })));
  // A voxel buried inside (all 26 neighbours in): removing it makes a cavity.
  EXPECT_FALSE (isSimplePoint (where ([] (int, int, int) { return true; })));
}
