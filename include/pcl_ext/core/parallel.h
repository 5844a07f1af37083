// SPDX-License-Identifier: BSD-3-Clause
// Parallel loops on TBB, the scheduler OpenVDB already runs: one thread pool for the whole
// library (OpenMP beside TBB oversubscribed the cores and spent its time spinning).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <cstddef>

namespace pcl_ext {
namespace numerics {
namespace detail {

/** body(begin, end) over [0, n) in chunks of at least \a grain. */
template <typename Body> void
parallelChunks (long n, long grain, const Body& body)
{
  if (n <= 0)
    return;
  tbb::parallel_for (tbb::blocked_range<long> (0, n, grain),
                     [&] (const tbb::blocked_range<long>& r) { body (r.begin (), r.end ()); });
}

/** f(i) for i in [0, n). */
template <typename F> void
parallelFor (long n, const F& f, long grain = 1024)
{
  parallelChunks (n, grain, [&] (long b, long e) {
    for (long i = b; i < e; ++i)
      f (i);
  });
}

/** Sum of body(begin, end) over chunks; deterministic (same split every run). */
template <typename T, typename Body> T
parallelSum (long n, long grain, const Body& body)
{
  if (n <= 0)
    return T{};
  return tbb::parallel_deterministic_reduce (
      tbb::blocked_range<long> (0, n, grain), T{},
      [&] (const tbb::blocked_range<long>& r, T acc) { return acc + body (r.begin (), r.end ()); },
      [] (const T& a, const T& b) { return a + b; });
}

} // namespace detail
} // namespace numerics
} // namespace pcl_ext
