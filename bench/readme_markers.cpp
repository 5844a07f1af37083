// SPDX-License-Identifier: BSD-3-Clause
#include "readme_markers.h"

namespace pcl_ext {
namespace bench {

bool
replaceBetweenMarkers (const std::string& text, const std::string& begin_marker, const std::string& end_marker,
                       const std::string& content, std::string& out, std::string& error)
{
  const std::size_t b = text.find (begin_marker);
  const std::size_t e = text.find (end_marker);
  if (b == std::string::npos || e == std::string::npos)
  {
    error = "marker '" + (b == std::string::npos ? begin_marker : end_marker) + "' not found";
    return false;
  }
  if (text.find (begin_marker, b + 1) != std::string::npos || text.find (end_marker, e + 1) != std::string::npos)
  {
    error = "a marker appears more than once";
    return false;
  }
  const std::size_t body = text.find ('\n', b);   // the line after the begin marker
  const std::size_t end_line = text.rfind ('\n', e); // the end of the line before the end marker
  if (e < b || body == std::string::npos || end_line == std::string::npos || end_line < body)
  {
    error = "the markers are out of order or not on lines of their own";
    return false;
  }
  out = text.substr (0, body + 1) + content;
  if (!content.empty () && content.back () != '\n')
    out += '\n';
  out += text.substr (end_line + 1);
  return true;
}

} // namespace bench
} // namespace pcl_ext
