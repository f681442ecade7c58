#!/usr/bin/env bash
# Runs every suite of the project and adds up the results.
#
#   tests/run_suites.sh [-j N [--heavy M] [--cores C]] [--only NAME[,NAME...]] [UNIT_TEST_PROGRAM ...]
#
# Suites are the unit-test programs given as arguments plus the lines of
# tests/suites.txt ("name  command ...", '#' starts a comment). Each suite's
# output goes to build/test-logs/<name>.log (or $TEST_LOGS/) and one line per
# suite is printed.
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
#
# -j N runs up to N suites at a time (default 1: one after another). The
# longest first, by their times in the last run (build/test-logs/durations.txt;
# suites it does not know first of all). A suite line may mark its suite after
# the name: "@heavy" (it keeps a core busy the whole time, as a qemu guest
# does: one heavy suite at a time, --heavy M: M), "@cpu" (it keeps a core busy
# too, but is no guest: clang-tidy, a lockstep run) or "@alone" (run with no
# other suite: after all the others). The cores (--cores C, default: nproc)
# bound what runs beside what: a heavy or cpu suite takes a core, any other
# half of one (it mostly waits on real time, but its nodes and host need the
# CPU when they wake), and a suite starts only while its share fits in the C
# cores: on two, a heavy suite runs beside one cpu suite or beside two others,
# never beside a cpu suite and a third. Each suite's lines come whole once it
# has ended (k is still its place in the list); the summary is the same. Each
# line's time is the suite's start and "cpu" the CPU time of its processes.
set -u
cd "$(dirname "$0")/.."
# Check's 4 s per test is a guard against a hang, not a speed limit: on a
# loaded machine an exhaustive case under the sanitizers took longer (the
# unit programs' test_bus_bits at load 17)
export CK_TIMEOUT_MULTIPLIER=${CK_TIMEOUT_MULTIPLIER:-5}
# TEST_LOGS: another folder for the logs (a suite that runs this script for
# a doc's command line keeps it out of the logs of the run it is part of).
logs=${TEST_LOGS:-build/test-logs}
# make test's start and the end of its build (the record at the end), for
# this run only: a suite that runs this script again must not write one
make_test_start=${MAKE_TEST_START:-} make_test_built=${MAKE_TEST_BUILT:-}
unset MAKE_TEST_START MAKE_TEST_BUILT
# SUITES_FILE: another list of suites (tests/tools/test_run_suites.sh tries the
# scheduling on suites of its own).
suites_file=${SUITES_FILE:-tests/suites.txt}
[ -r "$suites_file" ] || { echo "run_suites: SUITES_FILE '$suites_file': no such file to read" >&2; exit 2; }
mkdir -p "$logs"
total_pass=0
total_fail=0
failed_suites=()
only=""
jobs=1
heavy_max=1
cores=$(nproc 2>/dev/null || echo 1)
while [ $# -gt 0 ]; do
  case $1 in
  --only)
    [ -n "${2:-}" ] || { echo "run_suites: --only needs suite names, e.g. --only simbus,lint" >&2; exit 2; }
    only=",$2,"
    shift 2
    ;;
  -j | --jobs) jobs=${2:-}; shift 2 || shift ;;
  --heavy) heavy_max=${2:-}; shift 2 || shift ;;
  --cores) cores=${2:-}; shift 2 || shift ;;
  -j* | --jobs=*) jobs=${1#-j}; jobs=${jobs#--jobs=}; shift ;;
  *) break ;;
  esac
done
[[ $jobs =~ ^[1-9][0-9]*$ ]] ||
  { echo "run_suites: -j wants how many suites may run at a time (1 or more), not '$jobs'" >&2; exit 2; }
[[ $heavy_max =~ ^[1-9][0-9]*$ ]] ||
  { echo "run_suites: --heavy wants how many @heavy suites may run at a time (1 or more), not '$heavy_max'" >&2; exit 2; }
[[ $cores =~ ^[1-9][0-9]*$ ]] ||
  { echo "run_suites: --cores wants how many cores the suites may keep busy (1 or more), not '$cores'" >&2; exit 2; }
n_progs=$#
start=$(date +%s.%N)
durations=() # "seconds name" of every suite run

# The suites in order: the unit programs, then the lines of tests/suites.txt.
names=()
cmds=()
marks=() # " heavy", " cpu", " alone" or ""
for prog in "$@"; do
  names+=("$(basename "$prog")")
  cmds+=("$prog")
  marks+=("")
done
declare -A seen_suite=()
while read -r name cmd; do
  [[ -z ${name:-} || $name == \#* ]] && continue
  # A name twice (a merge that kept both copies of a line) would run twice.
  if [ -n "${seen_suite[$name]:-}" ]; then
    echo "run_suites: suite '$name' is listed twice in $suites_file; running it once"
    continue
  fi
  seen_suite[$name]=1
  mark=""
  while [[ $cmd =~ ^@([a-z]+)[[:space:]]+(.*)$ ]]; do
    case ${BASH_REMATCH[1]} in
    heavy | cpu | alone) mark+=" ${BASH_REMATCH[1]}" ;;
    *) echo "run_suites: suite '$name': unknown mark @${BASH_REMATCH[1]} in $suites_file (@heavy, @cpu or @alone)" >&2; exit 2 ;;
    esac
    cmd=${BASH_REMATCH[2]}
  done
  names+=("$name")
  cmds+=("$cmd")
  marks+=("$mark")
done <"$suites_file"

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

# cpu_now: CPU seconds (user + system) of the children this shell has waited
# for. `times` must run in this shell (in a $(...) it counts the subshell's).
child_cpu() {
  local f=$logs/.times.$BASHPID
  times >"$f"
  cpu_now=$(awk 'END { s = 0; for (i = 1; i <= NF; i++) { split($i, b, "m"); s += b[1] * 60 + b[2] }
    printf "%.1f", s }' "$f")
  rm -f "$f"
}

elapsed() {
  awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { s = int(b - a); printf "%02d:%02d", s / 60, s % 60 }'
}

# Runs suite i (its output to its log), leaves "rc seconds cpu" in $logs/.rc.NAME.
exec_suite() {
  local i=$1 name=${names[$1]} t0 t1 c0 c1 rc
  trap - INT QUIT # a suite started in the background gets Ctrl-C as in the foreground
  t0=$(date +%s.%N)
  child_cpu
  c0=$cpu_now
  if [ "$i" -lt "$n_progs" ]; then
    "${cmds[$i]}" >"$logs/$name.log" 2>&1 </dev/null
  else
    bash -c "${cmds[$i]}" >"$logs/$name.log" 2>&1 </dev/null
  fi
  rc=$?
  t1=$(date +%s.%N)
  child_cpu
  c1=$cpu_now
  awk -v rc="$rc" -v a="$t0" -v b="$t1" -v c="$c0" -v d="$c1" \
    'BEGIN { printf "%d %.1f %.1f\n", rc, b - a, d - c }' >"$logs/.rc.$name"
}

# The result of suite i, ended: its line (to $logs/.line.NAME) and the counts.
count_suite() {
  local i=$1 tag=$2 name=${names[$1]} log="$logs/${names[$1]}.log" rc secs cpu p=0 f=0 line
  read -r rc secs cpu <"$logs/.rc.$name"
  rm -f "$logs/.rc.$name"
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
  durations+=("$secs $name")
  {
    printf '%s %-28s %s  %4d passed, %d failed  (%s s, cpu %s s)\n' "$tag" "$name" "$status" "$p" "$f" "$secs" "$cpu"
    # Lines a suite marks with "@@ " are worth showing in the summary
    # (which bus a vcan suite ran on, the ARM image's size ...).
    grep -a '^@@ ' "$log" | sed 's/^@@ /    /'
    if [ "$f" -ne 0 ]; then
      echo "    --- last lines of $log ---"
      tail -n 25 "$log" | sed 's/^/    | /'
    fi
  } >"$logs/.line.$name"
}

tag_of() {
  printf '[%*d/%d %s]' "${#n_suites}" "$1" "$n_suites" "$(elapsed)"
}

if [ "$jobs" -eq 1 ]; then
  k=0
  for i in "${selected[@]}"; do
    k=$((k + 1))
    tag=$(tag_of "$k")
    [ -t 1 ] && printf '%s %s ...\r' "$tag" "${names[$i]}"
    exec_suite "$i"
    [ -t 1 ] && printf '\033[K'
    count_suite "$i" "$tag"
    cat "$logs/.line.${names[$i]}"
    rm -f "$logs/.line.${names[$i]}"
  done
else
  # The order of starting: the longest in the last run first.
  declare -A last_secs=()
  if [ -f "$logs/durations.txt" ]; then
    while read -r secs name; do last_secs[$name]=$secs; done <"$logs/durations.txt"
  fi
  order=()
  while read -r _ _ k; do order+=("$k"); done < <(
    k=0
    for i in "${selected[@]}"; do
      n=${names[$i]}
      # unknown suites (new, or a first run) first, the heavy ones before the others
      if [ -n "${last_secs[$n]:-}" ]; then w=${last_secs[$n]}
      elif [[ ${marks[$i]} == *heavy* ]]; then w=1000000
      else w=999999; fi
      printf '%s %d %d\n' "$w" "$k" "$k"
      k=$((k + 1))
    done | sort -k1,1gr -k2,2n)
  declare -A pid_of=() started_tag=()
  running=() # places k (in selected) of the suites running now
  heavy_running=0
  halves=0 # the cores the running suites keep busy, in halves (share_of)
  share_of() { [[ $1 == *heavy* || $1 == *cpu* ]] && echo 2 || echo 1; }
  pending=("${order[@]}")
  status_line() {
    [ -t 1 ] || return 0
    local k list=""
    for k in "${running[@]}"; do list+=" ${names[${selected[$k]}]}"; done
    printf '\033[K[%s] running:%s\r' "$(elapsed)" "$list"
  }
  while [ ${#pending[@]} -gt 0 ] || [ ${#running[@]} -gt 0 ]; do
    # Start what may start: in the order above, at most $jobs at a time, one
    # heavy suite at a time, within the cores, an alone suite with nothing
    # else (once all the others are done).
    rest=()
    for k in "${pending[@]}"; do
      i=${selected[$k]}
      m=${marks[$i]}
      ok=1
      [ ${#running[@]} -lt "$jobs" ] || ok=0
      [[ $m == *heavy* && $heavy_running -ge $heavy_max ]] && ok=0
      # within the cores; a suite with nothing beside it always starts
      [ ${#running[@]} -gt 0 ] && [ $((halves + $(share_of "$m"))) -gt $((2 * cores)) ] && ok=0
      if [[ $m == *alone* ]]; then
        [ ${#running[@]} -eq 0 ] || ok=0
        for kk in "${pending[@]}"; do [[ ${marks[${selected[$kk]}]} == *alone* ]] || ok=0; done
      fi
      [ ${#running[@]} -gt 0 ] && [[ ${running[0]} == A* ]] && ok=0
      if [ "$ok" -eq 1 ]; then
        started_tag[$k]=$(tag_of $((k + 1)))
        exec_suite "$i" &
        pid_of[$k]=$!
        if [[ $m == *alone* ]]; then running+=("A$k"); else running+=("$k"); fi
        [[ $m == *heavy* ]] && heavy_running=$((heavy_running + 1))
        halves=$((halves + $(share_of "$m")))
      else
        rest+=("$k")
      fi
    done
    pending=("${rest[@]}")
    status_line
    wait -n
    still=()
    for r in "${running[@]}"; do
      k=${r#A}
      if [ -f "$logs/.rc.${names[${selected[$k]}]}" ] && ! kill -0 "${pid_of[$k]}" 2>/dev/null; then
        wait "${pid_of[$k]}" 2>/dev/null
        count_suite "${selected[$k]}" "${started_tag[$k]}"
        cat "$logs/.line.${names[${selected[$k]}]}"
        rm -f "$logs/.line.${names[${selected[$k]}]}"
        [[ ${marks[${selected[$k]}]} == *heavy* ]] && heavy_running=$((heavy_running - 1))
        halves=$((halves - $(share_of "${marks[${selected[$k]}]}")))
      elif ! kill -0 "${pid_of[$k]}" 2>/dev/null; then
        # ended without its result (killed): count it failed
        echo "1 0.0 0.0" >"$logs/.rc.${names[${selected[$k]}]}"
        still+=("$r")
      else
        still+=("$r")
      fi
    done
    running=("${still[@]}")
    [ -t 1 ] && printf '\033[K'
  done
fi

# Each suite's time, for -j's order next time (the suites not run keep theirs).
{
  printf '%s\n' "${durations[@]}"
  [ -f "$logs/durations.txt" ] && cat "$logs/durations.txt"
} | awk 'NF == 2 && !seen[$2]++' | sort -k2 >"$logs/durations.txt.new" &&
  mv "$logs/durations.txt.new" "$logs/durations.txt"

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
# Run by make test (MAKE_TEST_START, MAKE_TEST_BUILT: when it began and when
# its build was done, s since the epoch): its times, for make bench's row
# (tests/bench/bench_make_test.sh), in $logs/make_test.txt.
if [ -n "$make_test_start" ] && [ -n "$make_test_built" ]; then
  {
    echo "date $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "commit $(git rev-parse --short=12 HEAD 2>/dev/null || echo -)$( [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ] && echo +)"
    awk -v a="$make_test_start" -v b="$make_test_built" -v c="$EPOCHREALTIME" \
      'BEGIN { printf "build_s %.1f\nsuites_s %.1f\ntotal_s %.1f\n", b - a, c - b, c - a }'
    echo "passed $total_pass"
    echo "failed $total_fail"
    echo "suites ${#selected[@]}"
    echo "jobs $jobs"
    echo "cores $cores"
    echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
  } >"$logs/make_test.txt"
fi
[ "$total_fail" -eq 0 ]
