// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/grid/implicit_field.h>

#include <mutex>

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

namespace pcl_ext {
namespace numerics {

struct ImplicitField::State
{
  std::once_flag once;
  openvdb::FloatGrid::Ptr grid;
  IndexedMesh mesh; ///< deferred: the grid is the signed distance to it
  openvdb::math::Transform::Ptr xform;
  float half_width = 3.f;
};

ImplicitField::ImplicitField (openvdb::FloatGrid::Ptr grid, Frame frame)
  : state_ (std::make_shared<State> ()), frame_ (frame)
{
  state_->grid = std::move (grid);
  std::call_once (state_->once, [] {}); // nothing deferred
}

ImplicitField
ImplicitField::fromMesh (IndexedMesh mesh, openvdb::math::Transform::Ptr xform, float half_width, Frame frame)
{
  ImplicitField f;
  f.state_ = std::make_shared<State> ();
  f.state_->mesh = std::move (mesh);
  f.state_->xform = std::move (xform);
  f.state_->half_width = half_width;
  f.frame_ = frame;
  return f;
}

const openvdb::FloatGrid::Ptr&
ImplicitField::grid () const
{
  static const openvdb::FloatGrid::Ptr none;
  if (!state_)
    return none;
  State& st = *state_;
  std::call_once (st.once, [&st] {
    std::vector<openvdb::Vec3s> pts (st.mesh.vertices.size ());
    std::vector<openvdb::Vec3I> tris (st.mesh.triangles.size ());
    for (std::size_t i = 0; i < pts.size (); ++i)
      pts[i] = openvdb::Vec3s (st.mesh.vertices[i].cast<float> ().eval ().data ());
    for (std::size_t t = 0; t < tris.size (); ++t)
      tris[t] = openvdb::Vec3I (st.mesh.triangles[t][0], st.mesh.triangles[t][1], st.mesh.triangles[t][2]);
    st.grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid> (*st.xform, pts, tris, st.half_width);
    st.mesh.clear ();
  });
  return st.grid;
}

double
ImplicitField::signedDistance (const Eigen::Vector3d& world) const
{
  const openvdb::FloatGrid::Ptr& g = grid ();
  if (!g)
    return std::numeric_limits<double>::quiet_NaN ();
  const Eigen::Vector3d p = frame_.toUnit (world);
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler (*g);
  return static_cast<double> (sampler.wsSample (openvdb::Vec3d (p.x (), p.y (), p.z ()))) * frame_.scale;
}

double
ImplicitField::bandWidth () const
{
  const openvdb::FloatGrid::Ptr& g = grid ();
  return g ? static_cast<double> (g->background ()) * frame_.scale : 0.0;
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
