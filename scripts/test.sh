#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Configure, build (2 jobs) and run the whole test suite.
# usage: scripts/test.sh [BUILD_DIR]     (default: build, next to this script's parent)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-build}
cd "$root"

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j2
ctest --test-dir "$build" --output-on-failure
