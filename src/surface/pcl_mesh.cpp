// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/conversions.h>
#include <pcl/point_types.h>


namespace pcl_ext {

void
toPolygonMesh (const numerics::IndexedMesh& mesh, const numerics::Frame& frame,
               pcl::PolygonMesh& output, bool with_normals)
{
  const std::size_t nv = mesh.vertices.size ();
  output.polygons.resize (mesh.triangles.size ());
  std::vector<Eigen::Vector3d> normals (with_normals ? nv : 0, Eigen::Vector3d::Zero ());
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
  {
    const auto& tri = mesh.triangles[t];
    output.polygons[t].vertices = {static_cast<pcl::index_t> (tri[0]), static_cast<pcl::index_t> (tri[1]),
                                   static_cast<pcl::index_t> (tri[2])};
    if (with_normals)
    {
      // Area-weighted face normals (the cross product's length is twice the area).
      const Eigen::Vector3d n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                                    .cross (mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
      for (int k = 0; k < 3; ++k)
        normals[tri[k]] += n;
    }
  }
  if (with_normals)
  {
    pcl::PointCloud<pcl::PointNormal> cloud;
    cloud.resize (nv);
    for (std::size_t i = 0; i < nv; ++i)
    {
      const Eigen::Vector3d w = frame.toWorld (mesh.vertices[i]);
      const Eigen::Vector3d n = normals[i].normalized ();
      cloud[i].getVector3fMap () = w.cast<float> ();
      cloud[i].getNormalVector3fMap () = n.cast<float> ();
      cloud[i].curvature = 0.f;
    }
    pcl::toPCLPointCloud2 (cloud, output.cloud);
  }
  else
  {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    cloud.resize (nv);
    for (std::size_t i = 0; i < nv; ++i)
      cloud[i].getVector3fMap () = frame.toWorld (mesh.vertices[i]).cast<float> ();
    pcl::toPCLPointCloud2 (cloud, output.cloud);
  }
}

void
fromPolygonMesh (const pcl::PolygonMesh& input, numerics::IndexedMesh& mesh)
{
  mesh = numerics::IndexedMesh ();
  // pcl::fromPCLPointCloud2 binds a reference to data[0] even when there is no data (UBSan: null
  // reference, issue 11): an empty mesh is converted here.
  if (input.cloud.data.empty () || input.cloud.width * input.cloud.height == 0)
    return;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (input.cloud, cloud);
  mesh.vertices.resize (cloud.size ());
  for (std::size_t i = 0; i < cloud.size (); ++i)
    mesh.vertices[i] = cloud[i].getVector3fMap ().cast<double> ();
  mesh.triangles.clear ();
  for (const auto& poly : input.polygons)
    for (std::size_t k = 2; k < poly.vertices.size (); ++k)
      mesh.triangles.emplace_back (poly.vertices[0], poly.vertices[k - 1], poly.vertices[k]);
}

} // namespace pcl_ext
