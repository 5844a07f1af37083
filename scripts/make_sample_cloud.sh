#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Regenerates data/bunny_sample.pcd: 20 000 points (no normals, seed 1, binary PCD) sampled
# area-weighted from the closed Stanford bunny with the project's sample_mesh tool.
#
# usage: scripts/make_sample_cloud.sh [BUNNY.off] [SAMPLE_MESH]
#   BUNNY.off    default <repo>/../shared/data/bunny00.off (CGAL 5.5 data/meshes/bunny00.off)
#   SAMPLE_MESH  default build/apps/sample_mesh, built into build-sample/ if missing
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mesh=${1:-$root/../shared/data/bunny00.off}
tool=${2:-}

if [[ ! -f $mesh ]]; then
  echo "make_sample_cloud: error: mesh '$mesh' not found" >&2
  exit 1
fi
if [[ -z $tool ]]; then
  for candidate in "$root/build/apps/sample_mesh" "$root/build-tool/apps/sample_mesh" \
                   "$root/build-sample/apps/sample_mesh"; do
    if [[ -x $candidate ]]; then tool=$candidate; break; fi
  done
fi
if [[ -z $tool ]]; then
  cmake -S "$root" -B "$root/build-sample" -DCMAKE_BUILD_TYPE=Release \
        -DPCL_EXT_BUILD_TESTS=OFF -DPCL_EXT_BUILD_BENCH=OFF >/dev/null
  cmake --build "$root/build-sample" -j2 --target sample_mesh
  tool=$root/build-sample/apps/sample_mesh
fi

"$tool" "$mesh" "$root/data/bunny_sample.pcd" -n 20000 -seed 1 -no_normals
