// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file readme_markers.h
  * \brief How bench_all -readme writes its tables into README.md. */

#include <string>

namespace pcl_ext {
namespace bench {

/** \brief \a text with the lines strictly between the line holding \a begin_marker and the next
  * line holding \a end_marker replaced by \a content (the marker lines kept). False, with \a error
  * set and \a out untouched, when either marker is missing, appears twice, or they are out of
  * order. */
bool replaceBetweenMarkers (const std::string& text, const std::string& begin_marker,
                            const std::string& end_marker, const std::string& content,
                            std::string& out, std::string& error);

} // namespace bench
} // namespace pcl_ext
