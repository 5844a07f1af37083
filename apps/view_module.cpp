// SPDX-License-Identifier: BSD-3-Clause
// The entry points of the viewer module (libpcl_ext_view_module.so: mesh_view.cpp, x_display.cpp,
// view_common.cpp), which pcd_to_mesh opens only for -view / -screenshot (view_loader.cpp): the
// rendering stack (PCLVisualizer, VTK's rendering, X11) is then not loaded by a run that does not
// draw. Failures come back as a message, not as an exception through the module boundary.

#include "mesh_view.h"

#include <exception>

using pcl_ext::view::DistanceSummary;
using pcl_ext::view::Scene;
using pcl_ext::view::ViewOptions;

extern "C" {

void
pcl_ext_view_display_problem (std::string* problem)
{
  *problem = pcl_ext::view::displayProblem ();
}

bool
pcl_ext_view_save_screenshot (const Scene* scene, const ViewOptions* options, const std::string* png_path,
                              DistanceSummary* summary, std::string* error)
{
  try
  {
    *summary = pcl_ext::view::saveScreenshot (*scene, *options, *png_path);
    return true;
  }
  catch (const std::exception& e)
  {
    *error = e.what ();
    return false;
  }
}

bool
pcl_ext_view_show_interactive (const Scene* scene, const ViewOptions* options, std::string* error)
{
  try
  {
    pcl_ext::view::showInteractive (*scene, *options);
    return true;
  }
  catch (const std::exception& e)
  {
    *error = e.what ();
    return false;
  }
}

} // extern "C"
