// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file mesh_view.h
  * \brief Viewer of input points and reconstructed meshes (static library pcl_ext_view), built on
  * pcl::visualization::PCLVisualizer: an interactive window or an offscreen PNG screenshot.
  *
  * The scene has the clouds in the left viewport and the meshes in the right one (one viewport
  * when either is missing), both seen by the same camera: the whole object from the direction
  * (1, 0.6, 1), looking at the centre of the bounding box, at the distance where the bounding
  * sphere fits. Meshes are shaded with vertex normals; optionally they are coloured by the
  * distance of each vertex to the nearest input point (pcl::KdTreeFLANN), in percent of the
  * diagonal of the bounding box of the points, with a colour bar.
  *
  * Rendering needs an X display (Debian's VTK 9.1 renders through GLX, offscreen too); without
  * one, run under `xvfb-run -a -s "-screen 0 1600x1200x24" ...`. This header includes no VTK or
  * PCL visualization header (they compile slowly): only mesh_view.cpp does.
  *
  * Built with -DPCL_EXT_WITH_VIEWER=OFF (no VTK rendering, no X), the library has the same
  * interface: displayProblem() then says that the viewer was not built, and saveScreenshot() and
  * showInteractive() throw ViewError with that reason (view_headless.cpp).
  */

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_ext {
namespace view {

/** Every failure of this library, as one line. */
struct ViewError : std::runtime_error
{
  explicit ViewError (const std::string& what) : std::runtime_error (what) {}
};

struct Scene
{
  std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> clouds; ///< left viewport
  std::vector<pcl::PolygonMesh::ConstPtr> meshes;               ///< right viewport
  std::string title;       ///< window title; also drawn in the top-left corner of the image
  std::string cloud_label; ///< drawn under the clouds (default: number of points)
  std::string mesh_label;  ///< drawn under the meshes (default: vertices and triangles)
};

struct ViewOptions
{
  int width = 1200, height = 600; ///< window or image size in pixels
  bool distance_colors = false;   ///< initial state (key 'd' toggles it in the window)
  bool wireframe = false;         ///< initial state (key 'm' toggles it in the window)
};

/** Statistics of the distance colouring, in percent of the cloud's bounding-box diagonal. */
struct DistanceSummary
{
  bool computed = false;
  double max_percent = 0, mean_percent = 0, diagonal = 0;
};

/** \brief Empty when an X display can be opened, else a one-line reason with the xvfb-run hint. */
std::string displayProblem ();

/** \brief Parse "WxH" (each 16 ... 8192). */
bool parseSize (const std::string& text, int& width, int& height);

/** \brief Render the scene offscreen and write it to \a png_path (written to a temporary file
  * beside it and renamed: no partial file on failure).
  * \throws ViewError (no display, empty scene, rendering or writing failed). */
DistanceSummary saveScreenshot (const Scene& scene, const ViewOptions& options, const std::string& png_path);

/** \brief Open the window and return when it is closed. Keys besides PCLVisualizer's ('h' lists
  * them): 'm' mesh wireframe on/off, 'd' distance colouring on/off.
  * \throws ViewError. */
void showInteractive (const Scene& scene, const ViewOptions& options);

/** \brief Distance of each vertex of \a mesh to the nearest finite point of \a clouds
  * (pcl::KdTreeFLANN), in the clouds' units. Empty when the clouds have no finite point. */
std::vector<float> vertexDistances (const pcl::PolygonMesh& mesh,
                                    const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& clouds);

/** \brief The vertices of \a mesh as points (PCL's field-mapping warnings muted). */
pcl::PointCloud<pcl::PointXYZ> meshVertices (const pcl::PolygonMesh& mesh);

/** \brief The key bindings, for the tools' help texts (several lines). */
std::string keyHelp ();

} // namespace view
} // namespace pcl_ext
