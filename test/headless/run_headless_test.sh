#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The build without the viewer (-DPCL_EXT_WITH_VIEWER=OFF): configures the source tree into a
# temporary directory, builds pcd_to_mesh alone, and checks that it links no X11 and no VTK OpenGL
# rendering, reconstructs a sphere, and refuses -screenshot / -view in one line without writing.
# usage: test/headless/run_headless_test.sh SOURCE_DIR
set -euo pipefail

if [[ $# -ne 1 || ! -f $1/CMakeLists.txt ]]; then
  echo "usage: $0 SOURCE_DIR" >&2
  exit 2
fi
src=$(cd "$1" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/pcl_ext_headless.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL [headless]: $*" >&2; exit 1; }

cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DPCL_EXT_WITH_VIEWER=OFF \
  -DPCL_EXT_BUILD_TESTS=OFF -DPCL_EXT_BUILD_BENCH=OFF >"$work/configure.log" ||
  { cat "$work/configure.log"; fail "configure"; }
cmake --build "$work/build" -j2 --target pcd_to_mesh >"$work/build.log" ||
  { tail -40 "$work/build.log"; fail "build"; }
tool=$work/build/apps/pcd_to_mesh
[[ ! -e $work/build/apps/mesh_viewer ]] || fail "mesh_viewer built without the viewer"
if ldd "$tool" | grep -E 'libX11|libvtkRenderingOpenGL2|libpcl_visualization'; then
  fail "pcd_to_mesh links X11 or VTK OpenGL rendering"
fi

cd "$work"
awk -v n=2000 'BEGIN { pi = atan2(0, -1); g = pi * (3 - sqrt(5));
  for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z);
    printf "%.7f %.7f %.7f\n", r * cos(g * i), r * sin(g * i), z } }' >sphere.xyz
"$tool" sphere.xyz sphere.ply -resolution 24 -quiet || fail "reconstruction failed (exit $?)"
[[ -s sphere.ply ]] || fail "no mesh written"
for flag in "-screenshot shot.png" "-view"; do
  rc=0
  # shellcheck disable=SC2086
  "$tool" sphere.xyz out.ply -resolution 24 $flag >out.txt 2>err.txt || rc=$?
  [[ $rc -eq 1 ]] || fail "$flag: exit code $rc (expected 1)"
  [[ $(wc -l <err.txt) -eq 1 ]] && grep -q '^pcd_to_mesh: error: .*without the viewer\|no viewer' err.txt ||
    { cat err.txt >&2; fail "$flag: expected one line saying the viewer was not built"; }
  [[ ! -e out.ply && ! -e shot.png ]] || fail "$flag: a file was written"
done
echo "ok: headless pcd_to_mesh builds without X11/VTK rendering, reconstructs, refuses the viewer flags"
