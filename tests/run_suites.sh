#!/usr/bin/env bash
# Runs every suite of the project and adds up the results.
#
#   tests/run_suites.sh [--only NAME[,NAME...]] [UNIT_TEST_PROGRAM ...]
#
# Suites are the unit-test programs given as arguments plus the lines of
# tests/suites.txt ("name  command ...", '#' starts a comment). Each suite's
# output goes to build/test-logs/<name>.log and one line per suite is printed.
# A suite reports its counts in a closing line "N passed, N failed" (Check
# suites through tests/unit/unit.h, shell suites themselves) or in pytest's
# summary; a suite that exits non-zero without counting a failure counts one.
# Each result line starts with "[k/N mm:ss]": the suite's place and the time
# since the start; on a terminal the suite running now is shown until it ends.
# The summary repeats the failing lines of each failed suite (up to four, for
# a CI log read from its tail) and names the slowest suites. The last line is the total,
# "N passed, N failed"; the exit status is 0 only when nothing failed.
# --only runs just the suites named (a unit program by its file name), e.g.
#   tests/run_suites.sh --only simbus,lint
set -u
cd "$(dirname "$0")/.."
logs=build/test-logs
mkdir -p "$logs"
total_pass=0
total_fail=0
failed_suites=()
only=""
if [ "${1:-}" = --only ]; then
  [ -n "${2:-}" ] || { echo "run_suites: --only needs suite names, e.g. --only simbus,lint" >&2; exit 2; }
  only=",$2,"
  shift 2
fi
n_progs=$#
start=$(date +%s.%N)
durations=() # "seconds name" of every suite run

# The suites in order: the unit programs, then the lines of tests/suites.txt.
names=()
cmds=()
for prog in "$@"; do
  names+=("$(basename "$prog")")
  cmds+=("$prog")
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
  names+=("$name")
  cmds+=("$cmd")
done <tests/suites.txt

selected=()
for i in "${!names[@]}"; do
  [ -z "$only" ] || [[ $only == *",${names[$i]},"* ]] && selected+=("$i")
done
if [ -n "$only" ]; then
  for want in ${only//,/ }; do
    found=""
    for i in "${selected[@]}"; do [ "${names[$i]}" = "$want" ] && found=1; done
    [ -n "$found" ] || {
      echo "run_suites: --only: no suite named '$want' (a line of tests/suites.txt, or a unit program given as an argument)" >&2
      exit 2
    }
  done
fi
n_suites=${#selected[@]}

elapsed() {
  awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { s = int(b - a); printf "%02d:%02d", s / 60, s % 60 }'
}

run_one() {
  local k=$1 name=$2
  shift 2
  local log="$logs/$name.log" t0 t1 rc p=0 f=0 line tag secs
  tag=$(printf '[%*d/%d %s]' "${#n_suites}" "$k" "$n_suites" "$(elapsed)")
  [ -t 1 ] && printf '%s %s ...\r' "$tag" "$name"
  t0=$(date +%s.%N)
  "$@" >"$log" 2>&1 </dev/null
  rc=$?
  t1=$(date +%s.%N)
  [ -t 1 ] && printf '\033[K'
  # The last counting line wins: "[x: ]N passed, N failed" or pytest's summary.
  line=$(grep -aE '([0-9]+ passed|[0-9]+ failed)' "$log" | tail -n 1)
  if [[ $line =~ ([0-9]+)\ passed ]]; then p=${BASH_REMATCH[1]}; fi
  if [[ $line =~ ([0-9]+)\ failed ]]; then f=${BASH_REMATCH[1]}; fi
  if [[ $line =~ ([0-9]+)\ error ]]; then f=$((f + BASH_REMATCH[1])); fi
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  if [ "$rc" -eq 0 ] && [ "$p" -eq 0 ] && [ "$f" -eq 0 ]; then
    # A suite that passed nothing proves nothing.
    f=1
    echo "run_suites: $name counted no test" >>"$log"
  fi
  total_pass=$((total_pass + p))
  total_fail=$((total_fail + f))
  local status=PASS
  [ "$f" -ne 0 ] && {
    status=FAIL
    failed_suites+=("$name")
  }
  secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  durations+=("$secs $name")
  printf '%s %-28s %s  %4d passed, %d failed  (%s s)\n' "$tag" "$name" "$status" "$p" "$f" "$secs"
  # Lines a suite marks with "@@ " are worth showing in the summary
  # (which bus a vcan suite ran on, the ARM image's size ...).
  grep -a '^@@ ' "$log" | sed 's/^@@ /    /'
  if [ "$f" -ne 0 ]; then
    echo "    --- last lines of $log ---"
    tail -n 25 "$log" | sed 's/^/    | /'
  fi
}

k=0
for i in "${selected[@]}"; do
  k=$((k + 1))
  if [ "$i" -lt "$n_progs" ]; then
    run_one "$k" "${names[$i]}" "${cmds[$i]}"
  else
    run_one "$k" "${names[$i]}" bash -c "${cmds[$i]}"
  fi
done

echo
if [ ${#failed_suites[@]} -gt 0 ]; then
  echo "failed suites: ${failed_suites[*]} (logs in $logs/)"
  # What failed, again at the end: a CI log is often read from its tail.
  for name in "${failed_suites[@]}"; do
    grep -aE '^ *(FAIL|not ok)\b|^FAILED |^E  +|:[FE]:|counted no test' "$logs/$name.log" |
      head -n 4 | cut -c1-220 | sed "s/^ */    $name: /"
  done
fi
if [ ${#durations[@]} -gt 1 ]; then
  echo "slowest suites: $(printf '%s\n' "${durations[@]}" | sort -rn | head -n 5 |
    awk '{ printf "%s%s %s s", (NR > 1 ? ", " : ""), $2, $1 }') (total $(elapsed))"
fi
echo "$total_pass passed, $total_fail failed"
[ "$total_fail" -eq 0 ]
