#!/usr/bin/env bash
# Cost of the CANopen layer per control tick of one node in cyclic
# synchronous position at 1 kHz (SYNC + RPDO in, synchronous TPDOs out every
# tick): instructions inside co_402_process (the whole node: CANopen + the core)
# against those inside fw_actuator_tick (the core alone), counted by
# valgrind --tool=callgrind in the same run. A figure, never pass/fail.
#
#   tests/bench/bench_canopen.sh [TICKS]     (default 20000 = 20 s of control)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
N=${1:-20000}
BIN=build/bin/co_tick_bench
command -v valgrind >/dev/null || { echo "bench_canopen: valgrind not installed (apt-get install valgrind)"; exit 1; }
make --no-print-directory -s "$BIN" || exit 1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ir_of() {
  valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1" --toggle-collect="$1" \
    "$BIN" "$N" >"$out/log.$1" 2>&1 || { cat "$out/log.$1" >&2; return 1; }
  awk '/^summary:/ { print $2 }' "$out/cg.$1"
}
node=$(ir_of co_402_process) || exit 1
core=$(ir_of fw_actuator_tick) || exit 1
awk -v a="$node" -v c="$core" -v n="$N" 'BEGIN {
  printf "node tick (CANopen + core): %7.0f instructions per tick\n", a / n
  printf "core tick alone:            %7.0f instructions per tick\n", c / n
  printf "CANopen layer:              %7.0f instructions per tick (%.2f x the core tick)\n", (a - c) / n, (a - c) / c
}'
grep -h "frames sent" "$out/log.co_402_process"
echo "(over $N ticks; build/bin/co_tick_bench, valgrind $(valgrind --version | sed 's/valgrind-//'))"
n_node=$(( node / N )) n_core=$(( core / N ))
bench_row "node tick, CANopen + core, 1 kHz CSP (instructions)" "<= 1500" "$n_node" \
  "core alone $n_core" "$(goal_ratio "$n_node" 1500 le)"
bench_row "core tick inside the node tick (instructions)" "<= 500" "$n_core" \
  "node tick $n_node" "$(goal_ratio "$n_core" 500 le)"
