// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file methods.h
  * \brief The reconstruction methods the benchmark knows. Adding a method = one entry in the
  * table of methods.cpp; bench_all asks `bench_run -list` for the table, so nothing else changes.
  */

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/PolygonMesh.h>

#include <string>
#include <utility>
#include <vector>

namespace pcl_ext {
namespace bench {

/** \brief Command-line settings; a negative value means "the method's default". */
struct MethodOptions
{
  int resolution = -1; ///< grid cells along the longest side (levelset) / per axis (hoppe)
  int depth = -1;      ///< octree depth (poisson)
  int winding_steps = -1; ///< levelset: max_steps_coarse_winding (-1: the class default; a sweep)
  int winding_coarse = -1; ///< levelset: > 0 sets winding_finest = false (the runner-up of that default)
  int refine_levels = -1; ///< tvspline, levelset: local refinement levels (-1: the class default)
  /** levelset: 0 lets the flow erode through any voxel, even after a split (no simple_erosion_retry:
    * the runner-up of that default); 1 erodes through simple points only, always (simple_erosion). */
  int simple_erosion = -1;
  int tv_fine_iterations = -1; ///< tvspline: split Bregman iterations of every finer level (-1: the class default; a sweep)
  int tv_sampling = 0; ///< tvspline: mesh voxels per spline cell (0: the class default)
  int tv_data_projection = -2; ///< tvspline: setDataProjection (-1, 0, 1; -2: the class default)
  double band_width = 0.0; ///< levelset: band_width, the winding start's band half width in voxels (0: the class default; a sweep)
  int restore_lips = -1; ///< levelset: setRestoreLostSamples (0 / 1; -1: the class default)
};

/** \brief What a run reports besides its mesh ("key value" lines on stdout). */
struct MethodReport
{
  std::string error;                                   ///< non-empty: the run failed
  std::vector<std::pair<std::string, double>> values;  ///< e.g. phase times in seconds
  std::string settings;                                ///< the parameters actually used
};

/** \brief One reconstruction method. \a run gets the input as loaded from the PCD file and
  * whether it carries normals (normal_x/y/z fields). */
struct Method
{
  const char* name;
  bool needs_normals; ///< false: also runs on pcl::PointXYZ input
  /** true: bench_all passes its -resolution (default none: the automatic resolution; 128 with -quick) to this method;
    * false: the method keeps its fixed benchmark setting (the PCL peers). */
  bool follows_resolution;
  const char* description;
  void (*run) (const pcl::PCLPointCloud2& input, bool has_normals, const MethodOptions& options,
               pcl::PolygonMesh& output, MethodReport& report);
};

/** \brief The input as a typed PCL cloud (the run functions of methods.cpp and pcl_peers.cpp). */
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr
convert (const pcl::PCLPointCloud2& input)
{
  typename pcl::PointCloud<PointT>::Ptr cloud (new pcl::PointCloud<PointT>);
  pcl::fromPCLPointCloud2 (input, *cloud);
  return cloud;
}

/** \brief All methods built into this bench_run, in table order. */
const std::vector<Method>& methods ();

/** \brief The method called \a name, or nullptr. */
const Method* findMethod (const std::string& name);

} // namespace bench
} // namespace pcl_ext
