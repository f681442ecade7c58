#!/usr/bin/env bash
# make fuzz: runs each libFuzzer harness (build/fuzz/fuzz_NAME, built by
# `make fuzz-build`) for a set time or a set number of executions, starting
# from its checked-in corpus
# (tests/fuzz/corpus/NAME; what it learns goes to build/fuzz/work/NAME, the
# checked-in corpus is left as it is), and prints one line per harness:
# executions, executions per second (of wall time, and of the CPU time the
# harness got: on a shared machine the second is the one to compare),
# coverage (edges, features), corpus size and findings (crashes, sanitizer reports, leaks, time-outs; each kept in
# build/fuzz/findings/NAME/). Exits 1 when anything was found.
#
#   tests/fuzz/run.sh [-t SECONDS] [-n EXECS] [NAME ...]
#                      (default 60 s each, every harness; -n: EXECS executions
#                      each, however long they take, e.g. -n 50000000; -n and
#                      -t together: whichever comes first)
#   FUZZ_SECONDS=600 make fuzz
#   FUZZ_RUNS=50000000 make fuzz
#
# A finding, once fixed, goes to tests/fuzz/findings/NAME/ so that `make test`
# replays it (tests/fuzz/README.md).
set -u
cd "$(dirname "$0")/../.."
secs=${FUZZ_SECONDS:-60}
runs=${FUZZ_RUNS:-}
t_given=
names=()
while [ $# -gt 0 ]; do
  case $1 in
    -t) [ $# -ge 2 ] || { echo "fuzz: -t needs a number of seconds"; exit 2; }; secs=$2; t_given=1; shift 2 ;;
    -n) [ $# -ge 2 ] || { echo "fuzz: -n needs a number of executions"; exit 2; }; runs=$2; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz: unknown option '$1' (-t SECONDS, -n EXECS, harness names)"; exit 2 ;;
    *) names+=("$1"); shift ;;
  esac
done
[[ $secs =~ ^[0-9]+$ ]] && [ "$secs" -ge 1 ] || { echo "fuzz: SECONDS must be a whole number >= 1 (got '$secs')"; exit 2; }
if [ -n "$runs" ]; then
  [[ $runs =~ ^[0-9]+$ ]] && [ "$runs" -ge 1 ] ||
    { echo "fuzz: EXECS (-n, FUZZ_RUNS) must be a whole number >= 1 (got '$runs')"; exit 2; }
  limit=(-runs="$runs") what="$runs executions"
  [ -n "$t_given" ] && limit+=(-max_total_time="$secs") what="$what or $secs s"
else
  limit=(-max_total_time="$secs") what="$secs s"
fi
if [ ${#names[@]} -eq 0 ]; then
  for b in build/fuzz/fuzz_*; do [ -x "$b" ] && [ -f "$b" ] && names+=("${b##*/fuzz_}"); done
fi
[ ${#names[@]} -gt 0 ] || { echo "fuzz: no harness built: run make fuzz-build (or make fuzz)"; exit 2; }
# -timeout and -report_slow_units are of wall time: at nice 19 on a loaded
# machine an input of a few milliseconds once waited 10 s for the CPU and was
# reported as a time-out (or kept as a slow unit among the findings)
found_any=0
printf '%-8s %12s %10s %10s %8s %8s %8s %9s\n' harness execs execs/s execs/cpu-s edges features \
  corpus findings
for n in "${names[@]}"; do
  bin=build/fuzz/fuzz_$n
  [ -x "$bin" ] || { echo "fuzz: no $bin (harnesses: ls tests/fuzz/fuzz_*; make fuzz-build)"; exit 2; }
  work=build/fuzz/work/$n art=build/fuzz/findings/$n/ log=build/fuzz/$n.log
  mkdir -p "$work" "$art" "tests/fuzz/corpus/$n"
  before=$(find "$art" -type f | wc -l)
  TIMEFORMAT='%U %S'
  { time "$bin" "${limit[@]}" -print_final_stats=1 -artifact_prefix="$art" -timeout=60 -report_slow_units=60 \
    -rss_limit_mb=2048 "$work" "tests/fuzz/corpus/$n" >"$log" 2>&1; } 2>"$log.cpu"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  cpu_rate=$(awk -v e="${execs:-0}" '{ c = $1 + $2; if (c > 0) printf "%d", e / c; else print "?" }' "$log.cpu")
  cov=$(grep -aoE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+' "$log" | tail -1)
  edges=$(awk '{ print $2 }' <<<"$cov") feat=$(awk '{ print $4 }' <<<"$cov") corp=$(awk '{ print $6 }' <<<"$cov")
  found=$(( $(find "$art" -type f | wc -l) - before ))
  [ "$found" -gt 0 ] && found_any=1
  printf '%-8s %12s %10s %10s %8s %8s %8s %9s\n' "$n" "${execs:-?}" "${rate:-?}" "${cpu_rate:-?}" \
    "${edges:-?}" "${feat:-?}" "${corp:-?}" "$found"
  if [ "$found" -gt 0 ]; then
    grep -a -m3 -E 'ERROR|runtime error|SUMMARY' "$log" | sed 's/^/    | /'
    echo "    findings in $art (reproduce: $bin FILE; log $log)"
  fi
done
echo "($what per harness; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
exit $found_any
