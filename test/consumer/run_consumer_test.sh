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
cmake -S "$here" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release
cmake --build "$work/build" -j2
(cd "$work" && "$work/build/consumer")
