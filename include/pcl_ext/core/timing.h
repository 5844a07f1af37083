// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file timing.h
  * \brief Wall-clock seconds of the phases the results report (one definition for the library,
  * the tools and the benchmark). */

#include <chrono>

namespace pcl_ext {
namespace numerics {

/** \brief Seconds elapsed since \a start on std::chrono::steady_clock. */
inline double
secondsSince (std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double> (std::chrono::steady_clock::now () - start).count ();
}

} // namespace numerics
} // namespace pcl_ext
