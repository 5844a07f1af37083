// SPDX-License-Identifier: BSD-3-Clause
// pcl_ext_view for pcd_to_mesh: the same interface as mesh_view.cpp, with the rendering in a
// module opened at the first call (view_module.cpp). PCLVisualizer, VTK's rendering modules and
// X11 are about 12 MB of resident pages at start-up (pcd_to_mesh -h: 69 MB with them linked, 57 MB
// without), which every reconstruction paid whether it drew or not.
//
// Where the module is looked for: beside the executable (the build tree), then
// <exe>/../<libdir>/pcl_ext/ (an installed copy), then where the build put it.

#include "cli_args.h"
#include "mesh_view.h"

#include <dlfcn.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace pcl_ext {
namespace view {

namespace {

struct Module
{
  void (*display_problem) (std::string*) = nullptr;
  bool (*save_screenshot) (const Scene*, const ViewOptions*, const std::string*, DistanceSummary*, std::string*) = nullptr;
  bool (*show_interactive) (const Scene*, const ViewOptions*, std::string*) = nullptr;
  std::string error; ///< non-empty: the module could not be used
};

Module
load ()
{
  Module m;
  const std::string dir = pcl_ext::tools::executableDirectory ();
  std::vector<std::string> candidates;
  if (!dir.empty ())
  {
    candidates.push_back (dir + PCL_EXT_VIEW_MODULE_NAME);
    candidates.push_back (dir + PCL_EXT_VIEW_MODULE_INSTALLED);
  }
  candidates.push_back (PCL_EXT_VIEW_MODULE_BUILT);
  std::string why;
  for (const std::string& path : candidates)
  {
    if (::access (path.c_str (), R_OK) != 0)
      continue;
    void* handle = ::dlopen (path.c_str (), RTLD_NOW | RTLD_LOCAL);
    if (!handle)
    {
      const char* e = ::dlerror ();
      why = e ? e : ("cannot open " + path);
      continue;
    }
    m.display_problem = reinterpret_cast<decltype (m.display_problem)> (::dlsym (handle, "pcl_ext_view_display_problem"));
    m.save_screenshot = reinterpret_cast<decltype (m.save_screenshot)> (::dlsym (handle, "pcl_ext_view_save_screenshot"));
    m.show_interactive = reinterpret_cast<decltype (m.show_interactive)> (::dlsym (handle, "pcl_ext_view_show_interactive"));
    if (m.display_problem && m.save_screenshot && m.show_interactive)
      return m; // stays loaded until the process exits
    why = path + " lacks the viewer's entry points";
  }
  m.error = "the viewer module " + std::string (PCL_EXT_VIEW_MODULE_NAME) + " was not found or did not load" +
            (why.empty () ? std::string (" (looked beside the executable and in ") + dir + PCL_EXT_VIEW_MODULE_INSTALLED + ")"
                          : ": " + why);
  return m;
}

const Module&
module ()
{
  static const Module m = load ();
  return m;
}

} // namespace

std::string
displayProblem ()
{
  const Module& m = module ();
  if (!m.error.empty ())
    return m.error;
  std::string problem;
  m.display_problem (&problem);
  return problem;
}

DistanceSummary
saveScreenshot (const Scene& scene, const ViewOptions& options, const std::string& png_path)
{
  const Module& m = module ();
  if (!m.error.empty ())
    throw ViewError (m.error);
  DistanceSummary summary;
  std::string error;
  if (!m.save_screenshot (&scene, &options, &png_path, &summary, &error))
    throw ViewError (error);
  return summary;
}

void
showInteractive (const Scene& scene, const ViewOptions& options)
{
  const Module& m = module ();
  if (!m.error.empty ())
    throw ViewError (m.error);
  std::string error;
  if (!m.show_interactive (&scene, &options, &error))
    throw ViewError (error);
}

} // namespace view
} // namespace pcl_ext
