#!/usr/bin/env bash
# Runs every suite of the project and adds up the results.
#
#   tests/run_suites.sh [UNIT_TEST_PROGRAM ...]
#
# Suites are the unit-test programs given as arguments plus the lines of
# tests/suites.txt ("name  command ...", '#' starts a comment). Each suite's
# output goes to build/test-logs/<name>.log and one line per suite is printed.
# A suite reports its counts in a closing line "N passed, N failed" (Check
# suites through tests/unit/unit.h, shell suites themselves) or in pytest's
# summary; a suite that exits non-zero without counting a failure counts one.
# The last line is the total, "N passed, N failed"; the exit status is 0 only
# when nothing failed.
set -u
cd "$(dirname "$0")/.."
logs=build/test-logs
mkdir -p "$logs"
total_pass=0
total_fail=0
failed_suites=()

run_one() {
  local name=$1; shift
  local log="$logs/$name.log" t0 t1 rc p=0 f=0 line
  t0=$(date +%s.%N)
  "$@" >"$log" 2>&1 </dev/null
  rc=$?
  t1=$(date +%s.%N)
  # The last counting line wins: "[x: ]N passed, N failed" or pytest's summary.
  line=$(grep -aE '([0-9]+ passed|[0-9]+ failed)' "$log" | tail -n 1)
  if [[ $line =~ ([0-9]+)\ passed ]]; then p=${BASH_REMATCH[1]}; fi
  if [[ $line =~ ([0-9]+)\ failed ]]; then f=${BASH_REMATCH[1]}; fi
  if [[ $line =~ ([0-9]+)\ error ]]; then f=$((f + BASH_REMATCH[1])); fi
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  if [ "$rc" -eq 0 ] && [ "$p" -eq 0 ] && [ "$f" -eq 0 ]; then
    # A suite that passed nothing proves nothing.
    f=1; echo "run_suites: $name counted no test" >>"$log"
  fi
  total_pass=$((total_pass + p)); total_fail=$((total_fail + f))
  local status=PASS
  [ "$f" -ne 0 ] && { status=FAIL; failed_suites+=("$name"); }
  printf '%-28s %s  %4d passed, %d failed  (%s s)\n' "$name" "$status" "$p" "$f" \
    "$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')"
  # Lines a suite marks with "@@ " are worth showing in the summary
  # (which bus a vcan suite ran on, the ARM image's size ...).
  grep -a '^@@ ' "$log" | sed 's/^@@ /    /'
  if [ "$f" -ne 0 ]; then
    echo "    --- last lines of $log ---"
    tail -n 25 "$log" | sed 's/^/    | /'
  fi
}

for prog in "$@"; do
  run_one "$(basename "$prog")" "$prog"
done

declare -A seen_suite=()
while read -r name cmd; do
  [[ -z ${name:-} || $name == \#* ]] && continue
  # A name twice (a merge that kept both copies of a line) would run twice.
  if [ -n "${seen_suite[$name]:-}" ]; then
    echo "run_suites: suite '$name' is listed twice in tests/suites.txt; running it once"
    continue
  fi
  seen_suite[$name]=1
  # shellcheck disable=SC2086
  run_one "$name" bash -c "$cmd"
done < tests/suites.txt

echo
if [ ${#failed_suites[@]} -gt 0 ]; then
  echo "failed suites: ${failed_suites[*]} (logs in $logs/)"
fi
echo "$total_pass passed, $total_fail failed"
[ "$total_fail" -eq 0 ]
