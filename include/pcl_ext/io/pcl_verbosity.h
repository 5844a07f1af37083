// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file pcl_verbosity.h
  * \brief PCL's console verbosity changed for a scope and restored when it ends (also when an
  * exception leaves it): the readers, writers and tools silence PCL's readers, writers and classes where they report
  * the failure themselves, in one line. */

#include <pcl/console/print.h>

namespace pcl_ext {
namespace io {

class ScopedPclVerbosity
{
public:
  /** Sets \a level (default: nothing but L_ALWAYS) when \a apply, and restores the former level
    * at the end of the scope either way. */
  explicit ScopedPclVerbosity (bool apply = true, pcl::console::VERBOSITY_LEVEL level = pcl::console::L_ALWAYS)
    : saved_ (pcl::console::getVerbosityLevel ())
  {
    if (apply)
      pcl::console::setVerbosityLevel (level);
  }
  ~ScopedPclVerbosity () { pcl::console::setVerbosityLevel (saved_); }
  ScopedPclVerbosity (const ScopedPclVerbosity&) = delete;
  ScopedPclVerbosity& operator= (const ScopedPclVerbosity&) = delete;

private:
  pcl::console::VERBOSITY_LEVEL saved_;
};

} // namespace io
} // namespace pcl_ext
