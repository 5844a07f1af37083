// SPDX-License-Identifier: BSD-3-Clause
// pcl_ext::view::displayProblem: whether an X display can be opened. Kept apart from mesh_view.cpp
// because Xlib.h defines macros (Status, None, Bool, ...) that clash with VTK and PCL names.
// Checked before VTK is asked for a window: Debian's VTK 9.1 renders through GLX (offscreen too)
// and aborts the process when it cannot open the display.

#include "mesh_view.h"

#include <X11/Xlib.h>

#include <cstdlib>

namespace pcl_ext {
namespace view {

std::string displayProblem ()
{
  const char* name = std::getenv ("DISPLAY");
  const std::string hint = ": rendering needs an X server; without a screen run under "
                           "xvfb-run -a -s \"-screen 0 1600x1200x24\" (Debian package xvfb)";
  if (!name || !*name)
    return "no X display ($DISPLAY is not set)" + hint;
  Display* display = XOpenDisplay (name);
  if (!display)
    return "cannot open X display '" + std::string (name) + "'" + hint;
  XCloseDisplay (display);
  return {};
}

} // namespace view
} // namespace pcl_ext
