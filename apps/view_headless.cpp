// SPDX-License-Identifier: BSD-3-Clause
// pcl_ext_view without rendering (CMake option PCL_EXT_WITH_VIEWER=OFF): the build for machines
// without VTK's rendering modules or X11. The tools keep their -view / -screenshot flags and refuse
// them with one line, before any reconstruction (displayProblem() is checked first).

#include "mesh_view.h"

namespace pcl_ext {
namespace view {

namespace {
const char* const kNotBuilt =
  "this build has no viewer (configured with -DPCL_EXT_WITH_VIEWER=OFF); rebuild with "
  "-DPCL_EXT_WITH_VIEWER=ON (needs PCL's visualization module, VTK and X11)";
}

std::string displayProblem () { return kNotBuilt; }

DistanceSummary saveScreenshot (const Scene&, const ViewOptions&, const std::string&)
{
  throw ViewError (kNotBuilt);
}

void showInteractive (const Scene&, const ViewOptions&) { throw ViewError (kNotBuilt); }

} // namespace view
} // namespace pcl_ext
