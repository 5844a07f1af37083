#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Command-line tests of pcd_to_mesh and sample_mesh, one case per ctest test.
#
# usage: test/cli/cli_tests.sh CASE PCD_TO_MESH SAMPLE_MESH DATA_DIR
#   CASE         one of the functions case_* below (without the prefix), or "all"
#   DATA_DIR     the repository's data/ (holds bunny_sample.pcd); nothing outside the repository
#                is used, the other inputs are written by the tests themselves
# Every case runs in its own temporary directory, removed afterwards.
set -euo pipefail

if [[ $# -ne 4 ]]; then
  echo "usage: $0 CASE PCD_TO_MESH SAMPLE_MESH DATA_DIR" >&2
  exit 2
fi
case_name=$1
pcd_to_mesh=$(realpath "$2")
sample_mesh=$(realpath "$3")
data_dir=$(realpath "$4")

# fail, run_tool, write_sphere_xyz, run_cases
source "$(dirname "${BASH_SOURCE[0]}")/test_lib.sh"

# The same sphere with its exact outward normals (x y z nx ny nz per line).
write_sphere_normals_xyz() {
  awk -v n="$2" 'BEGIN { pi = atan2(0, -1); g = pi * (3 - sqrt(5));
    for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z); x = r * cos(g * i); y = r * sin(g * i);
      printf "%.7f %.7f %.7f %.7f %.7f %.7f\n", x, y, z, x, y, z } }' >"$1"
}

# Octahedron as an OFF mesh (outward faces).
write_octahedron_off() {
  cat >"$1" <<'END_OFF'
OFF
# octahedron
6 8 0
1 0 0
-1 0 0
0 1 0
0 -1 0
0 0 1
0 0 -1
3 0 2 4
3 2 1 4
3 1 3 4
3 3 0 4
3 2 0 5
3 1 2 5
3 3 1 5
3 0 3 5
END_OFF
}

# A failed run: exit code != 0, exactly one stderr line with the prefix, no output, no temp file.
expect_error() {
  local output=$1
  shift
  run_tool "$pcd_to_mesh" "$@"
  [[ $rc -ne 0 ]] || fail "exit code 0 for: $*"
  [[ $(wc -l <err.txt) -eq 1 ]] || { cat err.txt >&2; fail "expected one stderr line for: $*"; }
  grep -q '^pcd_to_mesh: error: ' err.txt || { cat err.txt >&2; fail "no error prefix for: $*"; }
  [[ ! -e $output ]] || fail "output '$output' exists after: $*"
  ! compgen -G "$output.tmp-*" >/dev/null || fail "temporary file left after: $*"
  echo "ok: $* -> rc $rc: $(cat err.txt)"
}

# A binary or ASCII PLY with at least one vertex and one face.
expect_nonempty_ply() {
  [[ -s $1 ]] || fail "'$1' missing or empty"
  [[ $(head -n 1 "$1" | tr -d '\r') == ply ]] || fail "'$1' is not a PLY file"
  local header vertices faces
  header=$(sed -n '1,/^end_header/p' "$1" | tr -d '\r')
  vertices=$(awk '$1 == "element" && $2 == "vertex" { print $3 }' <<<"$header")
  faces=$(awk '$1 == "element" && $2 == "face" { print $3 }' <<<"$header")
  [[ ${vertices:-0} -gt 0 && ${faces:-0} -gt 0 ]] || fail "'$1' has $vertices vertices, $faces faces"
  echo "ok: $1: $vertices vertices, $faces faces"
}

# An OBJ mesh (as PCL writes it) is closed, consistently oriented, outward and of sphere topology:
# every edge in exactly two faces, once in each direction, V - E + F = 2, signed volume > 0.
# With a second argument R it also checks that the vertices lie within R of the unit sphere.
expect_closed_obj() {
  [[ -s $1 ]] || fail "'$1' missing or empty"
  local report
  report=$(awk -v tol="${2:-0}" '
    $1 == "v" { ++V; x[V] = $2; y[V] = $3; z[V] = $4
                r = sqrt($2 * $2 + $3 * $3 + $4 * $4) - 1; if (r < 0) r = -r; if (r > maxr) maxr = r }
    $1 == "f" { if (NF != 4) nontri++
                for (i = 2; i <= 4; ++i) { split($i, a, "/"); w[i - 1] = a[1] + 0 }
                for (i = 1; i <= 3; ++i) { p = w[i]; q = w[i % 3 + 1]; d[p "," q]++
                                           u[(p < q) ? p "," q : q "," p]++ }
                vol += x[w[1]] * (y[w[2]] * z[w[3]] - z[w[2]] * y[w[3]]) - y[w[1]] * (x[w[2]] * z[w[3]] - z[w[2]] * x[w[3]]) \
                     + z[w[1]] * (x[w[2]] * y[w[3]] - y[w[2]] * x[w[3]]); ++F }
    END { for (e in u) { ++E; if (u[e] != 2) open++ } for (e in d) if (d[e] != 1) inconsistent++
          printf "V %d F %d euler %d open_edges %d inconsistent %d non_triangles %d volume %.4f max_radius_error %.5f\n",
                 V, F, V - E + F, open, inconsistent, nontri, vol / 6, maxr
          exit !(F > 0 && V - E + F == 2 && open == 0 && inconsistent == 0 && nontri == 0 && vol > 0 && (tol == 0 || maxr <= tol)) }' "$1") ||
    fail "'$1' is not a closed outward sphere-like mesh: $report"
  echo "ok: $1: $report"
}

expect_success() {
  local output=$1
  shift
  run_tool "$pcd_to_mesh" "$@"
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "exit code $rc for: $*"; }
  ! compgen -G "$output.tmp-*" >/dev/null || fail "temporary file left after: $*"
}

# ---- cases ----------------------------------------------------------------------------------

case_help() {
  run_tool "$pcd_to_mesh" -h
  [[ $rc -eq 0 ]] || fail "-h exit code $rc"
  grep -q '^Usage:' out.txt || fail "-h prints no usage"
  # The usage names the program by its file name: a long install path must not widen the help.
  grep -q '^Usage: pcd_to_mesh ' out.txt || fail "-h usage does not name the program 'pcd_to_mesh'"
  grep -q -- '-resolution' out.txt || fail "-h does not list -resolution"
  grep -q -- '-method M .*tvspline' out.txt || fail "-h does not offer -method tvspline"
  grep -q -- '-orient_normals' out.txt || fail "-h does not list -orient_normals"
  # The help is printed from the parser's table: one section per group, each flag listed once,
  # within 100 columns.
  for heading in 'Options of both methods:' 'Options of -method levelset' 'Options of -method tvspline'; do
    grep -q -- "^$heading" out.txt || fail "-h has no section '$heading'"
  done
  local repeated
  repeated=$(grep -oE '^  -[a-z_]+' out.txt | sort | uniq -d)
  [[ -z $repeated ]] || fail "-h lists flags twice: $repeated"
  ! awk 'length($0) > 100 { found = 1 } END { exit !found }' out.txt || fail "-h has lines over 100 columns"
  [[ ! -e bunny_mesh.ply ]] || fail "-h ran the demo"
  echo "ok: -h"
}

case_automatic_resolution() {
  # The default resolution is the samples' (issue 21), printed with its reasons and the memory
  # estimate; -max_resolution bounds it; above -max_memory the run is refused before the work.
  expect_success auto.ply "$data_dir/bunny_sample.pcd" auto.ply
  grep -Eq '^resolution: [0-9]+ \(automatic, limited by (spacing|feature|density cap)\): samples' out.txt ||
    { cat out.txt >&2; fail "no automatic resolution line"; }
  grep -q '^memory: .* estimated for the run' out.txt || fail "no memory estimate line"
  expect_success low.ply "$data_dir/bunny_sample.pcd" low.ply -max_resolution 64
  grep -q '^resolution: 64 (automatic, limited by max_resolution)' out.txt || { cat out.txt >&2; fail "-max_resolution 64 not kept"; }
  expect_success tv.ply "$data_dir/bunny_sample.pcd" tv.ply -method tvspline -max_resolution 32
  grep -q '^resolution: 32 (automatic, limited by max_resolution)' out.txt || { cat out.txt >&2; fail "tvspline -max_resolution 32 not kept"; }
  expect_error none.ply "$data_dir/bunny_sample.pcd" none.ply -max_memory 5 -quiet
  grep -q 'more than the 5 MB allowed (max_memory)' err.txt || fail "the refusal does not give the estimate and the limit"
  expect_error none.ply "$data_dir/bunny_sample.pcd" none.ply -max_memory 0 -quiet
  echo "ok: automatic resolution"
}

case_bad_flag() {
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -bogus
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -resolution 64 -resolution 64
}

case_bad_value() {
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -resolution 12x
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -epsilon 0.1x
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -max_steps 40
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -resolution
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -resolution 4   # out of range
  expect_error out.ply "$data_dir/bunny_sample.pcd" out.ply -method nosuch
}

case_empty_input() {
  : >empty.pcd
  : >empty.xyz
  printf '# comments only\n\n' >blank.xyz
  printf 'not a pcd file\n' >garbage.pcd
  expect_error out.ply empty.pcd out.ply
  expect_error out.ply empty.xyz out.ply
  expect_error out.ply blank.xyz out.ply
  expect_error out.ply garbage.pcd out.ply
}

case_missing_input() {
  expect_error out.ply does_not_exist.pcd out.ply
  expect_error out.ply "$data_dir/bunny_sample.pcd"     # only one file
}

case_unknown_extension() {
  expect_error out.xyz "$data_dir/bunny_sample.pcd" out.xyz
  expect_error out "$data_dir/bunny_sample.pcd" out
  cp "$data_dir/bunny_sample.pcd" cloud.las
  expect_error out.ply cloud.las out.ply
}

case_output_faults() {
  write_sphere_xyz sphere.xyz 3000
  # A file system that refuses the write part-way (a file-size limit here; a full disk fails the
  # same writes with ENOSPC): issue 11 saw .ply/.obj/.vtk cut at the limit and exit 0.
  local ext
  for ext in ply obj vtk stl; do
    ( ulimit -f 16; trap '' XFSZ; exec "$pcd_to_mesh" sphere.xyz "limited.$ext" -resolution 64 -quiet ) >out.txt 2>err.txt &&
      rc=0 || rc=$?
    [[ $rc -eq 1 ]] || { cat err.txt >&2; fail ".$ext over the file-size limit: exit code $rc"; }
    [[ $(wc -l <err.txt) -eq 1 ]] || { cat err.txt >&2; fail ".$ext over the file-size limit: not one stderr line"; }
    [[ ! -e limited.$ext ]] || fail "partial limited.$ext left"
    ! compgen -G "limited.$ext.tmp-*" >/dev/null || fail "temporary file left for .$ext"
    echo "ok: .$ext over the file-size limit -> rc $rc: $(cat err.txt)"
  done
  # An output that is a directory is refused before the reconstruction, with the reason.
  mkdir out_dir.ply
  expect_error out_dir.ply/none sphere.xyz out_dir.ply -resolution 32
  grep -q 'is a directory' err.txt || fail "no reason for a directory as output: $(cat err.txt)"
  ! grep -q '^levels:' out.txt || fail "the reconstruction ran before the directory was refused"
  # A 250-character output name: OUTPUT.tmp-<pid> would pass the 255 limit of the file system.
  local long
  long=$(printf 'n%.0s' {1..246}).ply
  expect_success "$long" sphere.xyz "$long" -resolution 32 -quiet
  expect_nonempty_ply "$long"
  ! compgen -G ".pcl_ext-*" >/dev/null || fail "temporary file left for a long name"
  echo "ok: 250-character output name"
}

case_valid_sphere() {
  write_sphere_xyz sphere.xyz 3000
  expect_success sphere.ply sphere.xyz sphere.ply -resolution 32
  expect_nonempty_ply sphere.ply
  grep -q 'pcl::PointXYZ' out.txt || fail "xyz without normals not loaded as pcl::PointXYZ"
  grep -q 'eroded lips restored' out.txt || fail "the lip restoration setting not printed"
}

case_valid_bunny() {
  expect_success bunny.ply "$data_dir/bunny_sample.pcd" bunny.ply -resolution 32 -quiet
  expect_nonempty_ply bunny.ply
  [[ ! -s out.txt && ! -s err.txt ]] || fail "-quiet printed something"
}

case_output_formats() {
  write_sphere_xyz sphere.xyz 3000
  local ext
  for ext in obj vtk stl; do
    expect_success "sphere.$ext" sphere.xyz "sphere.$ext" -resolution 32 -quiet
    [[ -s sphere.$ext ]] || fail "sphere.$ext missing or empty"
    echo "ok: sphere.$ext ($(wc -c <"sphere.$ext") bytes)"
  done
}

case_normals_input() {
  # sample_mesh output with normals (PCD, PLY, xyz) is read as pcl::PointNormal.
  write_octahedron_off octa.off
  local ext
  for ext in pcd ply xyz; do
    run_tool "$sample_mesh" octa.off "octa.$ext" -n 3000 -seed 3
    [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "sample_mesh -> .$ext: exit code $rc"; }
    expect_success octa_mesh.ply "octa.$ext" octa_mesh.ply -resolution 32
    grep -q 'pcl::PointNormal' out.txt || fail ".$ext with normals not loaded as pcl::PointNormal"
    expect_nonempty_ply octa_mesh.ply
    rm -f octa_mesh.ply
  done
}

case_far_from_origin() {
  # A sphere at (6e5, 5e6, 300) m (a LiDAR tile's coordinates): read in double, shifted before the
  # reconstruction, written back as double PLY; every vertex within 1 % of the radius of the sphere
  # (float coordinates there would step by 0.06 m and 0.5 m).
  write_sphere_xyz unit.xyz 3000
  awk '{ printf "%.6f %.6f %.6f\n", $1 + 600000.123, $2 + 5000000.456, $3 + 300 }' unit.xyz >tile.xyz
  expect_success tile.ply tile.xyz tile.ply -resolution 48
  grep -q 'far from the origin: shifted by' out.txt || fail "no shift reported"
  grep -aq 'property double x' tile.ply || fail "tile.ply has no double coordinates"
  # The vertex records as the header describes them (x y z double first, then normals and the
  # confidence): every vertex within 1 % of the unit sphere around the offset.
  python3 - tile.ply <<'END_PY' || fail "vertices not on the sphere in world coordinates"
import struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
sizes = {"char": 1, "uchar": 1, "short": 2, "ushort": 2, "int": 4, "uint": 4, "float": 4, "double": 8}
props, n = [], 0
for line in data[:end].decode().splitlines():
    w = line.split()
    if w[:2] == ["element", "vertex"]:
        n, in_vertex = int(w[2]), True
    elif w[:1] == ["element"]:
        in_vertex = False
    elif w[:1] == ["property"] and in_vertex:
        props.append((w[1], w[2]))
assert [p[1] for p in props[:3]] == ["x", "y", "z"] and all(p[0] == "double" for p in props[:3]), props
step = sum(sizes[t] for t, _ in props)
bad = 0
for i in range(n):
    x, y, z = struct.unpack_from("<ddd", data, end + i * step)
    r = ((x - 600000.123) ** 2 + (y - 5000000.456) ** 2 + (z - 300) ** 2) ** 0.5
    bad += not (0.99 < r < 1.01)
if n < 100 or bad:
    sys.exit("%d vertices, %d off the sphere" % (n, bad))
END_PY
}

case_boolean() {
  # Two unit spheres with centres 1 apart (union 7.0686, lens 1.3090, difference 2.8798), then
  # disjoint and nested inputs, and the argument errors.
  write_sphere_xyz unit.xyz 3000
  awk '{ printf "%.7f %.7f %.7f\n", $1 - 0.5, $2, $3 }' unit.xyz >a.xyz
  awk '{ printf "%.7f %.7f %.7f\n", $1 + 0.5, $2, $3 }' unit.xyz >b.xyz
  awk '{ printf "%.7f %.7f %.7f\n", $1 + 3, $2, $3 }' unit.xyz >far.xyz
  awk '{ printf "%.7f %.7f %.7f\n", 0.5 * $1 - 0.5, 0.5 * $2, 0.5 * $3 }' unit.xyz >small.xyz
  local op volume
  for op in union:7.0686 intersection:1.3090 difference:2.8798; do
    expect_success "${op%%:*}.obj" a.xyz b.xyz "${op%%:*}.obj" "-${op%%:*}" -resolution 48
    grep -q "^boolean:    ${op%%:*} of a.xyz and b.xyz" out.txt || fail "no boolean line for ${op%%:*}"
    expect_closed_obj "${op%%:*}.obj"
    volume=$(grep -o 'volume [0-9.]*' <<<"$(expect_closed_obj "${op%%:*}.obj")" | awk '{ print $2 }')
    awk -v v="$volume" -v e="${op##*:}" 'BEGIN { exit !(v > 0.97 * e && v < 1.03 * e) }' ||
      fail "${op%%:*}: volume $volume, expected ${op##*:} within 3 % at resolution 48"
  done
  # Disjoint: the union has two components, the intersection is empty (an error, no file).
  expect_success two.ply a.xyz far.xyz two.ply -union -resolution 48
  grep -q "2 component(s)" out.txt || fail "the disjoint union is not two components"
  expect_nonempty_ply two.ply
  expect_error none.ply a.xyz far.xyz none.ply -intersection -resolution 48 -quiet
  grep -q "intersection of the two surfaces is empty" err.txt || fail "empty intersection not named"
  expect_error none.ply small.xyz a.xyz none.ply -difference -resolution 48 -quiet
  grep -q "first surface lies inside the second" err.txt || fail "empty difference not named"
  # Which input failed is named.
  : >empty.xyz
  expect_error none.ply a.xyz empty.xyz none.ply -union -resolution 48 -quiet
  grep -q "B 'empty.xyz'" err.txt || fail "the failing input is not named"
  # Arguments.
  expect_error none.ply a.xyz b.xyz none.ply -resolution 48
  expect_error none.ply a.xyz none.ply -union
  expect_error none.ply a.xyz b.xyz none.ply -union -difference
  cp b.xyz b.copy
  run_tool "$pcd_to_mesh" a.xyz b.xyz b.xyz -union
  [[ $rc -ne 0 ]] && cmp -s b.xyz b.copy || fail "B given as the output: rc $rc, or B changed"
  # With tvspline (normals estimated for each input).
  expect_success tv.obj a.xyz b.xyz tv.obj -intersection -method tvspline -resolution 32
  expect_closed_obj tv.obj
}

case_colours() {
  # An ASCII PLY sphere with uchar red green blue (red above z = 0, blue below) and a float
  # intensity (= z): the mesh gets both, and its confidence, in PLY and VTK; OBJ keeps the shape.
  write_sphere_xyz unit.xyz 3000
  { printf 'ply\nformat ascii 1.0\nelement vertex 3000\nproperty float x\nproperty float y\nproperty float z\n'
    printf 'property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float intensity\nend_header\n'
    awk '{ if ($3 > 0) c = "220 30 30"; else c = "30 60 220"; print $1, $2, $3, c, $3 }' unit.xyz; } >rgb.ply
  expect_success mesh.ply rgb.ply mesh.ply -resolution 48
  local header
  header=$(sed -n '1,/^end_header/p' mesh.ply | tr -d '\r')
  for p in "uchar red" "uchar green" "uchar blue" "float intensity" "float sample_distance" "float sample_density"; do
    grep -q "^property $p\$" <<<"$header" || fail "mesh.ply has no '$p' property"
  done
  ! grep -q 'fields ignored: .*red' out.txt || fail "the colours were reported as ignored"
  expect_success mesh.vtk rgb.ply mesh.vtk -resolution 48
  grep -q '^COLOR_SCALARS RGB 3' mesh.vtk || fail "mesh.vtk has no colours"
  grep -q '^SCALARS sample_distance float 1' mesh.vtk || fail "mesh.vtk has no sample_distance"
  grep -q '^SCALARS intensity float 1' mesh.vtk || fail "mesh.vtk has no intensity"
  # Every vertex above z = 0.1 red, below -0.1 blue (VTK colours are ASCII floats in [0, 1]).
  awk '/^POINTS/ { n = $2; mode = "p"; i = 0; next } /^POLYGONS/ { mode = ""; next }
       /^COLOR_SCALARS/ { mode = "c"; i = 0; next } /^(SCALARS|NORMALS|LOOKUP_TABLE)/ { mode = ""; next }
       mode == "p" { z[i++] = $3 } mode == "c" { if (z[i] > 0.1 && !($1 > $3)) bad++; if (z[i] < -0.1 && !($3 > $1)) bad++; i++; seen++ }
       END { if (seen != n || bad > 0) { print seen " colours of " n ", " bad " on the wrong side" > "/dev/stderr"; exit 1 } }' mesh.vtk ||
    fail "vertex colours do not follow the input's"
  expect_success mesh.obj rgb.ply mesh.obj -resolution 48
  expect_closed_obj mesh.obj
  # A Boolean keeps the colours when both inputs have them, and says so when only one has.
  awk 'NR <= 11 || NF != 7 { print; next } { $1 += 1; print }' rgb.ply >rgb_b.ply
  expect_success union.ply rgb.ply rgb_b.ply union.ply -union -resolution 48
  sed -n '1,/^end_header/p' union.ply | grep -q '^property uchar red' || fail "the union of coloured clouds has no colours"
  ! grep -q 'only one input has' err.txt || fail "a warning for two coloured inputs"
  awk '{ $1 += 1; print }' unit.xyz >plain_b.xyz
  expect_success mixed.ply rgb.ply plain_b.xyz mixed.ply -union -resolution 48
  grep -q 'only one input has colours' err.txt || fail "no warning when one input has no colours"
  ! sed -n '1,/^end_header/p' mixed.ply | grep -q '^property uchar red' || fail "colours taken across to the uncoloured part"
  sed -n '1,/^end_header/p' mixed.ply | grep -q '^property float sample_distance' || fail "the union has no confidence"
}

case_trim() {
  # A unit sphere sampled below z = 0.7 only (with its normals): reconstructed closed, then
  # opened where the data ends.
  write_sphere_normals_xyz unit.xyz 4000
  awk '$3 < 0.7' unit.xyz >open.xyz
  expect_success closed.obj open.xyz closed.obj -resolution 64
  expect_closed_obj closed.obj
  # Cut 0.1 beyond the last samples (rim at polar angle acos 0.7 = 0.795, cut at 0.695: z 0.768).
  expect_success open.obj open.xyz open.obj -resolution 64 -max_hole_size 1% -trim 0.1
  grep -q '^trim: .*1 opened, 1 boundary loop(s)' out.txt || { cat out.txt; fail "the opening at z = 0.7 was not cut"; }
  # Every edge in at most two faces, one boundary loop's edges once; no vertex above the data's rim.
  awk '$1 == "v" { z[++V] = $4; if ($4 > 0.78) high++ }
       $1 == "f" { for (i = 2; i <= 4; ++i) { split($i, a, "/"); w[i - 1] = a[1] + 0 }
                   for (i = 1; i <= 3; ++i) { p = w[i]; q = w[i % 3 + 1]; u[(p < q) ? p "," q : q "," p]++ } }
       END { for (e in u) { if (u[e] == 1) open++; if (u[e] > 2) bad++ }
             if (open == 0 || bad > 0 || high > 0) { print open " open edges, " bad " non-manifold, " high " above the rim" > "/dev/stderr"; exit 1 } }' open.obj ||
    fail "open.obj is not a clean open surface"
  # The lower half only (an open scan: the closing start loses it, the winding number of the
  # normals holds it, with a warning): cut 0.1 beyond the rim at z = 0, one boundary loop.
  write_sphere_normals_xyz dense.xyz 8000
  awk '$3 < 0' dense.xyz >half.xyz
  expect_success half.obj half.xyz half.obj -resolution 64 -trim 0.1
  grep -q 'warning: .*an open scan' err.txt || fail "no warning that the scan may be open"
  grep -q '^trim: .*1 opened, 1 boundary loop(s)' out.txt || { cat out.txt; fail "the open half sphere was not cut once"; }
  awk '$1 == "v" && $4 > 0.11 { high++ } END { exit high > 0 }' half.obj || fail "half.obj reaches above its cut"
  # Without normals: TVSpline orients PCA normals without a field (the coarse level set of the
  # orientation loses the open scan), with a warning, and the result is cut once too.
  cut -d' ' -f1-3 half.xyz >half_points.xyz
  expect_success half_tv.obj half_points.xyz half_tv.obj -method tvspline -resolution 48 -trim 0.1
  grep -q 'warning: normal orientation without a field' err.txt || fail "no warning that the normals were oriented without a field"
  grep -q '^trim: .*1 opened, 1 boundary loop(s)' out.txt || { cat out.txt; fail "the open half sphere (tvspline) was not cut once"; }
  awk '$1 == "v" && $4 > 0.11 { high++ } END { exit high > 0 }' half_tv.obj || fail "half_tv.obj reaches above its cut"
  expect_success kept.ply open.xyz kept.ply -resolution 64 -max_hole_size 200%
  grep -q '^trim: .*0 opened, 0 boundary loop(s)' out.txt || fail "a hole under the limit was opened"
  expect_success cut.ply open.xyz cut.ply -resolution 64 -trim 2%
  grep -q '^trim:       distance 0.0[0-9]*: .*1 opened' out.txt || { cat out.txt; fail "-trim 2% did not open the hole"; }
  expect_success default.ply open.xyz default.ply -resolution 64 -max_hole_size 1%
  grep -q '^trim:       distance 0.[0-9]* (default).*1 opened, 1 boundary loop(s)' out.txt || fail "the default distance did not open the hole"
  expect_error none.ply open.xyz none.ply -trim 0
  expect_error none.ply open.xyz none.ply -trim -1
  expect_error none.ply open.xyz none.ply -trim 5x%
  expect_error none.ply open.xyz none.ply -max_hole_size 0
}

case_height_field() {
  # A synthetic airborne tile (scripts/make_lidar_tile.py: 60 x 60 m of rolling ground, two
  # buildings, RGB, 3 cm noise, double coordinates at (601234.5, 5432109.75, 120)). Without
  # -height_field the open sheet collapses and that is an error; with it the terrain comes out
  # open along the tile's border, coloured, in world coordinates: the ground vertices within 5 cm
  # (median) of the analytic ground, and y not rounded to float32's 0.5 m steps at 5.4e6 m. The
  # confidence is measured to the scan, not to the skirt added for the reconstruction: the
  # surface the trim leaves beyond the tile's edge is farther from the samples than the ground
  # inside (median sample_distance over 2x; measured with the skirt it was 1.2x).
  python3 "$data_dir/../scripts/make_lidar_tile.py" tile.ply --points 20000
  expect_error none.ply tile.ply none.ply -resolution 128 -quiet
  grep -Eq "the surface (collapsed|vanished)" err.txt || fail "the collapse is not named"
  expect_success terrain.ply tile.ply terrain.ply -resolution 128 -height_field -max_hole_size 5%
  grep -q '^height field: ' out.txt || fail "no height field line"
  grep -q '^trim: .*boundary loop' out.txt || fail "no trim line"
  python3 - terrain.ply <<'END_PY' || fail "the terrain is not where the scan was"
import math, struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
fmt = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I", "float": "f", "double": "d"}
props, n, element = [], 0, None
for line in data[:end].decode().splitlines():
    w = line.split()
    if w[:1] == ["element"]:
        element = w[1]
        n = int(w[2]) if element == "vertex" else n
    elif w[:1] == ["property"] and element == "vertex":
        props.append((w[1], w[2]))
names = [p[1] for p in props]
assert names[:3] == ["x", "y", "z"] and props[0][0] == "double", props
for needed in ("red", "green", "blue", "sample_distance"):
    assert needed in names, needed
rec = "<" + "".join(fmt[t] for t, _ in props)
step = struct.calcsize(rec)
ox, oy, oz = 601234.5, 5432109.75, 120.0
errors, fractions, green = [], [], 0
edge_distance, inner_distance = [], []
for i in range(n):
    v = dict(zip(names, struct.unpack_from(rec, data, end + i * step)))
    x, y, z = v["x"] - ox, v["y"] - oy, v["z"] - oz
    assert -2 < x < 62 and -2 < y < 62 and -4 < z < 10, (x, y, z)
    fractions.append(v["y"] % 0.5)
    if min(x, 60 - x, y, 60 - y) < 0.5:
        edge_distance.append(v["sample_distance"])
    # Ground away from the buildings, the road and the border.
    if 4 < x < 56 and 4 < y < 56 and abs(x - 30) > 4 and not (4 < x < 26 and 6 < y < 24) and not (32 < x < 48 and 30 < y < 46):
        errors.append(abs(z - 0.6 * math.sin(x / 9.0) * math.cos(y / 11.0)))
        green += v["green"] > v["red"] and v["green"] > v["blue"]
        inner_distance.append(v["sample_distance"])
median_of = lambda a: sorted(a)[len(a) // 2]
median = median_of(errors)
edge_ratio = median_of(edge_distance) / median_of(inner_distance)
spread = sum(1 for f in fractions if 0.1 < f < 0.4) / len(fractions)
print("vertices %d, ground %d: median |dz| %.4f m, green %.3f, y mod 0.5 in (0.1, 0.4): %.3f, "
      "sample_distance edge / inside %.2f" % (n, len(errors), median, green / len(errors), spread, edge_ratio))
assert len(errors) > 1000 and median < 0.05 and green > 0.99 * len(errors) and spread > 0.4
assert len(edge_distance) > 100 and edge_ratio > 2.0, edge_ratio
END_PY
  expect_error none.ply a.ply b.ply none.ply -union -height_field
}

case_sample_mesh() {
  write_octahedron_off octa.off
  run_tool "$sample_mesh" octa.off a.pcd -n 2000 -seed 7 -noise 0.01 -normal_noise 5 -holes 2
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "sample_mesh exit code $rc"; }
  run_tool "$sample_mesh" octa.off b.pcd -n 2000 -seed 7 -noise 0.01 -normal_noise 5 -holes 2
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "sample_mesh exit code $rc"; }
  cmp -s a.pcd b.pcd || fail "same arguments gave different bytes"
  run_tool "$sample_mesh" octa.off c.pcd -n 2000 -seed 8 -noise 0.01 -normal_noise 5 -holes 2
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "sample_mesh exit code $rc"; }
  ! cmp -s a.pcd c.pcd || fail "different seeds gave the same bytes"
  run_tool "$sample_mesh" octa.off p.xyz -n 500 -no_normals
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "sample_mesh exit code $rc"; }
  [[ $(wc -l <p.xyz) -eq 500 && $(awk 'NF != 3' p.xyz | wc -l) -eq 0 ]] || fail "-no_normals xyz is not 500 lines of x y z"
  # every point lies on the octahedron |x| + |y| + |z| = 1
  awk '{ s = ($1 < 0 ? -$1 : $1) + ($2 < 0 ? -$2 : $2) + ($3 < 0 ? -$3 : $3);
         if (s < 0.9999 || s > 1.0001) bad++ } END { exit bad > 0 }' p.xyz || fail "points off the mesh"
  run_tool "$sample_mesh" octa.off o.xyz -n 1000 -outliers 0.05 -no_normals
  [[ $rc -eq 0 && $(wc -l <o.xyz) -eq 1050 ]] || fail "-outliers 0.05 did not add 50 points"
  run_tool "$sample_mesh" octa.off z.pcd -n 10x
  [[ $rc -ne 0 && ! -e z.pcd ]] || fail "sample_mesh accepted -n 10x"
  run_tool "$sample_mesh" missing.off z.pcd -n 10
  [[ $rc -ne 0 && ! -e z.pcd ]] || fail "sample_mesh accepted a missing mesh"
  echo "ok: sample_mesh deterministic, on the surface, strict"
}

case_normals_faults() {
  # Normals that lie (issue 11): all reversed, and of random signs. Written from the exact sphere.
  write_sphere_normals_xyz sphere.xyz 3000
  awk '{ printf "%s %s %s %.7f %.7f %.7f\n", $1, $2, $3, -$4, -$5, -$6 }' sphere.xyz >inward.xyz
  awk '{ s = (NR * 7919 % 13 < 6) ? -1 : 1; printf "%s %s %s %.7f %.7f %.7f\n", $1, $2, $3, s * $4, s * $5, s * $6 }' \
    sphere.xyz >random.xyz
  # TVSpline, reversed: the outward surface, and a warning line.
  expect_success inward.obj inward.xyz inward.obj -method tvspline -resolution 32
  grep -q '^pcd_to_mesh: warning: the normals point inward' err.txt || { cat err.txt; fail "no warning for inward normals"; }
  expect_closed_obj inward.obj 0.02
  # TVSpline, random signs: refused in one line that says why and what to do.
  expect_error random.obj random.xyz random.obj -method tvspline -resolution 32
  grep -q 'look unoriented.*-orient_normals' err.txt || fail "the refusal does not say why: $(cat err.txt)"
  # ... and with -orient_normals it works.
  expect_success random.obj random.xyz random.obj -method tvspline -resolution 32 -orient_normals -quiet
  expect_closed_obj random.obj 0.02
  # LevelSetPDE, random signs: ignored with a warning, the sphere all the same.
  expect_success random_ls.obj random.xyz random_ls.obj -resolution 32
  grep -q '^pcd_to_mesh: warning: the input normals look unoriented.*ignored' err.txt || { cat err.txt; fail "no warning for random normals"; }
  expect_closed_obj random_ls.obj 0.02
  # A failure prints one line: the library's own PCL_ERROR is not printed beside it.
  write_sphere_xyz tiny.xyz 2000
  awk '{ printf "%.9e %.9e %.9e\n", 1e-25 * $1, 1e-25 * $2, 1e-25 * $3 }' tiny.xyz >tiny2.xyz
  expect_error tiny.ply tiny2.xyz tiny.ply -resolution 32
  grep -q "extent" err.txt || fail "no reason for the tiny extent: $(cat err.txt)"
}

case_tvspline_sphere() {
  # Oriented normals in the input: used as given, no estimation.
  write_sphere_normals_xyz sphere.xyz 3000
  expect_success sphere.obj sphere.xyz sphere.obj -method tvspline -resolution 32
  grep -q 'normals: 3000 valid, used as given (pcl::PointNormal)' out.txt || { cat out.txt; fail "input normals not used as given"; }
  ! grep -q '^normals:' out.txt || fail "normals estimated although the input has them"
  grep -q '^parameters: method tvspline, resolution 32, levels auto, alpha auto' out.txt || { cat out.txt; fail "parameters not printed"; }
  grep -q '^components: ' out.txt || fail "no component counts"
  grep -q '^time \[s\]: .*normals .*solve .*mesh .*projection' out.txt || fail "no phase times"
  grep -q '^  progress: fit' err.txt || fail "no progress on stderr"
  expect_closed_obj sphere.obj 0.01
  # Numbers override the automatic weights; -quiet prints nothing.
  expect_success sphere2.ply sphere.xyz sphere2.ply -method tvspline -resolution 32 -alpha 0.004 -lambda 0 \
                 -mu 5 -iterations 20,5 -keep_sheets -levels 2 -quiet
  [[ ! -s out.txt && ! -s err.txt ]] || fail "-quiet printed something"
  expect_nonempty_ply sphere2.ply
  run_tool "$pcd_to_mesh" sphere.xyz sphere3.ply -method tvspline -resolution 32 -alpha 0.004 -lambda 0 -keep_sheets \
           -keep_cavities -keep_handles
  [[ $rc -eq 0 ]] || { cat err.txt >&2; fail "pcd_to_mesh -alpha -lambda -keep_sheets -keep_cavities -keep_handles: exit code $rc"; }
  expect_nonempty_ply sphere3.ply
  grep -q 'alpha 0.004, lambda 0, ' out.txt || { cat out.txt; fail "given alpha/lambda not printed"; }
  grep -q 'unsupported components kept' out.txt || fail "-keep_sheets not printed"
  grep -q 'thin cavities kept' out.txt || fail "-keep_cavities not printed"
  grep -q 'unsupported handles kept' out.txt || fail "-keep_handles not printed"
  grep -q '^handles: .* (0 handles cut) (-keep_handles)' out.txt || { cat out.txt; fail "the handle carving's counts not printed"; }
  grep -q ' 0 thin cavities filled' out.txt || { cat out.txt; fail "the filled cavities not counted"; }
}

case_tvspline_no_normals() {
  # xyz without normals: estimated (PCA) and oriented by the coarse level set, then meshed.
  write_sphere_xyz sphere.xyz 3000
  expect_success sphere.obj sphere.xyz sphere.obj -method tvspline -resolution 32
  grep -q 'normals: none -> estimated and oriented (pcl::PointNormal)' out.txt || { cat out.txt; fail "no estimation announced"; }
  grep -q '^normals:    estimated for 3000 points (3000 by PCA), oriented: .* 0 unresolved' out.txt ||
    { cat out.txt; fail "no normal estimation line with counts"; }
  grep -q '^  progress: normals' err.txt || fail "no progress of the normal estimation"
  grep -q '^time \[s\]:   load [0-9.]*, normals [0-9.]*, resolution [0-9.]*, solve' out.txt || fail "no normals time"
  expect_closed_obj sphere.obj 0.01
  # The shipped cloud (PCD without normal fields), and -normal_k.
  expect_success bunny.ply "$data_dir/bunny_sample.pcd" bunny.ply -method tvspline -resolution 32 -normal_k 12
  grep -q 'normals: PCA k 12' out.txt || fail "-normal_k not used"
  grep -q '^normals:    estimated for 20000 points' out.txt || { cat out.txt; fail "bunny normals not estimated"; }
  expect_nonempty_ply bunny.ply
  # Scrambled input normals: -orient_normals repairs them, -no_normals replaces them.
  write_sphere_normals_xyz good.xyz 3000
  awk 'NR % 2 == 0 { $4 = -$4; $5 = -$5; $6 = -$6 } { print }' good.xyz >scrambled.xyz
  expect_success oriented.obj scrambled.xyz oriented.obj -method tvspline -resolution 32 -orient_normals
  grep -q '^normals:    re-oriented for 3000 points (0 by PCA), .*; 1500 flipped' out.txt ||
    { cat out.txt; fail "-orient_normals did not flip the 1500 reversed normals"; }
  expect_closed_obj oriented.obj 0.01
  expect_success fresh.obj scrambled.xyz fresh.obj -method tvspline -resolution 32 -no_normals
  grep -q 'normals: ignored -> estimated and oriented' out.txt || { cat out.txt; fail "-no_normals did not re-estimate"; }
  expect_closed_obj fresh.obj 0.01
}

case_tvspline_bad_flag() {
  local in=$data_dir/bunny_sample.pcd
  expect_error out.ply "$in" out.ply -method tvspline -lambda abc
  expect_error out.ply "$in" out.ply -method tvspline -lambda -1
  expect_error out.ply "$in" out.ply -method tvspline -alpha 0
  expect_error out.ply "$in" out.ply -method tvspline -alpha
  expect_error out.ply "$in" out.ply -method tvspline -mu 0
  expect_error out.ply "$in" out.ply -method tvspline -iterations 5
  expect_error out.ply "$in" out.ply -method tvspline -iterations 0,5
  expect_error out.ply "$in" out.ply -method tvspline -normal_k 2
  expect_error out.ply "$in" out.ply -method tvspline -resolution 4
  expect_error out.ply "$in" out.ply -method tvspline -resolution 64 -levels 6
  expect_error out.ply "$in" out.ply -method tvspline -no_normals -orient_normals
  # Options of the other method are refused, both ways.
  expect_error out.ply "$in" out.ply -method tvspline -epsilon 0.1
  expect_error out.ply "$in" out.ply -method tvspline -no_fairing
  grep -q "'-no_fairing' belongs to -method levelset" err.txt || fail "unclear message: $(cat err.txt)"
  expect_error out.ply "$in" out.ply -keep_sheets
  expect_error out.ply "$in" out.ply -method levelset -lambda 0.1
  grep -q "'-lambda' belongs to -method tvspline" err.txt || fail "unclear message: $(cat err.txt)"
  # Input the normal estimation cannot orient (a plane encloses no volume): one line, no output.
  awk 'BEGIN { for (i = 0; i < 30; ++i) for (j = 0; j < 30; ++j) printf "%g %g 0\n", i / 30, j / 30 }' >plane.xyz
  expect_error out.ply plane.xyz out.ply -method tvspline -resolution 32 -quiet
  grep -q 'normal' err.txt || fail "the error does not say it was the normals: $(cat err.txt)"
}

# ---- driver ---------------------------------------------------------------------------------

run_cases pcl_ext_cli
