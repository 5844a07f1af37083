// SPDX-License-Identifier: BSD-3-Clause
// The parts of pcl_ext_view (mesh_view.h) that need no rendering: size parsing, vertex distances,
// key help. Built with the viewer and without it (PCL_EXT_WITH_VIEWER=OFF).

#include "mesh_view.h"
#include <pcl_ext/io/pcl_verbosity.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <memory>

namespace pcl_ext {
namespace view {

pcl::PointCloud<pcl::PointXYZ> meshVertices (const pcl::PolygonMesh& mesh)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  const io::ScopedPclVerbosity quiet;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  return v;
}

bool parseSize (const std::string& text, int& width, int& height)
{
  const std::size_t x = text.find_first_of ("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= text.size ())
    return false;
  const auto parse = [] (const std::string& s, int& v) {
    if (s.empty () || s.size () > 5 || !std::all_of (s.begin (), s.end (), [] (unsigned char c) { return std::isdigit (c); }))
      return false;
    v = std::stoi (s);
    return v >= 16 && v <= 8192;
  };
  int w = 0, h = 0;
  if (!parse (text.substr (0, x), w) || !parse (text.substr (x + 1), h))
    return false;
  width = w;
  height = h;
  return true;
}

std::vector<float> vertexDistances (const pcl::PolygonMesh& mesh,
                                    const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& clouds)
{
  auto points = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  for (const auto& c : clouds)
    for (const auto& p : *c)
      if (pcl::isFinite (p))
        points->push_back (p);
  if (points->empty ())
    return {};
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (points);
  const pcl::PointCloud<pcl::PointXYZ> vertices = meshVertices (mesh);
  std::vector<float> out (vertices.size (), std::numeric_limits<float>::quiet_NaN ());
  pcl::Indices index (1);
  std::vector<float> sqr (1);
  for (std::size_t i = 0; i < vertices.size (); ++i)
    if (pcl::isFinite (vertices[i]) && tree.nearestKSearch (vertices[i], 1, index, sqr) == 1)
      out[i] = std::sqrt (sqr[0]);
  return out;
}

std::string keyHelp ()
{
  return "  keys: m mesh wireframe on/off, d distance colouring on/off, q quit; PCLVisualizer's own:\n"
         "        w / s wireframe / surface and r camera fit, of the half under the mouse,\n"
         "        +/- point size, j PNG snapshot in the current directory, h list of all keys\n";
}

} // namespace view
} // namespace pcl_ext
