// SPDX-License-Identifier: BSD-3-Clause
// pcl_ext::view::displayProblem: whether an X display can be opened. Kept apart from mesh_view.cpp
// because Xlib.h defines macros (Status, None, Bool, ...) that clash with VTK and PCL names.
// Checked before VTK is asked for a window: Debian's VTK 9.1 renders through GLX (offscreen too)
// and aborts the process when it cannot open the display.
//
// The probe's connection stays open until the process exits. Closing it made the probe the only
// client that ever connected and then left, and an X server started for one command (xvfb-run's
// Xvfb, without -noreset) resets when its last client disconnects: VTK's own connection, opened a
// moment later, then landed in the reset and libvtkRenderingOpenGL2 aborted (about one run in four
// on a loaded machine). Kept open, the server has a client until VTK has connected.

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
  // One probe per process; the connection is deliberately never closed (see above): the OS closes
  // it at exit, after VTK's windows are gone.
  static Display* probe = nullptr;
  static std::string probed_name;
  if (probe && probed_name == name)
    return {};
  Display* display = XOpenDisplay (name);
  if (!display)
    return "cannot open X display '" + std::string (name) + "'" + hint;
  probe = display;
  probed_name = name;
  return {};
}

} // namespace view
} // namespace pcl_ext
