#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Fuzz every reader of pcl_ext_io with libFuzzer (clang-14, ASan + UBSan), seeded with the valid
# files of test/fuzz/seeds/ (every property type and body kind; test/fuzz/make_seeds.py wrote them).
#   scripts/fuzz.sh [SECONDS_PER_READER]   (default 60; the README's test command uses 60)
# Every file in test/fuzz/regressions/<format>/ (inputs that crashed once) is run first and must
# pass. Prints one row per reader and exits 1 on any finding (crash, sanitizer report, timeout of
# 10 s per input, more than 2 GB); the input is kept in <build>/fuzz/findings/ to add to regressions/.
# Environment: BUILD_DIR (default <repo>/build-fuzz), JOBS (build jobs, default 2), FUZZ_READERS
# (default "pcd ply xyz off"), FUZZ_PARALLEL (readers fuzzed at the same time, default 2).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-60}
build=${BUILD_DIR:-$root/build-fuzz}
jobs=${JOBS:-2}
readers=${FUZZ_READERS:-pcd ply xyz off}
parallel=${FUZZ_PARALLEL:-2}
cd "$root"

CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_EXT_SANITIZE=ON \
  -DPCL_EXT_FUZZ=ON -DPCL_EXT_BUILD_TESTS=OFF -DPCL_EXT_BUILD_APPS=OFF -DPCL_EXT_BUILD_BENCH=OFF \
  -DPCL_EXT_WITH_VIEWER=OFF >"$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$jobs" --target fuzz_pcd fuzz_ply fuzz_xyz fuzz_off

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:alloc_dealloc_mismatch=0:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
printf '%-6s %-12s %-10s %s\n' reader regressions executions result
# One reader: its regressions, then SECONDS of fuzzing; its row in $build/fuzz/FORMAT.row.
fuzz_reader() {
  local format=$1
  local fuzzer="$build/test/fuzz/fuzz_$format"
  local work="$build/fuzz/$format"
  local findings="$build/fuzz/findings"
  local row="$build/fuzz/$format.row"
  rm -f "$row"
  rm -rf "$work"
  mkdir -p "$work" "$findings"
  cp "test/fuzz/seeds/$format"/* "$work/"
  local regressions=0
  if compgen -G "test/fuzz/regressions/$format/*" >/dev/null; then
    regressions=$(ls "test/fuzz/regressions/$format" | grep -vc README || true)
    if ! "$fuzzer" "test/fuzz/regressions/$format"/* >"$build/fuzz/$format.regressions.log" 2>&1; then
      printf '%-6s %-12s %-10s %s\n' "$format" "$regressions" - "FAILED (see $build/fuzz/$format.regressions.log)" >"$row"
      return 1
    fi
  fi
  local log="$build/fuzz/$format.log" result rc=0
  if "$fuzzer" "$work" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
       -malloc_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$findings/$format-" >"$log" 2>&1; then
    result=ok
  else
    result="FINDING (see $log, input in $findings/)"
    rc=1
  fi
  local runs
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  printf '%-6s %-12s %-10s %s\n' "$format" "$regressions" "$runs" "$result" >"$row"
  return $rc
}

status=0
pids=()
for format in $readers; do
  fuzz_reader "$format" &
  pids+=($!)
  if (( ${#pids[@]} >= parallel )); then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do
  wait "$pid" || status=1
done
for format in $readers; do
  if [[ -f $build/fuzz/$format.row ]]; then
    cat "$build/fuzz/$format.row"
  else
    printf '%-6s %-12s %-10s %s\n' "$format" - - "FAILED (no result: unknown reader or a setup error)"
    status=1
  fi
done
exit $status
