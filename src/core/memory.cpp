// SPDX-License-Identifier: BSD-3-Clause
#include <pcl_ext/core/memory.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <iomanip>

namespace pcl_ext {
namespace numerics {

std::size_t
availableMemoryBytes ()
{
  std::ifstream in ("/proc/meminfo");
  std::string key;
  std::size_t value = 0;
  std::string unit;
  while (in >> key >> value)
  {
    std::getline (in, unit);
    if (key == "MemAvailable:")
      return value * 1024;
  }
  return 0;
}

std::size_t
currentResidentBytes ()
{
  std::ifstream in ("/proc/self/statm");
  std::size_t size = 0, resident = 0;
  if (!(in >> size >> resident))
    return 0;
  return resident * static_cast<std::size_t> (sysconf (_SC_PAGESIZE));
}

std::size_t
peakResidentBytes ()
{
  struct rusage usage;
  std::memset (&usage, 0, sizeof (usage));
  if (getrusage (RUSAGE_SELF, &usage) != 0)
    return 0;
  return static_cast<std::size_t> (usage.ru_maxrss) * 1024; // Linux: kilobytes
}

std::string
formatBytes (double bytes)
{
  std::ostringstream o;
  o << std::setprecision (3);
  if (bytes >= 1e9)
    o << bytes / 1e9 << " GB";
  else
    o << bytes / 1e6 << " MB";
  return o.str ();
}

std::size_t
memoryLimit (std::size_t max_memory_bytes)
{
  return max_memory_bytes > 0 ? max_memory_bytes : availableMemoryBytes ();
}

std::string
memoryRefusal (double estimate, int resolution, std::size_t limit, bool limit_given, int fit, double fit_estimate)
{
  return "needs about " + formatBytes (estimate) + " at resolution " + std::to_string (resolution) +
         " (estimated), more than the " + formatBytes (static_cast<double> (limit)) +
         (limit_given ? " allowed (max_memory)" : " available") +
         (fit > 0 ? "; resolution " + std::to_string (fit) + " would fit (about " + formatBytes (fit_estimate) + ")"
                  : "; no resolution fits: reconstruct fewer points");
}

} // namespace numerics
} // namespace pcl_ext
