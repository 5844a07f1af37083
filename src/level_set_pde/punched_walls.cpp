// SPDX-License-Identifier: BSD-3-Clause
#include "level_set_pde/punched_walls.h"

#include <algorithm>
#include <vector>

namespace pcl_ext {
namespace numerics {
namespace detail {

using openvdb::Coord;

long
eulerChangeOfAdding (const std::vector<Coord>& cluster, const std::function<bool (const Coord&)>& in_set)
{
  openvdb::MaskGrid member;
  auto macc = member.getAccessor ();
  for (const Coord& c : cluster)
    macc.setValueOn (c);
  long change = 0;
  for (const Coord& v : cluster)
  {
    --change; // the cube itself
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const int o[3] = {dx, dy, dz};
          const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
          if (nonzero == 0)
            continue;
          // The cell of v's closed cube toward o (a face, an edge or a corner) is shared by the
          // 2^nonzero voxels v + s, s_i in {0, o_i}. It is new unless one of them is in the set;
          // the smallest of them in the cluster counts it.
          bool owned = true, is_new = true;
          for (int m = 0; m < (1 << 3) && is_new && owned; ++m)
          {
            Coord w = v;
            bool valid = true;
            for (int a = 0; a < 3; ++a)
              if (m & (1 << a))
              {
                if (o[a] == 0)
                  valid = false;
                else
                  w[a] += o[a];
              }
            if (!valid || w == v)
              continue;
            if (in_set (w))
              is_new = false;
            else if (macc.isValueOn (w) && w < v)
              owned = false;
          }
          if (is_new && owned)
            change += (nonzero % 2 == 1) ? 1 : -1; // face (dim 2): +, edge (dim 1): -, vertex (dim 0): +
        }
  }
  return change;
}

RestoredWalls
restorePunchedWalls (openvdb::FloatGrid& free, const openvdb::FloatGrid& simple,
                     const std::function<double (const openvdb::Vec3d&)>& distance, double max_distance)
{
  RestoredWalls out;
  auto facc = free.getAccessor ();
  const auto sacc = simple.getConstAccessor ();
  // Inside the run through simple points, outside the free flow.
  openvdb::MaskGrid difference;
  auto dacc = difference.getAccessor ();
  std::vector<Coord> seeds;
  for (auto it = simple.cbeginValueOn (); it; ++it)
    if (it.isVoxelValue () && *it < 0.f && facc.getValue (it.getCoord ()) >= 0.f)
    {
      dacc.setValueOn (it.getCoord ());
      seeds.push_back (it.getCoord ());
    }
  auto inside_free = [&facc] (const Coord& c) { return facc.getValue (c) < 0.f; };
  std::vector<Coord> cluster, stack;
  for (const Coord& seed : seeds)
  {
    if (!dacc.isValueOn (seed))
      continue;
    cluster.clear ();
    stack.assign (1, seed);
    dacc.setValueOff (seed);
    bool touches = false;
    while (!stack.empty ())
    {
      const Coord c = stack.back ();
      stack.pop_back ();
      cluster.push_back (c);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const Coord n = c.offsetBy (dx, dy, dz);
            if (dacc.isValueOn (n))
            {
              dacc.setValueOff (n);
              stack.push_back (n);
            }
            else if (!touches && inside_free (n))
              touches = true;
          }
    }
    ++out.candidates;
    if (!touches || eulerChangeOfAdding (cluster, inside_free) <= 0)
      continue;
    double sum = 0.0;
    for (const Coord& c : cluster)
      sum += distance (simple.indexToWorld (c));
    if (sum > max_distance * static_cast<double> (cluster.size ()))
      continue;
    for (const Coord& c : cluster)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const Coord n = c.offsetBy (dx, dy, dz);
            facc.setValueOn (n, std::min (facc.getValue (n), sacc.getValue (n)));
          }
    ++out.plugs;
    out.voxels += cluster.size ();
  }
  return out;
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
