#!/usr/bin/env bash
# make test's wall time on this machine (issue 11: <= 10 min, the same
# suites): not run here -- a whole make test is ten minutes of both cores --
# but read from the record the last `make test` of this tree wrote
# (build/test-logs/make_test.txt: tests/run_suites.sh, given make test's start
# and the end of its build), with that run's date, commit, counts and load.
# A row that says so when there is no record, or when that run failed.
# For a fresh clone's figure: git clone . /tmp/cc && cd /tmp/cc && make test,
# then tests/bench/bench_make_test.sh /tmp/cc/build/test-logs/make_test.txt.
#
#   tests/bench/bench_make_test.sh [RECORD]
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
rec=${1:-build/test-logs/make_test.txt}
figure="make test on this machine, the same suites (wall, s)"
GOAL_S=600   # issue 11: make test within 10 minutes
goal="<= $GOAL_S s"
if [ ! -f "$rec" ]; then
  echo "bench_make_test: no $rec: run make test first (it writes the record)"
  bench_row "$figure" "$goal" "not measured: no make test record ($rec)" "-" "-"
  exit 0
fi
val() { awk -v k="$1" '$1 == k { $1 = ""; sub(/^ /, ""); print; exit }' "$rec"; }
total=$(val total_s) build=$(val build_s) suites=$(val suites_s)
passed=$(val passed) failed=$(val failed) n=$(val suites)
case $total in '' | *[!0-9.]*)
  echo "bench_make_test: $rec has no total_s line: a record of another version? run make test again"
  bench_row "$figure" "$goal" "not measured: $rec unreadable" "-" "-"
  exit 0 ;;
esac
echo "bench_make_test: $rec: $(tr '\n' ' ' <"$rec")"
if [ "${failed:-1}" != 0 ]; then
  ratio=-
  what="$total s, but $failed failed: not a figure for the goal"
else
  ratio=$(goal_ratio "$total" "$GOAL_S" le)
  what="$total s (build $build s, suites $suites s; $passed passed in $n suites)"
fi
bench_row "$figure" "$goal" "$what" "the last make test of this tree: $(val date), commit $(val commit), $(val jobs) at a time on $(val cores) cores, load $(val load) at its end" "$ratio"
