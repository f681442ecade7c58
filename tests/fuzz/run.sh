#!/usr/bin/env bash
# make fuzz: runs each libFuzzer harness (build/fuzz/fuzz_NAME, built by
# `make fuzz-build`) for a set time or a set number of executions, starting
# from its checked-in corpus
# (tests/fuzz/corpus/NAME; what it learns goes to build/fuzz/work/NAME, the
# checked-in corpus is left as it is unless --ledger), and prints one line per harness:
# executions, executions per second (of wall time, and of the CPU time the
# harness got: on a shared machine the second is the one to compare),
# coverage (edges, features), corpus size and findings (crashes, sanitizer reports, leaks, time-outs; each kept in
# build/fuzz/findings/NAME/), then from the ledger (tests/fuzz/ledger.tsv) the
# executions counted so far, the open findings and whether the goal (50 M
# executions, no open finding) is met. Exits 1 when anything was found.
#
#   tests/fuzz/run.sh [-t SECONDS] [-n EXECS] [--until TIME] [--ledger] [--idle] [NAME ...]
#                      (default 60 s each, every harness; -n: EXECS executions
#                      each, however long they take, e.g. -n 50000000; -n and
#                      -t together: whichever comes first)
#     --until   TIME (UTC, as date -d reads it: 18:25) the run ends by: each
#               harness gets at most an equal share of the time left for it
#               and those after it (less 60 s for its merge with --ledger),
#               so that one that ends early (-n) leaves its time to the rest
#     --ledger  (FUZZ_LEDGER=1) merge what the run learned into the checked-in
#               corpus (libFuzzer -merge=1) and append a line per harness to
#               tests/fuzz/ledger.tsv (tests/fuzz/README.md, "The ledger")
#     --idle    (FUZZ_IDLE=1) the harnesses on idle CPU only: chrt --idle 0,
#               nice 19; time-outs of 600 s (of wall time) instead of 60
#   FUZZ_SECONDS=600 make fuzz
#   FUZZ_RUNS=50000000 make fuzz
#   FUZZ_LEDGER=1 FUZZ_IDLE=1 FUZZ_SECONDS=3600 make fuzz
#
# A finding, once fixed, goes to tests/fuzz/findings/NAME/ so that `make test`
# replays it (tests/fuzz/README.md).
set -u
cd "$(dirname "$0")/../.."
secs=${FUZZ_SECONDS:-60}
runs=${FUZZ_RUNS:-}
t_given= until= end=
ledger=${FUZZ_LEDGER:-} idle=${FUZZ_IDLE:-}
[ "$ledger" = 0 ] && ledger=
[ "$idle" = 0 ] && idle=
names=()
while [ $# -gt 0 ]; do
  case $1 in
    -t) [ $# -ge 2 ] || { echo "fuzz: -t needs a number of seconds"; exit 2; }; secs=$2; t_given=1; shift 2 ;;
    -n) [ $# -ge 2 ] || { echo "fuzz: -n needs a number of executions"; exit 2; }; runs=$2; shift 2 ;;
    --until) [ $# -ge 2 ] || { echo "fuzz: --until needs a time (UTC, e.g. 18:25)"; exit 2; }; until=$2; shift 2 ;;
    --ledger) ledger=1; shift ;;
    --idle) idle=1; shift ;;
    -h|--help) sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz: unknown option '$1' (-t SECONDS, -n EXECS, --until TIME, --ledger, --idle, harness names)"; exit 2 ;;
    *) names+=("$1"); shift ;;
  esac
done
[[ $secs =~ ^[0-9]+$ ]] && [ "$secs" -ge 1 ] || { echo "fuzz: SECONDS must be a whole number >= 1 (got '$secs')"; exit 2; }
limit=() what= tmax=
if [ -n "$runs" ]; then
  [[ $runs =~ ^[0-9]+$ ]] && [ "$runs" -ge 1 ] ||
    { echo "fuzz: EXECS (-n, FUZZ_RUNS) must be a whole number >= 1 (got '$runs')"; exit 2; }
  limit=(-runs="$runs") what="$runs executions"
fi
# a time limit: -t's (the default's when neither -n nor --until is given)
if [ -n "$t_given" ] || { [ -z "$runs" ] && [ -z "$until" ]; }; then
  tmax=$secs what="${what:+$what or }$secs s"
fi
if [ -n "$until" ]; then
  end=$(date -u -d "$until" +%s 2>/dev/null) || { echo "fuzz: --until '$until' is not a time date -d reads"; exit 2; }
  [ "$end" -gt "$(date +%s)" ] || { echo "fuzz: --until '$until' ($(date -u -d "@$end" +%H:%M:%S) UTC) is past"; exit 2; }
  what="${what:+$what per harness, }all until $(date -u -d "@$end" +%H:%M:%S) UTC"
fi
if [ ${#names[@]} -eq 0 ]; then
  for b in build/fuzz/fuzz_*; do [ -x "$b" ] && [ -f "$b" ] && names+=("${b##*/fuzz_}"); done
fi
[ ${#names[@]} -gt 0 ] || { echo "fuzz: no harness built: run make fuzz-build (or make fuzz)"; exit 2; }
# -timeout and -report_slow_units are of wall time: at nice 19 on a loaded
# machine an input of a few milliseconds once waited 10 s for the CPU and was
# reported as a time-out (or kept as a slow unit among the findings); on idle
# CPU only (--idle) a harness may get none for minutes while others run
tmo=60 pre=()
[ -n "$idle" ] && tmo=600 pre=(chrt --idle 0 nice -n 19)
# The kernel shares the CPU between sessions (autogroups) before a task's
# policy counts: harnesses under chrt --idle in a session of their own still
# took one of two cores from a compilation in another (two g++ at once: 43 s
# each, against 19). With --idle, in a session without a terminal (setsid, as
# in tests/fuzz/README.md), run.sh puts its session's group at nice 19 too,
# and back at its exit; in a terminal's session it leaves the group alone,
# since that would slow the terminal's other work, and says so.
if [ -n "$idle" ] && [ -w /proc/self/autogroup ]; then
  if [ "$(ps -o tty= -p $$ | tr -d ' ')" = "?" ]; then
    ag_was=$(sed -n 's/.* nice *//p' /proc/self/autogroup)
    if echo 19 >/proc/self/autogroup; then
      trap 'echo "${ag_was:-0}" >/proc/self/autogroup 2>/dev/null' EXIT
    else
      echo "fuzz: --idle: could not put this session's CPU group at nice 19 (/proc/self/autogroup)"
    fi
  else
    echo "fuzz: --idle: in a terminal's session the harnesses compete with its other work as an equal (the kernel's autogroups); start run.sh with setsid for idle CPU only"
  fi
fi
LEDGER=${FUZZ_LEDGER_FILE:-tests/fuzz/ledger.tsv}
ledger_py() { python3 tests/fuzz/ledger.py "$@"; }
if [ -n "$ledger" ]; then
  head=$(git rev-parse --short=12 HEAD 2>/dev/null) ||
    { echo "fuzz: --ledger needs a git checkout (each line names its commit)"; exit 2; }
  ledger_py check "$LEDGER" >/dev/null || exit 2
fi
found_any=0 appended=0
row='%-8s %12s %10s %10s %8s %8s %8s %9s %14s %5s %6s\n'
printf "$row" harness execs execs/s execs/cpu-s edges features corpus findings counted open goal
left=${#names[@]} reserve=0
[ -n "$ledger" ] && reserve=60 # for a merge, of seconds on idle CPU
for n in "${names[@]}"; do
  bin=build/fuzz/fuzz_$n
  [ -x "$bin" ] || { echo "fuzz: no $bin (harnesses: ls tests/fuzz/fuzz_*; make fuzz-build)"; exit 2; }
  work=build/fuzz/work/$n art=build/fuzz/findings/$n/ log=build/fuzz/$n.log
  corpus=tests/fuzz/corpus/$n
  mkdir -p "$work" "$art" "$corpus"
  # one run of a harness at a time (in this tree): two from the same corpus
  # would both claim to continue it
  exec {lock}>"build/fuzz/$n.lock"
  flock -n "$lock" || { echo "fuzz: $n is being fuzzed by another run.sh in this tree (build/fuzz/$n.lock)"; exit 2; }
  if [ -n "$ledger" ]; then
    src=$(ls tests/fuzz/fuzz_"$n".c tests/fuzz/fuzz_"$n".cpp 2>/dev/null | head -1)
    [ -n "$src" ] || { echo "fuzz: --ledger: no tests/fuzz/fuzz_$n.c or .cpp (the harness's source)"; exit 2; }
    start=$(ledger_py digest "$corpus") || exit 2
  fi
  lim=("${limit[@]}") t=$tmax
  if [ -n "$end" ]; then
    share=$(( (end - $(date +%s)) / left - reserve ))
    [ "$share" -ge 10 ] || { echo "fuzz: $n and after it: not run, under 10 s each left before --until $until"; break; }
    [ -z "$t" ] || [ "$share" -lt "$t" ] && t=$share
  fi
  [ -n "$t" ] && lim+=(-max_total_time="$t")
  left=$((left - 1))
  before=$(find "$art" -type f | sort)
  TIMEFORMAT='%U %S'
  { time "${pre[@]}" "$bin" "${lim[@]}" -print_final_stats=1 -artifact_prefix="$art" -timeout=$tmo \
    -report_slow_units=$tmo -rss_limit_mb=2048 "$work" "$corpus" >"$log" 2>&1; } 2>"$log.cpu"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  # a crash ends the run before the final stats: its last status line then
  [ -n "$execs" ] || execs=$(grep -aoE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  cpu_rate=$(awk -v e="${execs:-0}" '{ c = $1 + $2; if (c > 0) printf "%d", e / c; else print "?" }' "$log.cpu")
  cov=$(grep -aoE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+' "$log" | tail -1)
  edges=$(awk '{ print $2 }' <<<"$cov") feat=$(awk '{ print $4 }' <<<"$cov") corp=$(awk '{ print $6 }' <<<"$cov")
  new=$(comm -13 <(echo "$before") <(find "$art" -type f | sort) | grep -v '^$')
  found=$(grep -c . <<<"$new")
  [ "$found" -gt 0 ] && found_any=1
  if [ -n "$ledger" ]; then
    # what the run learned into the checked-in corpus: only the inputs that
    # add coverage to it (libFuzzer keeps the corpus's own files)
    if "${pre[@]}" "$bin" -merge=1 -timeout=$tmo -rss_limit_mb=2048 "$corpus" "$work" >"$log.merge" 2>&1; then
      commit=$head
      [ -n "$(git status --porcelain --untracked-files=no -- . ":!$corpus" ":!$LEDGER" 2>/dev/null)" ] &&
        commit=$head+
      ids=$(if [ -n "$new" ]; then sha1sum $new | awk '{ print $1 }' | sort -u | paste -sd,; fi)
      ledger_py append "$LEDGER" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$commit" "$n" \
        "$(git hash-object "$src" | cut -c1-12)" "${execs:-0}" "$(awk '{ printf "%.1f", $1 + $2 }' "$log.cpu")" \
        "$found" "${edges:-0}" "${feat:-0}" "$start" "$(ledger_py digest "$corpus")" \
        "$(find "$corpus" -type f | wc -l)" "${ids:--}" || exit 2
      appended=$((appended + 1))
    else
      echo "    $n: merging into $corpus failed, the run is not in the ledger:"
      tail -3 "$log.merge" | sed 's/^/    | /'
      found_any=1
    fi
  fi
  read -r counted open goal < <(ledger_py total "$LEDGER" "$n") || exit 2
  printf "$row" "$n" "${execs:-?}" "${rate:-?}" "${cpu_rate:-?}" "${edges:-?}" "${feat:-?}" "${corp:-?}" \
    "$found" "$counted" "$open" "$goal"
  if [ "$found" -gt 0 ]; then
    grep -a -m3 -E 'ERROR|runtime error|SUMMARY' "$log" | sed 's/^/    | /'
    echo "    findings in $art (reproduce: $bin FILE; log $log)"
  fi
  exec {lock}>&-
done
if [ -n "$ledger" ]; then
  inl="in $LEDGER: +$appended, what they learned merged into tests/fuzz/corpus/"
else
  inl="counted, open, goal: $LEDGER without this run (--ledger adds it)"
fi
[ -n "$end" ] || what="$what per harness"
echo "($what${idle:+, on idle CPU}; $inl; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
exit $found_any
