# SPDX-License-Identifier: BSD-3-Clause
# Shared helpers of the shell test drivers (cli_tests.sh, view_tests.sh); sourced, not run.
# The driver sets case_name and defines its cases as functions case_<name>.

fail() { echo "FAIL [$case_name]: $*" >&2; exit 1; }

# run_tool TOOL ARGS...: sets rc, leaves stdout/stderr in out.txt/err.txt
run_tool() {
  set +e
  "$@" >out.txt 2>err.txt
  rc=$?
  set -e
}

# Analytic unit sphere without normals: N points on a Fibonacci spiral (x y z per line).
write_sphere_xyz() {
  awk -v n="$2" 'BEGIN { pi = atan2(0, -1); g = pi * (3 - sqrt(5));
    for (i = 0; i < n; ++i) { z = 1 - 2 * (i + 0.5) / n; r = sqrt(1 - z * z);
      printf "%.7f %.7f %.7f\n", r * cos(g * i), r * sin(g * i), z } }' >"$1"
}

# run_cases PREFIX: runs case $case_name ("all": every case_* function), each in its own
# temporary directory under PREFIX.XXXXXX, removed afterwards.
run_cases() {
  work=$(mktemp -d "${TMPDIR:-/tmp}/$1.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  run_case() {
    declare -F "case_$1" >/dev/null || { echo "unknown case '$1'" >&2; exit 2; }
    mkdir "$work/$1"
    (cd "$work/$1" && case_name=$1 && "case_$1")
  }
  if [[ $case_name == all ]]; then
    for c in $(declare -F | awk '$3 ~ /^case_/ { sub("case_", "", $3); print $3 }'); do
      run_case "$c"
    done
  else
    run_case "$case_name"
  fi
}
