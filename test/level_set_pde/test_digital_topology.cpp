// SPDX-License-Identifier: BSD-3-Clause
// The simple-point test that keeps LevelSetPDE's flow from eroding through thin parts.
#include "level_set_pde/digital_topology.h"
#include "level_set_pde/punched_walls.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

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

TEST (DigitalTopology, GrowthJoinsOnePartOnly)
{
  using pcl_ext::numerics::detail::joinsOnePart;
  // Growing a flat surface by one voxel, or a rod by its tip: one part touched.
  EXPECT_TRUE (joinsOnePart (where ([] (int, int, int k) { return k <= -1; })));
  EXPECT_TRUE (joinsOnePart (where ([] (int i, int j, int k) { return i == -1 && j == 0 && k == 0; })));
  // The last voxel of a ring's plug (the ring around it in its plane): it closes a tunnel, and
  // touches one part; growth may do that (it is how the start's spurious handles close).
  EXPECT_TRUE (joinsOnePart (where ([] (int i, int j, int k) { return k == 0 && (i != 0 || j != 0); })));
  // Two surfaces one voxel apart (the layers above and below): growing into the gap fuses them.
  EXPECT_FALSE (joinsOnePart (where ([] (int, int, int k) { return k != 0; })));
  // The two ends of a C, one voxel apart: joining them makes a handle.
  EXPECT_FALSE (joinsOnePart (where ([] (int i, int j, int k) { return i != 0 && j == 0 && k == 0; })));
  // Nothing inside around it (a new part), or only an edge neighbour (apart when read
  // 6-connected, as marching cubes may mesh it).
  EXPECT_FALSE (joinsOnePart (where ([] (int, int, int) { return false; })));
  EXPECT_FALSE (joinsOnePart (where ([] (int i, int j, int k) { return i == 1 && j == 1 && k == 0; })));
}

// ---------------------------------------------------------------------------------------------
// The holes a free flow punched through thin walls (punched_walls.h).

namespace {

using openvdb::Coord;
using pcl_ext::numerics::detail::eulerChangeOfAdding;
using pcl_ext::numerics::detail::restorePunchedWalls;

/// The voxels (i, j, k) of [lo, hi]^3 where \a in holds.
std::vector<Coord>
voxels (const Coord& lo, const Coord& hi, const std::function<bool (int, int, int)>& in)
{
  std::vector<Coord> out;
  for (int k = lo.z (); k <= hi.z (); ++k)
    for (int j = lo.y (); j <= hi.y (); ++j)
      for (int i = lo.x (); i <= hi.x (); ++i)
        if (in (i, j, k))
          out.emplace_back (i, j, k);
  return out;
}

std::function<bool (const Coord&)>
member (const std::vector<Coord>& set)
{
  auto grid = std::make_shared<openvdb::MaskGrid> ();
  auto acc = grid->getAccessor ();
  for (const Coord& c : set)
    acc.setValueOn (c);
  return [grid] (const Coord& c) { return grid->tree ().isValueOn (c); };
}

} // namespace

TEST (PunchedWalls, TheEulerChangeOfAddingCountsTunnelsClosedAndOpened)
{
  const auto none = [] (const Coord&) { return false; };
  // One cube: 8 vertices - 12 edges + 6 faces - 1 cube.
  EXPECT_EQ (eulerChangeOfAdding ({Coord (0, 0, 0)}, none), 1);
  // A 2 x 2 x 2 block is one ball too: its cells are counted once.
  EXPECT_EQ (eulerChangeOfAdding (voxels (Coord (0), Coord (1), [] (int, int, int) { return true; }), none), 1);
  // A plate one voxel thick with a hole in its middle (a ring, chi 0): the plug closes the tunnel.
  const auto ring = voxels (Coord (-2, -2, 0), Coord (2, 2, 0), [] (int i, int j, int) { return i != 0 || j != 0; });
  EXPECT_EQ (eulerChangeOfAdding ({Coord (0, 0, 0)}, member (ring)), 1);
  // A C (the ring without one voxel of its rim): the voxel that closes it opens a tunnel.
  const auto c_shape = voxels (Coord (-1, -1, 0), Coord (1, 1, 0), [] (int i, int j, int) { return (i != 0 || j != 0) && !(i == 1 && j == 0); });
  EXPECT_EQ (eulerChangeOfAdding ({Coord (1, 0, 0)}, member (c_shape)), -1);
  // A voxel on a flat face changes nothing; one joining two separate cubes merges two parts.
  const auto slab = voxels (Coord (-2, -2, -1), Coord (2, 2, 0), [] (int, int, int) { return true; });
  EXPECT_EQ (eulerChangeOfAdding ({Coord (0, 0, 1)}, member (slab)), 0);
  EXPECT_EQ (eulerChangeOfAdding ({Coord (0, 0, 0)}, member ({Coord (-1, 0, 0), Coord (1, 0, 0)})), -1);
}

TEST (PunchedWalls, AHoleInAWallNearTheDataIsPutBackAndABridgeIsNot)
{
  // The run through simple points: a plate three voxels thick, a bridge arching over it, the
  // plugs of two holes, one of them away from the data (a membrane across an opening). The free flow: the plate with both holes punched, the
  // bridge cut.
  auto plate = [] (int i, int j, int k) { return i >= 0 && i < 24 && j >= 0 && j < 12 && k >= 0 && k <= 2; };
  auto hole = [] (int i, int j, int) { return i >= 4 && i <= 6 && j >= 4 && j <= 6; };
  auto membrane = [] (int i, int j, int) { return i >= 16 && i <= 18 && j >= 4 && j <= 6; };
  auto bridge = [] (int i, int j, int k) {
    return j == 6 && ((i == 9 && k >= 3 && k <= 6) || (i == 13 && k >= 3 && k <= 6) || (i >= 9 && i <= 13 && k == 6));
  };
  const float kInside = -0.5f, kOutside = 0.5f, kBackground = 3.f;
  auto simple = openvdb::FloatGrid::create (kBackground), free = openvdb::FloatGrid::create (kBackground);
  auto sacc = simple->getAccessor ();
  auto facc = free->getAccessor ();
  for (const Coord& c : voxels (Coord (-2, -2, -2), Coord (26, 14, 9), [] (int, int, int) { return true; }))
  {
    const int i = c.x (), j = c.y (), k = c.z ();
    const bool in_simple = plate (i, j, k) || bridge (i, j, k);
    const bool in_free = plate (i, j, k) && !hole (i, j, k) && !membrane (i, j, k);
    sacc.setValueOn (c, in_simple ? kInside : kOutside);
    facc.setValueOn (c, in_free ? kInside : kOutside);
  }
  // Near the data everywhere (the bridge too: only the count of tunnels tells it) but at the
  // membrane.
  const auto distance = [] (const openvdb::Vec3d& x) { return (x.x () >= 15.5 && x.x () <= 19.5) ? 10.0 : 0.5; };
  const double kMaxDistance = 1.5; // voxels, the mean (as kPunchedWallVoxels)
  const auto restored = restorePunchedWalls (*free, *simple, distance, kMaxDistance);
  EXPECT_EQ (restored.candidates, 3u); // the hole, the membrane, the bridge
  EXPECT_EQ (restored.plugs, 1u);
  EXPECT_EQ (restored.voxels, 27u);
  auto acc = free->getConstAccessor ();
  EXPECT_LT (acc.getValue (Coord (5, 5, 1)), 0.f);   // the wall's hole is closed
  EXPECT_GE (acc.getValue (Coord (17, 5, 1)), 0.f);  // the membrane away from the data stays open
  EXPECT_GE (acc.getValue (Coord (11, 6, 6)), 0.f);  // the bridge stays cut
  EXPECT_LT (acc.getValue (Coord (0, 0, 0)), 0.f);   // the plate is untouched
  EXPECT_GE (acc.getValue (Coord (5, 5, 4)), 0.f);   // nothing grows above the hole
}
