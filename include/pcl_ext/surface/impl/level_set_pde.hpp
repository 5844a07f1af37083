// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <pcl_ext/surface/input_preparation.h>
#include <pcl_ext/surface/level_set_pde.h>
#include <pcl_ext/surface/pcl_mesh.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/search/kdtree.h>

#include <chrono>

template <typename PointT>
pcl::LevelSetPDE<PointT>::LevelSetPDE ()
{
  // The tree is (re)built in run() once the input is validated, on the finite points only.
  this->check_tree_ = false;
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::fail (const std::string& message)
{
  last_error_ = message;
  PCL_ERROR ("[pcl::%s::reconstruct] %s\n", getClassName ().c_str (), message.c_str ());
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::reconstruct (pcl::PolygonMesh& output)
{
  output = pcl::PolygonMesh ();
  result_ = pcl_ext::numerics::LevelSetPDEResult ();
  last_error_.clear ();
  if (!input_)
  {
    fail ("no input cloud was given");
    return;
  }
  SurfaceReconstruction<PointT>::reconstruct (output);
  if (!last_error_.empty () || output.polygons.empty ())
  {
    if (last_error_.empty ())
      fail ("the input cloud is empty");
    output = pcl::PolygonMesh ();
    output.header = input_->header;
  }
}

template <typename PointT> bool
pcl::LevelSetPDE<PointT>::run (pcl_ext::numerics::IndexedMesh& mesh, pcl_ext::numerics::Frame& frame)
{
  const auto t0 = std::chrono::steady_clock::now ();
  if (pcl_ext::numerics::Status s = pcl_ext::numerics::validate (params_); !s.ok)
  {
    fail (s.message);
    return false;
  }
  pcl_ext::detail::PreparedInput in;
  pcl_ext::detail::prepareInput (*input_, *indices_, use_normals_, in);
  if (pcl_ext::numerics::Status s = pcl_ext::detail::checkGeometry (in.points, 10); !s.ok)
  {
    fail (s.message);
    return false;
  }
  if (!tree_)
    tree_.reset (new pcl::search::KdTree<PointT> (false));
  {
    // Only the finite points go into the tree: FLANN must not see NaN coordinates.
    auto finite = std::make_shared<pcl::Indices> (in.original.begin (), in.original.end ());
    tree_->setInputCloud (input_, finite);
  }
  pcl_ext::detail::PclNeighborSearch<PointT> search (*tree_, in);
  pcl_ext::numerics::RbfDistance rbf;
  if (pcl_ext::numerics::Status s = rbf.build (in.points, in.normals, search, params_.rbf); !s.ok)
  {
    fail (s.message);
    return false;
  }
  const double rbf_seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  if (pcl_ext::numerics::Status s = pcl_ext::numerics::solveLevelSetPDE (rbf, params_, result_, progress_); !s.ok)
  {
    if (result_.cancelled)
    {
      last_error_ = "cancelled by the progress callback";
      PCL_WARN ("[pcl::%s::reconstruct] cancelled by the progress callback\n", getClassName ().c_str ());
    }
    else
      fail (s.message);
    return false;
  }
  result_.rbf_seconds = rbf_seconds;
  result_.field.setFrame (in.frame);
  mesh = result_.mesh;
  frame = in.frame;
  return true;
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::performReconstruction (pcl::PolygonMesh& output)
{
  pcl_ext::numerics::IndexedMesh mesh;
  pcl_ext::numerics::Frame frame;
  const auto header = output.header;
  if (!run (mesh, frame))
  {
    output = pcl::PolygonMesh ();
    output.header = header;
    return;
  }
  pcl_ext::toPolygonMesh (mesh, frame, output);
  output.header = header;
}

template <typename PointT> void
pcl::LevelSetPDE<PointT>::performReconstruction (pcl::PointCloud<PointT>& points,
                                                 std::vector<pcl::Vertices>& polygons)
{
  pcl_ext::numerics::IndexedMesh mesh;
  pcl_ext::numerics::Frame frame;
  points.clear ();
  polygons.clear ();
  if (!run (mesh, frame))
    return;
  points.resize (mesh.vertices.size ());
  for (std::size_t i = 0; i < mesh.vertices.size (); ++i)
  {
    const Eigen::Vector3d w = frame.toWorld (mesh.vertices[i]);
    points[i].x = static_cast<float> (w.x ());
    points[i].y = static_cast<float> (w.y ());
    points[i].z = static_cast<float> (w.z ());
  }
  polygons.resize (mesh.triangles.size ());
  for (std::size_t t = 0; t < mesh.triangles.size (); ++t)
    polygons[t].vertices = {static_cast<pcl::index_t> (mesh.triangles[t][0]),
                            static_cast<pcl::index_t> (mesh.triangles[t][1]),
                            static_cast<pcl::index_t> (mesh.triangles[t][2])};
}
