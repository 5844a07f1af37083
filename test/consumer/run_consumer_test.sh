#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs a built pcl_ext into a temporary prefix, then configures, builds and runs the consumer
# project against that prefix (find_package(pcl_ext) + pcl_ext::surface, pcl_ext::io).
# usage: test/consumer/run_consumer_test.sh BUILD_DIR
set -euo pipefail

if [[ $# -ne 1 || ! -f $1/CMakeCache.txt ]]; then
  echo "usage: $0 BUILD_DIR (a configured and built pcl_ext build tree)" >&2
  exit 2
fi
build=$(cd "$1" && pwd)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/pcl_ext_consumer.XXXXXX")
trap 'rm -rf "$work"' EXIT

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" ||
  { cat "$work/install.log"; exit 1; }
# The installed pcd_to_mesh finds its viewer module (apps/view_loader.cpp) in <prefix>/<libdir>/pcl_ext:
# without a display it must say so, not that the module is missing.
if grep -q '^PCL_EXT_WITH_VIEWER:BOOL=ON' "$build/CMakeCache.txt"; then
  printf '0 0 0\n1 0 0\n0 1 0\n0 0 1\n' >"$work/tiny.xyz"
  rc=0
  env -u DISPLAY "$work/prefix/bin/pcd_to_mesh" "$work/tiny.xyz" "$work/tiny.ply" -screenshot "$work/tiny.png" \
    >"$work/view.out" 2>"$work/view.err" || rc=$?
  if [[ $rc -eq 0 ]] || ! grep -q 'X display' "$work/view.err" || grep -q 'viewer module' "$work/view.err"; then
    cat "$work/view.err" >&2
    echo "FAIL [consumer]: the installed pcd_to_mesh did not load its viewer module (exit $rc)" >&2
    exit 1
  fi
fi
cmake -S "$here" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release
cmake --build "$work/build" -j2
(cd "$work" && "$work/build/consumer")
