// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file memory.h
  * \brief The memory a run may use and what it used: both classes estimate their peak before the
  * heavy work and refuse above the limit (issue 21), instead of being killed by the system. */

#include <cstddef>
#include <string>

namespace pcl_ext {
namespace numerics {

/** \brief Physical memory the system can still give (Linux: MemAvailable of /proc/meminfo), in
  * bytes; 0 when unknown (then no limit applies unless one is set). */
std::size_t availableMemoryBytes ();

/** \brief Resident memory of this process now (/proc/self/statm), in bytes; 0 when unknown. */
std::size_t currentResidentBytes ();

/** \brief Peak resident memory of this process so far (getrusage), in bytes; 0 when unknown. */
std::size_t peakResidentBytes ();

/** \brief "1.23 GB", "456 MB" (decimal units, three digits). */
std::string formatBytes (double bytes);

/** \brief The limit a run checks its estimate against: \a max_memory_bytes when > 0, else what
  * availableMemoryBytes () reports (0: none). */
std::size_t memoryLimit (std::size_t max_memory_bytes);

/** \brief The one refusal of both methods: "needs about E at resolution R (estimated), more than
  * the L allowed (max_memory) / available; resolution F would fit (about G)" (\a fit 0: none). */
std::string memoryRefusal (double estimate, int resolution, std::size_t limit, bool limit_given, int fit,
                           double fit_estimate);

} // namespace numerics
} // namespace pcl_ext
