#!/usr/bin/env bash
# make bench: runs every tests/bench/bench_*.sh in order, then prints one
# table of the figures they measured -- figure, goal, measured, the peer or
# limit measured in the same run, and the ratio to the goal (>= 1: met) --
# and writes it to build/bench/table.md. Benchmarks print figures (as ratios
# against a peer or limit measured in the same run where they can); they
# never fail because a machine is slow.
#
#   tests/bench/run.sh [--doc] [BENCH ...]   (BENCH: a name such as bench_fk)
#
# --doc also puts the table, with the machine it ran on, into
# docs/performance.md between its "bench-table" markers.
set -u
cd "$(dirname "$0")/../.."
doc=0
names=()
for a in "$@"; do
  case $a in
    --doc) doc=1 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    bench_*) [ -f "tests/bench/$a.sh" ] || { echo "bench: no tests/bench/$a.sh (see ls tests/bench)"; exit 2; }
             names+=("tests/bench/$a.sh") ;;
    *) echo "bench: unknown argument '$a' (--doc, or bench names such as bench_fk)"; exit 2 ;;
  esac
done
if [ "$doc" = 1 ] && [ ${#names[@]} -gt 0 ]; then
  echo "bench: --doc puts the whole table into docs/performance.md: run it without bench names"; exit 2
fi
shopt -s nullglob
[ ${#names[@]} -eq 0 ] && names=(tests/bench/bench_*.sh)
mkdir -p build/bench
export BENCH_ROWS=build/bench/rows.tsv
: >"$BENCH_ROWS"
status=0
for b in "${names[@]}"; do
  echo "== $(basename "$b" .sh)"
  bash "$b" || { echo "bench: $b exited with status $?"; status=1; }
done

machine="$(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1), \
$(awk '/MemTotal/ { printf "%.0f GiB", $2 / 1048576 }' /proc/meminfo), \
$(. /etc/os-release 2>/dev/null && echo "$PRETTY_NAME"), load $(cut -d' ' -f1-3 /proc/loadavg) at the end"
{
  echo "| figure | goal | measured | peer or limit (same run) | ratio to goal |"
  echo "|---|---|---|---|---|"
  awk -F'\t' '{ printf "| %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5 }' "$BENCH_ROWS"
  echo
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $machine (\`make bench\`; ratio >= 1: the goal is met)."
} >build/bench/table.md
echo
echo "== the table (build/bench/table.md)"
cat build/bench/table.md
if [ "$doc" = 1 ]; then
  python3 - build/bench/table.md docs/performance.md <<'PY' || status=1
import sys
table, doc = sys.argv[1], sys.argv[2]
begin, end = "<!-- bench-table begin -->", "<!-- bench-table end -->"
text = open(doc, encoding="utf-8").read()
if begin not in text or end not in text:
    sys.exit(f"bench: {doc} has no {begin} ... {end} markers to put the table between")
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
body = open(table, encoding="utf-8").read()
open(doc, "w", encoding="utf-8").write(f"{head}{begin}\n{body}{end}{tail}")
print(f"bench: the table is in {doc}")
PY
fi
exit $status
