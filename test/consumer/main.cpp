// SPDX-License-Identifier: BSD-3-Clause
// Reconstructs a small analytic sphere with an installed pcl_ext, writes it with pcl_ext::io and
// reads it back; exit 0 iff the mesh is not empty and survives the round trip.

#include <pcl_ext/geometry/mesh_topology.h>
#include <pcl_ext/io/mesh_io.h>
#include <pcl_ext/surface/level_set_pde.h>

#include <cmath>
#include <cstdio>
#include <iostream>

int main ()
{
  // 2000 points on the unit sphere (Fibonacci spiral: deterministic and evenly spread).
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  const int n = 2000;
  const double golden = M_PI * (3.0 - std::sqrt (5.0));
  for (int i = 0; i < n; ++i)
  {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt (1.0 - z * z);
    cloud->push_back (pcl::PointXYZ (static_cast<float> (r * std::cos (golden * i)),
                                     static_cast<float> (r * std::sin (golden * i)),
                                     static_cast<float> (z)));
  }

  pcl::LevelSetPDE<pcl::PointXYZ> lsp;
  lsp.setInputCloud (cloud);
  lsp.setResolution (32);
  pcl::PolygonMesh mesh;
  lsp.reconstruct (mesh);

  const std::size_t vertices = mesh.cloud.width * mesh.cloud.height;
  std::cout << "consumer: " << vertices << " vertices, " << mesh.polygons.size () << " polygons\n";
  if (mesh.polygons.empty () || vertices == 0)
  {
    std::cerr << "consumer: error: empty mesh: " << lsp.getLastError () << "\n";
    return 1;
  }
  const std::string path = "consumer_sphere.ply";
  const pcl_ext::numerics::Status saved = pcl_ext::io::saveMesh (path, mesh);
  pcl_ext::numerics::IndexedMesh back;
  const pcl_ext::numerics::Status read = saved.ok ? pcl_ext::io::loadMesh (path, back) : saved;
  if (!read.ok || back.triangles.size () != mesh.polygons.size () || !pcl_ext::numerics::analyzeMesh (back).closed ())
  {
    std::cerr << "consumer: error: the PLY round trip failed: " << read.message << "\n";
    return 1;
  }
  std::remove (path.c_str ());
  return 0;
}
