#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Build the benchmark (Release, in build-bench/) and run it: bench/run.sh [bench_all flags]
#   bench/run.sh                      full table -> bench/results/latest.md
#   bench/run.sh -quick               smoke run   -> bench/results/tmp/quick.md
#   bench/run.sh -inputs clean,noisy -methods levelset,poisson -resolution 128
# Environment: BUILD_DIR (default <repo>/build-bench), JOBS (default 2),
#              DATA_DIR (ground-truth meshes, default <repo>/../shared/data).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
build="${BUILD_DIR:-$root/build-bench}"
jobs="${JOBS:-2}"

config=(-S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release)
if [[ -n "${DATA_DIR:-}" ]]; then
  config+=("-DPCL_EXT_BENCH_DATA_DIR=$DATA_DIR")
fi
cmake "${config[@]}"
# Only what the benchmark needs (bench_all depends on bench_run and sample_mesh).
cmake --build "$build" -j "$jobs" --target bench_all test_readme_markers test_mesh_metrics

# The metric code first (the library's, test/geometry/test_mesh_metrics.cpp): if it is wrong, the table is worthless.
"$build/test/test_mesh_metrics" --gtest_brief=1
"$build/bench/test_readme_markers" --gtest_brief=1

exec "$build/bench/bench_all" "$@"
