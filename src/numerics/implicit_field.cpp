// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/numerics/implicit_field.h>

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/VolumeToMesh.h>

namespace pcl_ext {
namespace numerics {

double
ImplicitField::signedDistance (const Eigen::Vector3d& world) const
{
  if (!grid_)
    return std::numeric_limits<double>::quiet_NaN ();
  const Eigen::Vector3d p = frame_.toUnit (world);
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler (*grid_);
  return static_cast<double> (sampler.wsSample (openvdb::Vec3d (p.x (), p.y (), p.z ()))) * frame_.scale;
}

double
ImplicitField::bandWidth () const
{
  return grid_ ? static_cast<double> (grid_->background ()) * frame_.scale : 0.0;
}

void
meshNarrowBand (const openvdb::FloatGrid& grid, IndexedMesh& mesh)
{
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh (grid, points, tris, quads, 0.0, 0.0, true);
  mesh.vertices.resize (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
    mesh.vertices[i] = Eigen::Vector3d (points[i].x (), points[i].y (), points[i].z ());
  mesh.triangles.clear ();
  mesh.triangles.reserve (tris.size () + 2 * quads.size ());
  // volumeToMesh winds polygons clockwise seen from outside for a level set that is negative
  // inside; we emit counter-clockwise (outward normals), hence the reversed order.
  for (const auto& t : tris)
    mesh.triangles.emplace_back (t[2], t[1], t[0]);
  for (const auto& q : quads)
  {
    const double d02 = (mesh.vertices[q[0]] - mesh.vertices[q[2]]).squaredNorm ();
    const double d13 = (mesh.vertices[q[1]] - mesh.vertices[q[3]]).squaredNorm ();
    if (d02 <= d13)
    {
      mesh.triangles.emplace_back (q[2], q[1], q[0]);
      mesh.triangles.emplace_back (q[3], q[2], q[0]);
    }
    else
    {
      mesh.triangles.emplace_back (q[3], q[1], q[0]);
      mesh.triangles.emplace_back (q[3], q[2], q[1]);
    }
  }
}

} // namespace numerics
} // namespace pcl_ext
