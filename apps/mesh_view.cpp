// SPDX-License-Identifier: BSD-3-Clause
// The viewer of pcl_ext_view (see mesh_view.h). The only file of the project that includes the
// PCL visualization and VTK rendering headers (slow to compile). The X11 display check is in
// x_display.cpp, away from Xlib's macros.

#include "mesh_view.h"

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/vtk_lib_io.h>
#include <pcl/visualization/pcl_visualizer.h>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCoordinate.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkObject.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

namespace pcl_ext {
namespace view {

namespace {

constexpr double kBackground[3] = {0.13, 0.14, 0.17};
constexpr double kMeshColor[3] = {0.86, 0.80, 0.68};
constexpr double kPointColor[3] = {0.55, 0.80, 1.00};
constexpr const char* kDistanceTitle = "distance to the nearest input point [% of bbox diagonal]";

struct Box
{
  double lo[3] = {std::numeric_limits<double>::max (), std::numeric_limits<double>::max (),
                  std::numeric_limits<double>::max ()};
  double hi[3] = {-std::numeric_limits<double>::max (), -std::numeric_limits<double>::max (),
                  -std::numeric_limits<double>::max ()};
  void add (double x, double y, double z)
  {
    if (!std::isfinite (x) || !std::isfinite (y) || !std::isfinite (z))
      return;
    const double p[3] = {x, y, z};
    for (int i = 0; i < 3; ++i)
    {
      lo[i] = std::min (lo[i], p[i]);
      hi[i] = std::max (hi[i], p[i]);
    }
  }
  bool valid () const { return lo[0] <= hi[0]; }
  double diagonal () const
  {
    return valid () ? std::sqrt ((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                 (hi[2] - lo[2]) * (hi[2] - lo[2]))
                    : 0.0;
  }
};

std::size_t triangleCount (const pcl::PolygonMesh& mesh) { return mesh.polygons.size (); }

/** The renderer of PCLVisualizer viewport \a viewport (0: the one covering the whole window). */
vtkRenderer* rendererOf (pcl::visualization::PCLVisualizer& viewer, int viewport)
{
  vtkRendererCollection* rens = viewer.getRendererCollection ();
  rens->InitTraversal ();
  int i = 0;
  while (vtkRenderer* r = rens->GetNextItem ())
    if (i++ == viewport)
      return r;
  throw ViewError ("internal error: no renderer for viewport " + std::to_string (viewport));
}

/** Silences VTK's own warnings (multi-line, on stderr) while alive: failures are reported by us. */
class QuietVTK
{
public:
  QuietVTK () : previous_ (vtkObject::GetGlobalWarningDisplay ()) { vtkObject::GlobalWarningDisplayOff (); }
  ~QuietVTK () { vtkObject::SetGlobalWarningDisplay (previous_); }

private:
  int previous_;
};

/** The scene put into a PCLVisualizer, with the state the keys toggle. */
class SceneView
{
public:
  SceneView (const Scene& scene, const ViewOptions& options, bool interactive)
  {
    if (scene.clouds.empty () && scene.meshes.empty ())
      throw ViewError ("nothing to show");
    if (options.distance_colors && (scene.clouds.empty () || scene.meshes.empty ()))
      throw ViewError ("distance colouring needs a mesh and a point cloud");
    const std::string problem = displayProblem ();
    if (!problem.empty ())
      throw ViewError (problem);

    viewer_ = std::make_unique<pcl::visualization::PCLVisualizer> (scene.title, interactive);
    vtkRenderWindow* win = viewer_->getRenderWindow ();
    if (!interactive)
      win->SetOffScreenRendering (1);
    viewer_->setShowFPS (false);
    viewer_->setSize (options.width, options.height);
    viewer_->setWindowName (scene.title);
    viewer_->setBackgroundColor (kBackground[0], kBackground[1], kBackground[2]);

    const bool split = !scene.clouds.empty () && !scene.meshes.empty ();
    int cloud_port = 0, mesh_port = 0;
    if (split)
    {
      viewer_->createViewPort (0.0, 0.0, 0.5, 1.0, cloud_port);
      viewer_->createViewPort (0.5, 0.0, 1.0, 1.0, mesh_port);
      viewer_->setBackgroundColor (kBackground[0], kBackground[1], kBackground[2], cloud_port);
      viewer_->setBackgroundColor (kBackground[0], kBackground[1], kBackground[2], mesh_port);
    }

    // ---- clouds (left)
    Box cloud_box, all_box;
    std::size_t points = 0;
    for (std::size_t i = 0; i < scene.clouds.size (); ++i)
    {
      const auto& cloud = scene.clouds[i];
      for (const auto& p : *cloud)
      {
        cloud_box.add (p.x, p.y, p.z);
        all_box.add (p.x, p.y, p.z);
      }
      points += cloud->size ();
      const std::string id = "cloud" + std::to_string (i);
      pcl::visualization::PointCloudColorHandlerCustom<pcl::PointXYZ> color (
        cloud, 255 * kPointColor[0], 255 * kPointColor[1], 255 * kPointColor[2]);
      viewer_->addPointCloud<pcl::PointXYZ> (cloud, color, id, cloud_port);
      viewer_->setPointCloudRenderingProperties (pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2, id);
    }

    // ---- meshes (right)
    lut_ = vtkSmartPointer<vtkLookupTable>::New ();
    lut_->SetHueRange (0.667, 0.0); // blue (on the data) to red (far from it)
    lut_->SetNumberOfTableValues (256);
    std::size_t vertices = 0, triangles = 0;
    double max_percent = 0, sum_percent = 0;
    std::size_t counted = 0;
    const double diagonal = cloud_box.diagonal ();
    vtkRenderer* mesh_renderer = rendererOf (*viewer_, mesh_port);
    for (const auto& mesh : scene.meshes)
    {
      const pcl::PointCloud<pcl::PointXYZ> v = meshVertices (*mesh);
      for (const auto& p : v)
        all_box.add (p.x, p.y, p.z);
      vertices += v.size ();
      triangles += triangleCount (*mesh);

      vtkSmartPointer<vtkPolyData> poly;
      pcl::io::mesh2vtk (*mesh, poly);
      if (!poly || poly->GetNumberOfPoints () == 0)
        throw ViewError ("a mesh has no vertices");
      auto normals = vtkSmartPointer<vtkPolyDataNormals>::New ();
      normals->SetInputData (poly);
      normals->ComputePointNormalsOn ();
      normals->ComputeCellNormalsOff ();
      normals->SplittingOff (); // keeps the vertices (and their order: the distances below)
      normals->ConsistencyOff ();
      normals->Update ();
      vtkSmartPointer<vtkPolyData> shaded = normals->GetOutput ();
      // A mesh's own colours (vertex_attributes.h's rgb, read by mesh2vtk as unsigned char
      // scalars) are shown as they are unless the distance colouring is on.
      vtkSmartPointer<vtkDataArray> colours = shaded->GetPointData ()->GetScalars ();
      const bool has_colours = colours && colours->GetDataType () == VTK_UNSIGNED_CHAR &&
                               (colours->GetNumberOfComponents () == 3 || colours->GetNumberOfComponents () == 4) &&
                               colours->GetNumberOfTuples () == shaded->GetNumberOfPoints ();
      shaded->GetPointData ()->SetScalars (nullptr);
      if (has_colours)
      {
        colours->SetName (kColourArray);
        shaded->GetPointData ()->AddArray (colours);
      }

      bool has_distances = false;
      if (!scene.clouds.empty () && diagonal > 0)
      {
        const std::vector<float> d = vertexDistances (*mesh, scene.clouds);
        if (d.size () == static_cast<std::size_t> (shaded->GetNumberOfPoints ()))
        {
          auto values = vtkSmartPointer<vtkFloatArray>::New ();
          values->SetName ("distance_percent");
          values->SetNumberOfTuples (static_cast<vtkIdType> (d.size ()));
          for (std::size_t i = 0; i < d.size (); ++i)
          {
            const double pct = 100.0 * d[i] / diagonal;
            values->SetValue (static_cast<vtkIdType> (i), static_cast<float> (pct));
            if (std::isfinite (pct))
            {
              max_percent = std::max (max_percent, pct);
              sum_percent += pct;
              ++counted;
            }
          }
          shaded->GetPointData ()->AddArray (values);
          has_distances = true;
        }
      }

      auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New ();
      mapper->SetInputData (shaded);
      mapper->SetLookupTable (lut_);
      mapper->UseLookupTableScalarRangeOn ();
      mapper->SetScalarModeToUsePointFieldData ();
      mapper->SetScalarVisibility (0);
      auto actor = vtkSmartPointer<vtkActor>::New ();
      actor->SetMapper (mapper);
      actor->GetProperty ()->SetColor (kMeshColor[0], kMeshColor[1], kMeshColor[2]);
      actor->GetProperty ()->SetSpecular (0.25);
      actor->GetProperty ()->SetSpecularPower (30.0);
      actor->GetProperty ()->SetInterpolationToGouraud ();
      mesh_renderer->AddActor (actor);
      meshes_.push_back ({actor, mapper, has_distances, has_colours});
      showColours (meshes_.back (), false);
    }
    if (counted > 0)
    {
      summary_.computed = true;
      summary_.max_percent = max_percent;
      summary_.mean_percent = sum_percent / static_cast<double> (counted);
      summary_.diagonal = diagonal;
    }
    lut_->SetTableRange (0.0, std::max (max_percent, 1e-6));
    lut_->Build ();
    if (summary_.computed)
    {
      bar_ = vtkSmartPointer<vtkScalarBarActor>::New ();
      bar_->SetLookupTable (lut_);
      bar_->SetTitle (kDistanceTitle);
      bar_->SetOrientationToHorizontal ();
      bar_->SetNumberOfLabels (5);
      bar_->SetLabelFormat ("%.2f");
      bar_->GetPositionCoordinate ()->SetCoordinateSystemToNormalizedViewport ();
      bar_->GetPositionCoordinate ()->SetValue (0.15, 0.84);
      bar_->SetWidth (0.7);
      bar_->SetHeight (0.15);
      bar_->SetBarRatio (0.35);
      bar_->SetUnconstrainedFontSize (true);
      bar_->GetTitleTextProperty ()->SetFontSize (13);
      bar_->GetTitleTextProperty ()->ItalicOff ();
      bar_->GetTitleTextProperty ()->ShadowOff ();
      bar_->GetLabelTextProperty ()->SetFontSize (12);
      bar_->GetLabelTextProperty ()->ItalicOff ();
      bar_->GetLabelTextProperty ()->ShadowOff ();
      bar_->SetVisibility (0);
      mesh_renderer->AddActor2D (bar_);
    }
    distances_available_ = summary_.computed;

    // ---- labels
    const int font = 14;
    if (!scene.title.empty ())
      viewer_->addText (scene.title, 10, options.height - font - 10, font, 1, 1, 1, "title", cloud_port);
    if (!scene.clouds.empty ())
    {
      std::string label = scene.cloud_label;
      if (label.empty ())
        label = std::to_string (points) + " points";
      viewer_->addText (label, 10, 10, font, 1, 1, 1, "cloud_label", cloud_port);
    }
    if (!scene.meshes.empty ())
    {
      std::string label = scene.mesh_label;
      if (label.empty ())
        label = std::to_string (vertices) + " vertices, " + std::to_string (triangles) + " triangles";
      viewer_->addText (label, 10, 10, font, 1, 1, 1, "mesh_label", mesh_port);
    }

    // ---- one camera for every viewport: three-quarter view of the whole bounding sphere
    if (!all_box.valid ())
      throw ViewError ("the scene has no finite point");
    double centre[3], radius = 0.5 * all_box.diagonal ();
    for (int i = 0; i < 3; ++i)
      centre[i] = 0.5 * (all_box.lo[i] + all_box.hi[i]);
    if (!(radius > 0))
      radius = 1.0;
    const double dir_norm = std::sqrt (1.0 + 0.36 + 1.0);
    const double dir[3] = {1.0 / dir_norm, 0.6 / dir_norm, 1.0 / dir_norm};
    const double view_angle = 30.0;
    const double port_width = split ? 0.5 * options.width : options.width;
    const double aspect = port_width / options.height;
    const double half = std::atan (std::tan (0.5 * view_angle * M_PI / 180.0) * std::min (1.0, aspect));
    const double distance = 1.05 * radius / std::sin (half);
    auto camera = vtkSmartPointer<vtkCamera>::New ();
    camera->SetViewAngle (view_angle);
    camera->SetFocalPoint (centre);
    camera->SetPosition (centre[0] + distance * dir[0], centre[1] + distance * dir[1], centre[2] + distance * dir[2]);
    camera->SetViewUp (0.0, 1.0, 0.0);
    camera->SetClippingRange (std::max (distance - 1.5 * radius, 1e-3 * distance), distance + 1.5 * radius);
    vtkRendererCollection* rens = viewer_->getRendererCollection ();
    rens->InitTraversal ();
    while (vtkRenderer* r = rens->GetNextItem ())
      r->SetActiveCamera (camera);

    setWireframe (options.wireframe);
    setDistanceColors (options.distance_colors);
  }

  pcl::visualization::PCLVisualizer& viewer () { return *viewer_; }
  const DistanceSummary& summary () const { return summary_; }

  void setWireframe (bool on)
  {
    wireframe_ = on;
    for (auto& m : meshes_)
    {
      if (on)
        m.actor->GetProperty ()->SetRepresentationToWireframe ();
      else
        m.actor->GetProperty ()->SetRepresentationToSurface ();
      m.actor->GetProperty ()->SetLighting (true);
    }
  }

  void setDistanceColors (bool on)
  {
    distance_colors_ = on && distances_available_;
    for (auto& m : meshes_)
      showColours (m, distance_colors_);
    if (bar_)
      bar_->SetVisibility (distance_colors_ ? 1 : 0);
  }

  void onKey (const pcl::visualization::KeyboardEvent& event)
  {
    if (!event.keyDown ())
      return;
    const std::string key = event.getKeySym ();
    if (key == "m" || key == "M")
    {
      setWireframe (!wireframe_);
      std::cout << "mesh: " << (wireframe_ ? "wireframe" : "surface") << std::endl;
    }
    else if (key == "d" || key == "D")
    {
      if (!distances_available_)
        std::cout << "distance colouring: needs a mesh and a point cloud" << std::endl;
      else
      {
        setDistanceColors (!distance_colors_);
        std::cout << "distance colouring: " << (distance_colors_ ? "on" : "off") << std::endl;
      }
    }
    else
      return;
    viewer_->getRenderWindow ()->Render ();
  }

private:
  static constexpr const char* kColourArray = "mesh_colours";
  struct MeshActor
  {
    vtkSmartPointer<vtkActor> actor;
    vtkSmartPointer<vtkPolyDataMapper> mapper;
    bool has_distances;
    bool has_colours;
  };

  /** The distances (through the lookup table) when \a distances, else the mesh's own colours,
    * else the uniform mesh colour. */
  static void showColours (MeshActor& m, bool distances)
  {
    if (distances && m.has_distances)
    {
      m.mapper->SelectColorArray ("distance_percent");
      m.mapper->SetColorModeToMapScalars ();
      m.mapper->SetScalarVisibility (1);
    }
    else if (m.has_colours)
    {
      m.mapper->SelectColorArray (kColourArray);
      m.mapper->SetColorModeToDirectScalars ();
      m.mapper->SetScalarVisibility (1);
    }
    else
      m.mapper->SetScalarVisibility (0);
  }

  std::unique_ptr<pcl::visualization::PCLVisualizer> viewer_;
  std::vector<MeshActor> meshes_;
  vtkSmartPointer<vtkLookupTable> lut_;
  vtkSmartPointer<vtkScalarBarActor> bar_;
  DistanceSummary summary_;
  bool distances_available_ = false, distance_colors_ = false, wireframe_ = false;
};

} // namespace

DistanceSummary saveScreenshot (const Scene& scene, const ViewOptions& options, const std::string& png_path)
{
  const QuietVTK quiet;
  SceneView view (scene, options, false);
  vtkRenderWindow* win = view.viewer ().getRenderWindow ();
  win->Render ();

  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New ();
  grab->SetInput (win);
  grab->SetInputBufferTypeToRGB ();
  grab->ReadFrontBufferOff ();
  grab->Update ();
  int dims[3] = {0, 0, 0};
  if (grab->GetOutput ())
    grab->GetOutput ()->GetDimensions (dims);
  if (dims[0] != options.width || dims[1] != options.height)
    throw ViewError ("rendering gave a " + std::to_string (dims[0]) + "x" + std::to_string (dims[1]) +
                     " image instead of " + std::to_string (options.width) + "x" + std::to_string (options.height));

  const std::string tmp = png_path + ".tmp-" + std::to_string (static_cast<long> (::getpid ()));
  auto writer = vtkSmartPointer<vtkPNGWriter>::New ();
  writer->SetFileName (tmp.c_str ());
  writer->SetInputConnection (grab->GetOutputPort ());
  writer->Write ();
  std::error_code ec;
  if (writer->GetErrorCode () != 0 || !std::filesystem::is_regular_file (tmp, ec) ||
      std::filesystem::file_size (tmp, ec) == 0)
  {
    std::remove (tmp.c_str ());
    throw ViewError ("cannot write '" + png_path + "'");
  }
  if (std::rename (tmp.c_str (), png_path.c_str ()) != 0)
  {
    const std::string why = std::strerror (errno);
    std::remove (tmp.c_str ());
    throw ViewError ("cannot rename '" + tmp + "' to '" + png_path + "': " + why);
  }
  return view.summary ();
}

void showInteractive (const Scene& scene, const ViewOptions& options)
{
  SceneView view (scene, options, true);
  view.viewer ().registerKeyboardCallback ([&view] (const pcl::visualization::KeyboardEvent& e) { view.onKey (e); });
  view.viewer ().spin ();
  view.viewer ().close ();
}

} // namespace view
} // namespace pcl_ext
