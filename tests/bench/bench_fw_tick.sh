#!/usr/bin/env bash
# Cost of one control tick of the firmware core, per actuator type:
# instructions per tick counted by valgrind --tool=callgrind, collecting only
# inside fw_actuator_tick (the core built at -O2 without sanitizers,
# build/bin/fw_tick_bench). The reference measured in the same run is one
# memcpy of an actuator instance (ref_copy); the ratio says how many such
# copies one tick costs. A figure, never pass/fail.
#
#   tests/bench/bench_fw_tick.sh [TICKS]     (default 20000 = 20 s of control)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
N=${1:-20000}
BIN=build/bin/fw_tick_bench
command -v valgrind >/dev/null || { echo "bench_fw_tick: valgrind not installed (apt-get install valgrind)"; exit 1; }
make --no-print-directory -s "$BIN" || exit 1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# Instructions collected inside function $2 for "$BIN $1 $N".
ir_of() {
  valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1" --toggle-collect="$2" \
    "$BIN" "$1" "$N" >"$out/log.$1" 2>&1 || { cat "$out/log.$1" >&2; return 1; }
  awk '/^summary:/ { print $2 }' "$out/cg.$1"
}

ref=$(ir_of copy ref_copy) || exit 1
ref_per=$(awk -v a="$ref" -v n="$N" 'BEGIN { printf "%.1f", a / n }')
printf 'reference: memcpy of one fw_actuator_t: %s instructions\n' "$ref_per"
for t in big small finger; do
  ir=$(ir_of "$t" fw_actuator_tick) || exit 1
  awk -v a="$ir" -v n="$N" -v r="$ref" -v t="$t" \
    'BEGIN { printf "%-6s  %7.0f instructions per tick  (%5.1f x the reference)  over %d ticks\n", t, a / n, a / r, n }'
  bench_row "core tick, PP moves on the reference plant, $t (instructions)" "-" "$(( ir / N ))" \
    "memcpy of an instance $ref_per" "-"
done
echo "(at ${FW_TICK_HZ:-1000} Hz; build/bin/fw_tick_bench, valgrind $(valgrind --version | sed 's/valgrind-//'))"
