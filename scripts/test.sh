#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The whole test suite, in three stages (2 build jobs):
#   1. Release build in BUILD_DIR (default build/) and every ctest test (unit, CLI, fault sweep,
#      viewer, consumer, headless), two at a time;
#   2. AddressSanitizer + UndefinedBehaviorSanitizer build in build-asan/ (no viewer, no bench) and
#      the same tests but the viewer, consumer and headless ones, the four heaviest
#      reconstructions and the cup with a punched floor: any report fails the test;
#   3. libFuzzer on every reader (scripts/fuzz.sh, FUZZ_SECONDS per reader, default 30, two readers
#      at a time): its regressions first, then fuzzing from the seeds; any finding fails.
# usage: scripts/test.sh [BUILD_DIR]
# Environment: PCL_EXT_TEST_STAGES (default "1 2 3"), FUZZ_SECONDS.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-build}
stages=${PCL_EXT_TEST_STAGES:-1 2 3}
cd "$root"

if [[ " $stages " == *" 1 "* ]]; then
  echo "== stage 1: Release build and tests ($build)"
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
  cmake --build "$build" -j2
  ctest --test-dir "$build" --output-on-failure -j2
fi

if [[ " $stages " == *" 2 "* ]]; then
  echo "== stage 2: ASan + UBSan build and tests (build-asan)"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_EXT_SANITIZE=ON -DPCL_EXT_WITH_VIEWER=OFF \
    -DPCL_EXT_BUILD_BENCH=OFF
  cmake --build build-asan -j2
  # Leaks are not checked: PCL, VTK and OpenVDB keep process-lifetime singletons.
  # alloc_dealloc_mismatch=0: libpcl_io's own vtk2mesh (pcl::io::loadPolygonFile, both frames in
  # the uninstrumented library) allocates with malloc and frees with operator delete.
  # (test/CMakeLists.txt gives each test 1500 s here: the heaviest take minutes under ASan.)
  # Also left to stage 1: the four heaviest reconstructions (1 350 of the stage's 5 850 test-seconds
  # on a loaded machine, and over half of its wall time in their -j2 slots), and the cup's punched floor; every code path they
  # take runs here in a lighter test (the TVSpline and Boolean suites, cli.boolean, the LevelSetPDE
  # suite).
  # The cup's punched floor (LevelSetPDE.AHolePunchedByTheFlow...) takes the simple-erosion retry
  # the dumbbell's split test takes here too.
  asan_heavy='TVSpline\.TotalVariationRemovesSheetsOnSparseAndNoisySamples|Boolean\.(LevelSetPDE|TVSpline)UnionIntersectionDifferenceOfTwoSpheres|LevelSetPDE\.(NarrowHandleHoleStaysOpen|AHolePunchedByTheFlowIsUndoneByErodingThroughSimplePoints)'
  ASAN_OPTIONS=detect_leaks=0:alloc_dealloc_mismatch=0:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2 -E "^(consumer|headless|view\.|${asan_heavy})"
fi

if [[ " $stages " == *" 3 "* ]]; then
  echo "== stage 3: fuzzing the readers"
  scripts/fuzz.sh "${FUZZ_SECONDS:-30}"
fi
