#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Tests of the viewer (pcl_ext_view): pcd_to_mesh -screenshot/-view and mesh_viewer, one case per
# ctest test. Rendering needs an X server: the cases run the tools under xvfb-run (Debian packages
# xvfb and xauth, installed by .ci/run); without xvfb-run a case that renders FAILS, it is not
# skipped.
#
# usage: test/cli/view_tests.sh CASE PCD_TO_MESH MESH_VIEWER PNG_STATS
#   CASE   one of the functions case_* below (without the prefix), or "all"
# Every case runs in its own temporary directory, removed afterwards.
set -euo pipefail

if [[ $# -ne 4 ]]; then
  echo "usage: $0 CASE PCD_TO_MESH MESH_VIEWER PNG_STATS" >&2
  exit 2
fi
case_name=$1
pcd_to_mesh=$(realpath "$2")
mesh_viewer=$(realpath "$3")
png_stats=$(realpath "$4")

# fail, run_tool, write_sphere_xyz, run_cases
source "$(dirname "${BASH_SOURCE[0]}")/test_lib.sh"

# xvfb TOOL ARGS...: run_tool under a private Xvfb (24-bit screen: GLX needs TrueColor).
xvfb() {
  command -v xvfb-run >/dev/null ||
    fail "xvfb-run not found: the screenshot tests need it (apt-get install -y xvfb xauth)"
  command -v xauth >/dev/null || fail "xauth not found: xvfb-run needs it (apt-get install -y xauth)"
  run_tool xvfb-run -a -s "-screen 0 1600x1200x24" "$@"
}

# expect_png FILE W H MIN_LEFT MAX_LEFT MIN_RIGHT MAX_RIGHT MIN_DIFFER: size and coverage of the
# halves (fraction of non-background pixels) and of the pixels where the two halves differ.
expect_png() {
  local file=$1 w=$2 h=$3
  [[ -s $file ]] || fail "'$file' missing or empty"
  ! compgen -G "$file.tmp-*" >/dev/null || fail "temporary file left beside '$file'"
  local stats
  stats=$("$png_stats" "$file") || fail "png_stats failed on '$file'"
  echo "png: $file: $stats"
  awk -v w="$w" -v h="$h" -v l0="$4" -v l1="$5" -v r0="$6" -v r1="$7" -v d0="$8" '
    { for (i = 1; i < NF; i += 2) v[$i] = $(i + 1) }
    END { ok = v["width"] == w && v["height"] == h && v["left_coverage"] >= l0 && v["left_coverage"] <= l1 &&
               v["right_coverage"] >= r0 && v["right_coverage"] <= r1 && v["halves_differ"] >= d0
          exit !ok }' <<<"$stats" ||
    fail "'$file': expected ${w}x${h}, left coverage in [$4, $5], right in [$6, $7], halves differing >= $8; got: $stats"
}

# One stderr line with the prefix, exit code 1.
expect_one_line_error() {
  local prefix=$1
  shift
  [[ $rc -eq 1 ]] || { cat err.txt >&2; fail "exit code $rc (expected 1) for: $*"; }
  [[ $(wc -l <err.txt) -eq 1 ]] || { cat err.txt >&2; fail "expected one stderr line for: $*"; }
  grep -q "^$prefix: error: " err.txt || { cat err.txt >&2; fail "no error prefix for: $*"; }
  echo "ok: $* -> rc $rc: $(cat err.txt)"
}

# ---- cases ----------------------------------------------------------------------------------

case_screenshot() {
  write_sphere_xyz sphere.xyz 3000
  xvfb "$pcd_to_mesh" sphere.xyz sphere.ply -resolution 32 -screenshot shot.png -screenshot_size 800x400
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "pcd_to_mesh -screenshot: exit code $rc"; }
  [[ -s sphere.ply ]] || fail "no mesh written"
  grep -q '^screenshot: shot.png (800x400)' out.txt || { cat out.txt; fail "no screenshot line on stdout"; }
  # left: 3000 points of size 2; right: the shaded sphere (about a third of the half)
  expect_png shot.png 800 400 0.01 0.6 0.05 0.8 0.02
  # default size, distance colouring (with its colour bar), tvspline
  xvfb "$pcd_to_mesh" sphere.xyz sphere_tv.obj -method tvspline -resolution 32 -screenshot dist.png -distance_colors -quiet
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "pcd_to_mesh -method tvspline -screenshot -distance_colors: exit code $rc"; }
  [[ ! -s out.txt ]] || fail "-quiet printed something"
  expect_png dist.png 1200 600 0.01 0.6 0.05 0.8 0.02
  [[ -s sphere_tv.obj ]] || fail "no mesh written"
  cmp -s shot.png dist.png && fail "the two screenshots are identical"
  # The rendering stack is a module opened for -view / -screenshot only (apps/view_loader.cpp):
  # pcd_to_mesh itself must not load it, or every run that does not draw pays its memory.
  if ldd "$pcd_to_mesh" | grep -E 'libpcl_visualization|libvtkRenderingOpenGL2|libX11\.'; then
    fail "pcd_to_mesh links the rendering libraries itself (they belong to the viewer module)"
  fi
  echo "ok: pcd_to_mesh -screenshot"
}

case_mesh_viewer() {
  write_sphere_xyz sphere.xyz 3000
  run_tool "$pcd_to_mesh" sphere.xyz sphere.ply -resolution 32 -quiet   # no display needed
  [[ $rc -eq 0 && -s sphere.ply ]] || { cat err.txt >&2; fail "pcd_to_mesh: exit code $rc"; }
  # mesh and its input: two viewports
  xvfb "$mesh_viewer" sphere.ply sphere.xyz -screenshot both.png -screenshot_size 900x450 -distance_colors
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "mesh_viewer mesh + cloud: exit code $rc"; }
  grep -q '^screenshot: both.png (900x450), distance to the points: max ' out.txt || { cat out.txt; fail "no screenshot line"; }
  expect_png both.png 900 450 0.01 0.6 0.05 0.8 0.02
  # the mesh alone fills one viewport across the middle: both halves covered, alike
  xvfb "$mesh_viewer" sphere.ply -screenshot mesh.png -wireframe
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "mesh_viewer mesh: exit code $rc"; }
  expect_png mesh.png 1200 600 0.02 0.8 0.02 0.8 0
  # .obj mesh, and a point-only (ASCII) PLY, which is a cloud: two viewports
  run_tool "$pcd_to_mesh" sphere.xyz sphere.obj -resolution 32 -quiet
  { printf 'ply\nformat ascii 1.0\nelement vertex 3000\nproperty float x\nproperty float y\nproperty float z\nend_header\n'
    cat sphere.xyz; } >points.ply
  xvfb "$mesh_viewer" sphere.obj points.ply -screenshot obj.png
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "mesh_viewer .obj + point-only .ply: exit code $rc"; }
  expect_png obj.png 1200 600 0.01 0.6 0.05 0.8 0.02
  echo "ok: mesh_viewer -screenshot"
}

case_view_errors() {
  write_sphere_xyz sphere.xyz 500
  # no display: refused before the reconstruction, one line naming xvfb-run, nothing written
  run_tool env -u DISPLAY "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 -screenshot out.png
  expect_one_line_error pcd_to_mesh "pcd_to_mesh -screenshot without DISPLAY"
  grep -q 'xvfb-run' err.txt || fail "the error does not mention xvfb-run"
  [[ ! -e out.ply && ! -e out.png ]] || fail "files written without a display"
  run_tool env -u DISPLAY "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 -view
  expect_one_line_error pcd_to_mesh "pcd_to_mesh -view without DISPLAY"
  [[ ! -e out.ply ]] || fail "mesh written although -view was refused"
  run_tool env DISPLAY=:987654 "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 -view
  expect_one_line_error pcd_to_mesh "pcd_to_mesh -view with an unreachable DISPLAY"
  run_tool env -u DISPLAY "$mesh_viewer" sphere.xyz -screenshot out.png
  expect_one_line_error mesh_viewer "mesh_viewer -screenshot without DISPLAY"
  [[ ! -e out.png ]] || fail "png written without a display"
  # bad arguments (no display needed)
  local bad
  for bad in "-screenshot out.jpg" "-screenshot out.png -screenshot_size 800" "-screenshot out.png -screenshot_size 0x10" \
             "-screenshot out.png -screenshot_size 800x400x" "-distance_colors" "-screenshot_size 800x400" "-screenshot"; do
    # shellcheck disable=SC2086
    run_tool "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 $bad
    expect_one_line_error pcd_to_mesh "pcd_to_mesh $bad"
    [[ ! -e out.ply ]] || fail "mesh written after: $bad"
  done
  # a screenshot that cannot be written: refused before the reconstruction when the directory is
  # missing; after it (mesh kept, exit 1, one line) when the PNG cannot replace what is there
  xvfb "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 -screenshot no_such_dir/out.png
  expect_one_line_error pcd_to_mesh "pcd_to_mesh -screenshot no_such_dir/out.png"
  [[ ! -e out.ply ]] || fail "mesh written although the screenshot directory does not exist"
  mkdir -p dir.png/inside
  xvfb "$pcd_to_mesh" sphere.xyz out.ply -resolution 32 -screenshot dir.png -quiet
  # A screenshot path that is a directory is refused before the reconstruction (issue 11: an
  # output that is a directory failed only after it), like an unwritable directory.
  expect_one_line_error pcd_to_mesh "pcd_to_mesh -screenshot onto a non-empty directory"
  grep -q "is a directory" err.txt || fail "the error does not say the screenshot path is a directory"
  [[ ! -e out.ply ]] || fail "mesh written although the screenshot path is a directory"
  ! compgen -G "dir.png.tmp-*" >/dev/null || fail "temporary screenshot left"
  # mesh_viewer: bad files and arguments
  : >empty.ply
  printf 'not a mesh\n' >garbage.ply
  printf 'not a mesh\n' >garbage.stl
  printf '1 2\n' >bad.xyz
  cp sphere.xyz sphere.las
  for bad in missing.ply empty.ply garbage.ply garbage.stl bad.xyz sphere.las; do
    xvfb "$mesh_viewer" "$bad" -screenshot out.png
    expect_one_line_error mesh_viewer "mesh_viewer $bad"
    [[ ! -e out.png ]] || fail "png written for $bad"
  done
  run_tool "$mesh_viewer"
  expect_one_line_error mesh_viewer "mesh_viewer without files"
  run_tool "$mesh_viewer" sphere.xyz -screenshot out.png -bogus
  expect_one_line_error mesh_viewer "mesh_viewer -bogus"
  xvfb "$mesh_viewer" sphere.xyz -screenshot out.png -distance_colors
  expect_one_line_error mesh_viewer "mesh_viewer cloud only -distance_colors"
  run_tool "$mesh_viewer" -h
  [[ $rc -eq 0 ]] && grep -q '^Usage:' out.txt && grep -q 'd distance colouring' out.txt || fail "mesh_viewer -h"
  run_tool "$pcd_to_mesh" -h
  grep -q -- '-screenshot FILE.png' out.txt || fail "pcd_to_mesh -h does not list -screenshot"
  echo "ok: errors"
}

# window_stays_open HOLD TOOL ARGS...: TOOL under xvfb-run in its own session, in the background;
# waits (up to 180 s, the reconstruction comes first) for the key help it prints just before the
# window opens, checks it is still running HOLD seconds later, then kills the session.
window_stays_open() {
  local hold=$1 tool=$2
  shift
  command -v xvfb-run >/dev/null || fail "xvfb-run not found (apt-get install -y xvfb xauth)"
  setsid xvfb-run -a -s "-screen 0 1600x1200x24" "$@" >out.txt 2>err.txt &
  local pid=$! waited=0
  until grep -q 'm mesh wireframe on/off, d distance colouring on/off' out.txt 2>/dev/null; do
    if ! kill -0 "$pid" 2>/dev/null; then
      cat out.txt err.txt >&2
      fail "$(basename "$tool") ended before opening its window"
    fi
    sleep 0.5
    waited=$((waited + 1))
    if ((waited > 360)); then
      kill -KILL -- "-$pid" 2>/dev/null || true
      fail "$(basename "$tool"): no window after 180 s"
    fi
  done
  sleep "$hold"
  if ! kill -0 "$pid" 2>/dev/null; then
    cat err.txt >&2
    fail "$(basename "$tool"): the window closed by itself"
  fi
  kill -KILL -- "-$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
}

case_screenshot_repeat() {
  # Each run gets a fresh Xvfb (xvfb-run without -noreset), the setting in which the display probe
  # once made VTK connect during the server's reset and abort (exit 134) about one run in four.
  write_sphere_xyz sphere.xyz 1000
  run_tool "$pcd_to_mesh" sphere.xyz sphere.ply -resolution 24 -quiet
  [[ $rc -eq 0 && -s sphere.ply ]] || { cat err.txt >&2; fail "pcd_to_mesh: exit code $rc"; }
  local i
  for i in $(seq 20); do
    rm -f shot.png
    xvfb "$mesh_viewer" sphere.ply -screenshot shot.png -screenshot_size 320x160
    [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "mesh_viewer -screenshot, run $i of 20: exit code $rc"; }
    expect_png shot.png 320 160 0.02 0.8 0.02 0.8 0 >/dev/null
  done
  echo "ok: 20 screenshots, each under its own Xvfb"
}

case_interactive() {
  # The window opens and stays up (there is no one to press q); the mesh is written before it
  # opens. Timed by what the tools print, not by a fixed delay (the machine may be loaded).
  write_sphere_xyz sphere.xyz 2000
  window_stays_open 3 "$pcd_to_mesh" sphere.xyz sphere.ply -resolution 32 -view -distance_colors
  [[ -s sphere.ply ]] || fail "no mesh written before the window"
  window_stays_open 3 "$mesh_viewer" sphere.ply sphere.xyz
  echo "ok: windows stay open"
}

# ---- driver ---------------------------------------------------------------------------------

run_cases pcl_ext_view
