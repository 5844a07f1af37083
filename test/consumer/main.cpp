// SPDX-License-Identifier: BSD-3-Clause
// Reconstructs a small analytic sphere with an installed pcl_ext; exit 0 iff the mesh is not empty.

#include <pcl_ext/surface/level_set_pde.h>

#include <cmath>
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
  return 0;
}
