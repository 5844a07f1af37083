// SPDX-License-Identifier: BSD-3-Clause
// PCL's own reconstructors for the benchmark, in a module bench_run opens only when one of them
// runs (methods.cpp, runPeer): libpcl_surface loads VTK and qhull, which the other methods' processes
// should not carry in their peak memory.
#include "methods.h"

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/marching_cubes_hoppe.h>
#include <pcl/surface/poisson.h>

#include <sstream>

using pcl_ext::bench::convert;
using pcl_ext::bench::MethodOptions;
using pcl_ext::bench::MethodReport;

// Poisson (Kazhdan et al. 2006) as shipped with PCL 1.13: every parameter at PCL's default except
// the depth (8 = a 256^3 finest octree level, the resolution LevelSetPDE uses by default).
extern "C" void
pcl_ext_bench_poisson (const pcl::PCLPointCloud2& input, const MethodOptions& options, pcl::PolygonMesh& output,
                       MethodReport& report)
{
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth (options.depth > 0 ? options.depth : 8);
  poisson.setInputCloud (convert<pcl::PointNormal> (input));
  poisson.reconstruct (output);
  std::ostringstream s;
  s << "depth " << poisson.getDepth () << ", PCL defaults otherwise (min depth "
    << poisson.getMinDepth () << ", point weight " << poisson.getPointWeight () << ", samples/node "
    << poisson.getSamplesPerNode () << ", manifold " << poisson.getManifold () << ", threads "
    << poisson.getThreads () << ")";
  report.settings = s.str ();
}

// Hoppe et al. 1992 signed distance to the tangent plane of the nearest sample, polygonised by
// PCL's marching cubes on a 128^3 grid over the bounding box (PCL's defaults: iso 0, grid not
// extended, no distance cut-off).
extern "C" void
pcl_ext_bench_hoppe (const pcl::PCLPointCloud2& input, const MethodOptions& options, pcl::PolygonMesh& output,
                     MethodReport& report)
{
  const int r = options.resolution > 0 ? options.resolution : 128;
  pcl::MarchingCubesHoppe<pcl::PointNormal> hoppe;
  hoppe.setGridResolution (r, r, r);
  hoppe.setIsoLevel (0.0f);
  // No setSearchMethod: reconstruct() builds a KdTree itself (a tree given here would be rebuilt).
  hoppe.setInputCloud (convert<pcl::PointNormal> (input));
  hoppe.reconstruct (output);
  std::ostringstream s;
  s << "grid " << r << "^3 over the bounding box, iso 0, extend " << hoppe.getPercentageExtendGrid ()
    << ", dist_ignore " << hoppe.getDistanceIgnore ();
  report.settings = s.str ();
}
