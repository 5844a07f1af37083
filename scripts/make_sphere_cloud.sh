#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# A sphere as a point cloud: N points on a Fibonacci spiral with their outward normals,
# 'x y z nx ny nz' per line (the second input of the README's Boolean examples).
# usage: scripts/make_sphere_cloud.sh OUTPUT.xyz N CX CY CZ R
set -euo pipefail
if [[ $# -ne 6 ]]; then
  echo "usage: $0 OUTPUT.xyz N CX CY CZ R" >&2
  exit 2
fi
awk -v n="$2" -v cx="$3" -v cy="$4" -v cz="$5" -v R="$6" 'BEGIN {
  if (n < 1 || R <= 0) { print "N must be >= 1 and R > 0" > "/dev/stderr"; exit 2 }
  pi = atan2(0, -1); g = pi * (3 - sqrt(5));
  for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z); x = r * cos(g * i); y = r * sin(g * i);
    printf "%.7f %.7f %.7f %.7f %.7f %.7f\n", cx + R * x, cy + R * y, cz + R * z, x, y, z } }' >"$1"
