#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Fault sweep of pcd_to_mesh: hostile files, lying headers, every body kind and coordinate type,
# damaged copies of valid files, the fuzzers' corpus, bad arguments, signals, a full disk,
# a file-size limit, concurrent writers, unusable paths. One row per case and a total; exit 1 if
# any case fails. A case passes when the tool
#   - on bad input or a fault: exits non-zero (130 after a signal), prints exactly one stderr line
#     "pcd_to_mesh: error: ...", and leaves neither the output nor a temporary file;
#   - on valid input: exits 0 and writes a complete mesh (its PLY header's face count > 0);
#   - never crashes (no exit code >= 128 but 130), never hangs (60 s per case).
# usage: scripts/fault_sweep.sh PCD_TO_MESH SAMPLE_MESH [WORK_DIR]
# (ctest: faults.sweep; under the sanitizer build a report is a crash, i.e. a failed case.)
set -uo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: $0 PCD_TO_MESH SAMPLE_MESH [WORK_DIR]" >&2
  exit 2
fi
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
files_py="$root/scripts/sweep_files.py"
tool=$(realpath "$1")
sampler=$(realpath "$2")
if [[ $# -ge 3 ]]; then
  work=$3 # the caller's directory: kept
  mkdir -p "$work"
  trap 'cd /; umount -l "$work/small" 2>/dev/null' EXIT
else
  work=$(mktemp -d "${TMPDIR:-/tmp}/fault_sweep.XXXXXX")
  trap 'cd /; umount -l "$work/small" 2>/dev/null; rm -rf "$work"' EXIT
fi
cd "$work" || exit 2

total=0
failed=0
skipped=0
row() { # row PASS|FAIL|SKIP CASE DETAIL
  total=$((total + 1))
  [[ $1 == FAIL ]] && failed=$((failed + 1))
  [[ $1 == SKIP ]] && skipped=$((skipped + 1))
  printf '%-4s %-28s %s\n' "$1" "$2" "$3"
}

# The tool on ARGS with a 60 s limit; rc, err (stderr) and out (stdout) are left behind.
run() {
  timeout -s KILL 60 "$tool" "$@" >out.txt 2>err.txt
  rc=$?
}

leftovers() { # leftovers OUTPUT: the output or a temporary file of it exists
  [[ -e $1 ]] || compgen -G "$1.tmp-*" >/dev/null || compgen -G "$(dirname "$1")/.pcl_ext-*" >/dev/null
}

# judge CASE OUTPUT MESH_OK: the verdict on the last run. A refusal passes when it exits non-zero
# (not a crash; 130 after a signal), prints exactly one stderr line "pcd_to_mesh: error: ..." and
# leaves nothing; with MESH_OK=yes a complete mesh (exit 0) passes too, and warning lines are not
# counted (inputs of unknown validity: the fuzzers' corpus, damaged headers).
judge() {
  local name=$1 output=$2 mesh_ok=$3 faces lines
  faces=$(grep -a -m1 '^element face' "$output" 2>/dev/null | awk '{print $3}')
  if [[ $mesh_ok == yes ]]; then lines=$(grep -a -vc warning err.txt); else lines=$(wc -l <err.txt); fi
  if [[ $rc -eq 137 ]]; then
    row FAIL "$name" "hung (killed after 60 s)"
  elif [[ $rc -ge 128 && $rc -ne 130 ]]; then
    row FAIL "$name" "crashed (exit $rc): $(head -c 200 err.txt)"
  elif [[ $rc -eq 0 && $mesh_ok == yes && -n $faces && $faces -gt 0 ]]; then
    row PASS "$name" "$faces faces"
  elif [[ $rc -eq 0 ]]; then
    row FAIL "$name" "exit 0$([[ $mesh_ok == yes ]] && echo ' without a complete mesh')"
  elif [[ $lines -ne 1 ]] || ! grep -a -q '^pcd_to_mesh: error: ' err.txt; then
    row FAIL "$name" "$lines stderr lines: $(head -c 200 err.txt | tr '\n' '|')"
  elif leftovers "$output"; then
    row FAIL "$name" "output or temporary file left"
  else
    row PASS "$name" "rc $rc: $(grep -a -v warning err.txt | cut -c1-100)"
  fi
  rm -f "$output"
}

# expect_refused CASE OUTPUT ARGS...: refused (see judge).
expect_refused() {
  local name=$1 output=$2
  shift 2
  run "$@"
  judge "$name" "$output" no
}

# expect_mesh CASE OUTPUT ARGS...: exit 0 and a complete PLY.
expect_mesh() {
  local name=$1 output=$2
  shift 2
  run "$@"
  local faces
  faces=$(grep -a -m1 '^element face' "$output" 2>/dev/null | awk '{print $3}')
  if [[ $rc -ne 0 ]]; then
    row FAIL "$name" "exit $rc: $(head -c 200 err.txt)"
  elif [[ -z $faces || $faces -eq 0 ]]; then
    row FAIL "$name" "no complete mesh"
  else
    row PASS "$name" "$faces faces$(grep -a -q warning err.txt && echo "; $(grep -ac warning err.txt) warning line(s)")"
  fi
  rm -f "$output"
}

# expect_handled CASE OUTPUT ARGS...: a complete mesh or refused (see judge); never a crash, a
# hang or a partial file.
expect_handled() {
  local name=$1 output=$2
  shift 2
  run "$@"
  judge "$name" "$output" yes
}

# expect_sphere CASE FILE BODY TYPE OFFSET ARGS...: the sphere of sweep_files.py written as FILE
# comes back as a mesh where the sphere is (no silent misread of any type or byte order).
expect_sphere() {
  local name=$1 file=$2 body=$3 type=$4 offset=$5
  shift 5
  local ref check
  ref=$(python3 "$files_py" sphere "$file" "$body" "$type" "$offset")
  run "$file" o.ply -resolution 16 -quiet "$@"
  if [[ $rc -ne 0 ]]; then
    row FAIL "$name" "exit $rc: $(head -c 200 err.txt)"
  elif ! check=$(python3 "$files_py" check o.ply $ref); then
    row FAIL "$name" "misread: $check"
  else
    row PASS "$name" "$check$(grep -a -q warning err.txt && echo "; warning: $(grep -a warning err.txt | cut -c1-60)")"
  fi
  rm -f o.ply "$file"
}

# ---- inputs --------------------------------------------------------------------------------------
awk 'BEGIN { pi = atan2(0, -1); g = pi * (3 - sqrt(5)); n = 3000;
  for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z); x = r * cos(g * i); y = r * sin(g * i);
    printf "%.7f %.7f %.7f %.7f %.7f %.7f\n", x, y, z, x, y, z } }' >sphere.xyz
cut -d' ' -f1-3 sphere.xyz >sphere3.xyz
printf 'OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n' >octa.off
"$sampler" octa.off octa.pcd -n 3000 -seed 3 >/dev/null 2>&1
"$sampler" octa.off octa.ply -n 3000 -seed 3 >/dev/null 2>&1
pcd_head() { # WIDTH POINTS DATA
  printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %s\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %s\nDATA %s\n' "$@"
}
floats() { head -c $((12 * $1)) /dev/urandom; }

# ---- valid input still works --------------------------------------------------------------------
expect_mesh valid.xyz_normals o.ply sphere.xyz o.ply -resolution 32 -quiet
expect_mesh valid.xyz o.ply sphere3.xyz o.ply -resolution 32 -quiet
expect_mesh valid.pcd o.ply octa.pcd o.ply -resolution 32 -quiet
expect_mesh valid.ply o.ply octa.ply o.ply -resolution 32 -quiet
expect_mesh valid.tvspline o.ply octa.pcd o.ply -method tvspline -resolution 32 -quiet
awk '{ printf "%s %s %s %.7f %.7f %.7f\n", $1, $2, $3, -$4, -$5, -$6 }' sphere.xyz >inward.xyz
expect_mesh normals.inward_tvspline o.ply inward.xyz o.ply -method tvspline -resolution 32
awk '{ s = (NR * 7919 % 13 < 6) ? -1 : 1; printf "%s %s %s %.7f %.7f %.7f\n", $1, $2, $3, s * $4, s * $5, s * $6 }' sphere.xyz >random.xyz
expect_mesh normals.random_levelset o.ply random.xyz o.ply -resolution 32
expect_refused normals.random_tvspline o.ply random.xyz o.ply -method tvspline -resolution 32
{ cat sphere3.xyz; head -n 20 sphere3.xyz | sed 's/.*/nan 1 inf/'; } >nonfinite.xyz
expect_mesh input.some_nonfinite o.ply nonfinite.xyz o.ply -resolution 32

# 200 points each repeated 5 times (issue 11: the surface vanished): the repeats are dropped with a
# warning, and a mesh comes back (at the default 256 in 35 s here, too long under the sanitizers:
# 128).
awk 'NR % 15 == 1 { for (k = 0; k < 5; ++k) print }' sphere3.xyz >repeated.xyz
run repeated.xyz o.ply -resolution 128
faces=$(grep -a -m1 '^element face' o.ply 2>/dev/null | awk '{print $3}')
if [[ $rc -eq 0 && -n $faces && $faces -gt 0 ]] && grep -a -q 'warning: 800 of 1000 points repeat' err.txt; then
  row PASS input.200_points_repeated "$faces faces; $(grep -a -c 'warning' err.txt) warning line(s)"
else
  row FAIL input.200_points_repeated "exit $rc, faces '$faces': $(grep -av progress err.txt | head -c 200)"
fi
rm -f o.ply

# ---- every body kind and coordinate type is read right ------------------------------------------
for body in ascii binary binary_compressed; do
  for type in F4 F8 I1 U1 I2 U2 I4 U4 I8 U8; do
    expect_sphere "read.pcd_${body}_$type" s.pcd "$body" "$type" 0
  done
done
for body in ascii binary_little_endian binary_big_endian; do
  for type in char uchar short ushort int uint float double; do
    expect_sphere "read.ply_${body}_$type" s.ply "$body" "$type" 0
  done
done
expect_sphere read.pcd_F8_at_6e5 s.pcd binary F8 600000
expect_sphere read.ply_double_at_6e5 s.ply binary_big_endian double 600000
expect_sphere read.pcd_F4_tvspline s.pcd binary_compressed F4 0 -method tvspline
expect_sphere read.ply_I2_tvspline s.ply binary_little_endian short 0 -method tvspline
python3 "$files_py" sphere s32.pcd binary F4 600000 >/dev/null
run s32.pcd o.ply -resolution 16 -quiet
if [[ $rc -eq 0 ]] && grep -a -q "warning: the file's float32 coordinates reach" err.txt; then
  row PASS read.float32_at_6e5_warns "$(grep -a -o 'they are only [^(]*' err.txt)"
else
  row FAIL read.float32_at_6e5_warns "exit $rc: $(head -c 200 err.txt)"
fi
rm -f o.ply s32.pcd

# ---- damaged copies of valid files ---------------------------------------------------------------
# Cut at 1 % ... 99 % of their size: always refused (a mesh from part of a file is a silent misread).
python3 "$files_py" sphere v.pcd binary F4 0 >/dev/null
python3 "$files_py" sphere vc.pcd binary_compressed F8 0 >/dev/null
python3 "$files_py" sphere v.ply binary_little_endian float 0 >/dev/null
python3 "$files_py" sphere va.ply ascii double 0 >/dev/null
for f in v.pcd vc.pcd v.ply; do
  size=$(stat -c %s "$f")
  for pct in 1 5 10 25 50 75 90 99; do
    head -c $((size * pct / 100)) "$f" >"cut_$f"
    expect_refused "cut.${f}_at_${pct}pct" o.ply "cut_$f" o.ply -resolution 16
  done
done
# Each header line removed in turn: read or refused, never a crash or a partial file.
for f in v.pcd v.ply; do
  header_lines=$(grep -a -n -m1 -E '^(DATA|end_header)' "$f" | cut -d: -f1)
  for ((i = 1; i <= header_lines; ++i)); do
    sed "${i}d" "$f" >"noline_$f"
    expect_handled "header.${f}_without_line_$i" o.ply "noline_$f" o.ply -resolution 16 -quiet
  done
done
# Windows line ends, tabs, exponents, signs, commas: valid text read as such.
sed 's/$/\r/' va.ply >crlf.ply; expect_mesh text.ply_crlf o.ply crlf.ply o.ply -resolution 16 -quiet
python3 "$files_py" sphere a.pcd ascii F4 0 >/dev/null
sed 's/$/\r/' a.pcd >crlf.pcd; expect_mesh text.pcd_crlf o.ply crlf.pcd o.ply -resolution 16 -quiet
sed 's/$/\r/' sphere3.xyz >crlf.xyz; expect_mesh text.xyz_crlf o.ply crlf.xyz o.ply -resolution 16 -quiet
tr ' ' '\t' <sphere3.xyz >tabs.xyz; expect_mesh text.xyz_tabs o.ply tabs.xyz o.ply -resolution 16 -quiet
awk '{ printf "%e, %e, %e\n", $1, $2, $3 }' sphere3.xyz >exp.xyz; expect_mesh text.xyz_exponents_commas o.ply exp.xyz o.ply -resolution 16 -quiet
awk '{ printf "+%s +%s +%s\n", $1, $2, $3 }' sphere3.xyz | sed 's/+-/-/g' >plus.xyz; expect_mesh text.xyz_plus_signs o.ply plus.xyz o.ply -resolution 16 -quiet
{ printf '# comment\n\n'; cat sphere3.xyz; printf '\n# end\n'; } >comments.xyz; expect_mesh text.xyz_comments_blank_lines o.ply comments.xyz o.ply -resolution 16 -quiet
{ cat sphere3.xyz; head -c 1000000 /dev/zero | tr '\0' '1'; printf '\n'; } >longline.xyz
expect_refused text.xyz_line_of_1MB o.ply longline.xyz o.ply -resolution 16
{ cat sphere3.xyz; printf '1 2 3 4\n'; } >fourcols.xyz; expect_refused text.xyz_four_columns o.ply fourcols.xyz o.ply
{ cat sphere3.xyz; printf '1 2 0x10\n'; } >hex.xyz; expect_handled text.xyz_hex_number o.ply hex.xyz o.ply -resolution 16 -quiet
# Every output format, written whole.
for ext in obj vtk stl; do
  run sphere.xyz "o.$ext" -resolution 16 -quiet
  if [[ $rc -eq 0 && -s o.$ext ]] && ! compgen -G "o.$ext.tmp-*" >/dev/null; then
    row PASS "output.$ext" "$(stat -c %s "o.$ext") bytes"
  else
    row FAIL "output.$ext" "exit $rc: $(head -c 200 err.txt)"
  fi
  rm -f "o.$ext"
done
rm -f v.pcd vc.pcd v.ply va.ply a.pcd cut_* noline_*

# ---- the fuzzers' corpus: valid files of every type, and inputs that once crashed a reader --------
shopt -s nullglob
corpus=("$root"/test/fuzz/seeds/{pcd,ply,xyz}/* "$root"/test/fuzz/regressions/{pcd,ply}/*)
shopt -u nullglob
if [[ ${#corpus[@]} -lt 100 ]]; then
  row FAIL corpus "only ${#corpus[@]} files in test/fuzz/seeds and regressions"
fi
for f in "${corpus[@]}"; do
  set_name=$(basename "$(dirname "$(dirname "$f")")") # seeds or regressions
  expect_handled "corpus.${set_name}.$(basename "$f")" o.ply "$f" o.ply -resolution 16 -quiet
done

# ---- hostile and lying files ---------------------------------------------------------------------
: >empty.pcd; expect_refused file.empty_pcd o.ply empty.pcd o.ply
: >empty.xyz; expect_refused file.empty_xyz o.ply empty.xyz o.ply
head -c 4096 /dev/urandom >garbage.pcd; expect_refused file.garbage_pcd o.ply garbage.pcd o.ply
head -c 4096 /dev/urandom >garbage.ply; expect_refused file.garbage_ply o.ply garbage.ply o.ply
printf 'hello world\n' >text.pcd; expect_refused file.text_pcd o.ply text.pcd o.ply
printf '1 2\n3 4\n' >two.xyz; expect_refused file.two_columns_xyz o.ply two.xyz o.ply
printf '1 2 3\nx y z\n' >letters.xyz; expect_refused file.letters_xyz o.ply letters.xyz o.ply
head -c 2000 octa.pcd >cut.pcd; expect_refused file.truncated_pcd o.ply cut.pcd o.ply
head -c 2000 octa.ply >cut.ply; expect_refused file.truncated_ply o.ply cut.ply o.ply
{ pcd_head 8 8 binary_compressed; head -c 8 /dev/zero; } >zero_compressed.pcd
expect_refused pcd.compressed_size_0 o.ply zero_compressed.pcd o.ply
{ pcd_head 8 8 binary_compressed; printf '\004\000\000\000\360\377\377\377abcd'; } >huge_compressed.pcd
expect_refused pcd.uncompressed_0xFFFFFFF0 o.ply huge_compressed.pcd o.ply
{ pcd_head 4000000000 4000000000 binary; floats 8; } >huge.pcd; expect_refused pcd.huge_count o.ply huge.pcd o.ply
{ pcd_head 4 4 binary; floats 8; } >small_width.pcd; expect_refused pcd.width_below_data o.ply small_width.pcd o.ply
{ pcd_head 8 9 binary; floats 8; } >mismatch.pcd; expect_refused pcd.points_mismatch o.ply mismatch.pcd o.ply
{ pcd_head -8 8 binary; floats 8; } >negative.pcd; expect_refused pcd.negative_width o.ply negative.pcd o.ply
sed 's/TYPE F F F/TYPE F F Q/' huge.pcd >typeq.pcd; expect_refused pcd.type_Q o.ply typeq.pcd o.ply
{ pcd_head 3000 3000 ascii; yes 'nan nan nan' | head -n 3000; } >allnan.pcd; expect_refused pcd.all_nan o.ply allnan.pcd o.ply
{ printf 'ply\nformat binary_little_endian 1.0\nelement vertex 400000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n'; floats 1; } >huge.ply
expect_refused ply.huge_count o.ply huge.ply o.ply
{ printf 'ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n'; } >huge2.ply
expect_refused ply.count_over_int o.ply huge2.ply o.ply
printf 'ply\nformat binary_middle_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n' >badfmt.ply
expect_refused ply.bad_format o.ply badfmt.ply o.ply
awk '{ printf "%.9e %.9e %.9e\n", 1e-25 * $1, 1e-25 * $2, 1e-25 * $3 }' sphere3.xyz >tiny.xyz
expect_refused geometry.extent_1e-25 o.ply tiny.xyz o.ply -resolution 32
awk '{ printf "%.9e %.9e %.9e\n", 1e19 * $1, 1e19 * $2, 1e19 * $3 }' sphere3.xyz >huge.xyz
expect_refused geometry.coordinates_1e19 o.ply huge.xyz o.ply -resolution 32
awk '{ print $1, $2, 0 }' sphere3.xyz >flat.xyz; expect_refused geometry.coplanar o.ply flat.xyz o.ply
yes '1 2 3' | head -n 500 >same.xyz; expect_refused geometry.coincident o.ply same.xyz o.ply
head -n 5 sphere3.xyz >five.xyz; expect_refused geometry.five_points o.ply five.xyz o.ply

# ---- arguments and paths -------------------------------------------------------------------------
expect_refused args.unknown_flag o.ply sphere.xyz o.ply -bogus
expect_refused args.bad_number o.ply sphere.xyz o.ply -resolution 64x
expect_refused args.resolution_range o.ply sphere.xyz o.ply -resolution 5
expect_refused args.negative_hole_size o.ply sphere.xyz o.ply -closing_radius -1000
expect_refused args.k_100000 o.ply sphere.xyz o.ply -k 100000
expect_refused args.flag_of_other_method o.ply sphere.xyz o.ply -alpha 1
expect_refused args.unknown_method o.ply sphere.xyz o.ply -method poisson
expect_refused args.one_positional o.ply sphere.xyz
for bad in "-resolution nan" "-resolution inf" "-resolution 1e9" "-resolution 2000" "-resolution" "-levels 0" \
           "-levels 7" "-level_ratio 2" "-epsilon 0" "-epsilon nan" "-time_step -1" "-max_steps 8" "-max_steps a,b" \
           "-band_width 100" "-k 3" "-k 65" "-smoothing 2" "-tolerance -1" "-closing_radius 1000" \
           "-screenshot_size 0x0" "-screenshot_size abc" "-method tvspline -resolution 2048" \
           "-method tvspline -alpha -1" "-method tvspline -lambda nan" "-method tvspline -iterations 0" \
           "-method tvspline -normal_k 0" "-method tvspline -mu 0" "-trim 0" "-trim -1" "-trim nan" "-trim 5%%" \
           "-trim %" "-max_hole_size 0" "-max_hole_size inf" "-union" "-union -intersection"; do
  # shellcheck disable=SC2086
  expect_refused "args.${bad// /_}" o.ply sphere.xyz o.ply $bad
done
expect_refused path.missing_input o.ply missing.xyz o.ply
mkdir -p adir.xyz; expect_refused path.input_is_directory o.ply adir.xyz o.ply
mkfifo fifo.xyz; expect_refused path.input_is_fifo o.ply fifo.xyz o.ply
expect_refused path.unknown_input_extension o.ply octa.off o.ply
expect_refused path.unknown_output_extension o.xyz sphere.xyz o.xyz
expect_refused path.output_dir_missing nodir/o.ply sphere.xyz nodir/o.ply
mkdir -p out_dir.ply; expect_refused path.output_is_directory out_dir.ply/x sphere.xyz out_dir.ply
long=$(printf 'n%.0s' {1..246}).ply
expect_mesh path.name_of_250_characters "$long" sphere.xyz "$long" -resolution 32 -quiet

# ---- faults while writing ------------------------------------------------------------------------
( ulimit -f 16; trap '' XFSZ; exec "$tool" sphere.xyz limited.ply -resolution 64 -quiet ) >out.txt 2>err.txt
rc=$?
if [[ $rc -eq 1 && $(wc -l <err.txt) -eq 1 ]] && ! leftovers limited.ply; then
  row PASS fault.file_size_limit "rc 1: $(cut -c1-100 err.txt)"
else
  row FAIL fault.file_size_limit "rc $rc, $(wc -l <err.txt) lines, leftovers: $(ls limited.ply* 2>/dev/null)"
fi
mkdir -p small
if mount -t tmpfs -o size=1m tmpfs small 2>/dev/null; then
  for ext in ply obj vtk stl; do
    expect_refused "fault.disk_full.$ext" "small/o.$ext" sphere.xyz "small/o.$ext" -resolution 128 -quiet
  done
  umount small
else
  row SKIP fault.disk_full "not run: cannot mount a 1 MiB tmpfs here (needs root); the file-size case covers the same writes"
fi

# ---- signals and concurrency ---------------------------------------------------------------------
for sig in INT TERM; do
  "$tool" sphere.xyz sig.ply -resolution 256 >out.txt 2>err.txt &
  pid=$!
  # After its first progress line (the handler is set by then; a loaded machine's sanitizer build
  # can take over a second to start, and an earlier signal met bash's SIG_IGN or the default).
  for _ in $(seq 1 600); do grep -a -q 'progress' err.txt && break; sleep 0.1; done
  sleep 0.5
  kill -s $sig $pid
  wait $pid
  rc=$?
  if [[ $rc -eq 130 ]] && ! leftovers sig.ply && [[ $(wc -l < <(grep -a -v progress err.txt)) -eq 1 ]]; then
    row PASS "signal.$sig" "rc 130, nothing written"
  else
    row FAIL "signal.$sig" "rc $rc, $(grep -a -vc progress err.txt) lines, leftovers: $(ls sig.ply* 2>/dev/null)"
  fi
done
# SIGINT while the RBF patches are built (issue 11: no cancel point there; 200 000 points with
# k = 64 take about a minute): rc 130 within a second. The points carry their normals (the unit
# sphere's are its points): without them the normal orientation comes first (25 s under the
# sanitizers here, more on a loaded machine), and a signal sent before 'rbf patches' showed tested
# that phase instead (CI once failed this case so).
awk 'BEGIN { pi = atan2(0, -1); g = pi * (3 - sqrt(5)); n = 200000;
  for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z); x = r * cos(g * i); y = r * sin(g * i);
    printf "%.7f %.7f %.7f %.7f %.7f %.7f\n", x, y, z, x, y, z } }' >big.xyz
"$tool" big.xyz big.ply -k 64 -resolution 32 >out.txt 2>err.txt &
pid=$!
for _ in $(seq 1 600); do grep -a -q 'rbf patches' err.txt && break; sleep 0.1; done
sleep 1
kill -s INT $pid
start=$(date +%s%N)
wait $pid
rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
if [[ $rc -eq 130 && $ms -lt 3000 ]] && ! leftovers big.ply; then
  row PASS signal.INT_during_rbf "rc 130 after $ms ms, nothing written"
else
  row FAIL signal.INT_during_rbf "rc $rc after $ms ms, leftovers: $(ls big.ply* 2>/dev/null)"
fi
rm -f big.xyz
"$tool" sphere.xyz same.ply -resolution 48 -quiet 2>err1.txt &
p1=$!
"$tool" sphere.xyz same.ply -resolution 48 -quiet 2>err2.txt &
p2=$!
wait $p1; r1=$?
wait $p2; r2=$?
faces=$(grep -a -m1 '^element face' same.ply 2>/dev/null | awk '{print $3}')
if [[ $r1 -eq 0 && $r2 -eq 0 && -n $faces && $faces -gt 0 ]] && ! compgen -G "same.ply.tmp-*" >/dev/null; then
  row PASS concurrency.same_output "both rc 0, one complete mesh ($faces faces)"
else
  row FAIL concurrency.same_output "rc $r1 and $r2, faces '$faces'"
fi

echo "total: $total cases, $((total - failed - skipped)) passed, $failed failed, $skipped skipped"
[[ $failed -eq 0 ]]
