#!/usr/bin/env bash
# What an idle arm costs: the simulated arm in real time (build/opt/bin/
# jaco2-sim, nine node processes at 1 kHz on the simulated bus, no host, so
# nothing but their own ticks wakes them) for SECONDS; the CPU time of each
# node process, of the bus and of the launcher over the last SECONDS - 2
# (after start-up), as a percentage of one core: the time on a CPU the
# scheduler counts in /proc/PID/schedstat (ns), where the kernel has it, else
# utime + stime of /proc/PID/stat (clock ticks: sampled at the timer tick,
# which misses a process that runs for microseconds between ticks). The
# optimised builds, as `make run` runs them. Figures only, never pass/fail.
#
#   tests/bench/bench_idle.sh [SECONDS]    (default 12)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
S=${1:-12}
[ "$S" -ge 4 ] 2>/dev/null || { echo "bench_idle: SECONDS must be a whole number >= 4 (got '$S')"; exit 2; }
make --no-print-directory -s opt >/dev/null || { echo "bench_idle: make opt failed"; exit 1; }
T=$(mktemp -d /tmp/bench_idle.XXXXXX)
sim=
trap '[ -n "$sim" ] && kill "$sim" 2>/dev/null; wait 2>/dev/null; rm -rf "$T"' EXIT
# Units of cputime() per second: ns from schedstat, else clock ticks.
if [ -r /proc/self/schedstat ]; then hz=1000000000; res="schedstat, ns"
else hz=$(getconf CLK_TCK); res="clock tick $((1000 / hz)) ms"; fi

build/opt/bin/jaco2-sim -b "sim:$T/bus" -u $((S + 1)) >"$T/sim.log" 2>&1 &
sim=$!
sleep 2
# CPU time of a process so far, in units of hz: the first field of schedstat
# (ns on a CPU), else utime + stime (fields 14, 15 of stat, clock ticks).
ticks() {
  if [ "$hz" = 1000000000 ]; then awk '{ printf "%.0f\n", $1 }' "/proc/$1/schedstat" 2>/dev/null || echo 0
  else awk '{ print $14 + $15 }' "/proc/$1/stat" 2>/dev/null || echo 0; fi
}
name() { tr '\0' ' ' <"/proc/$1/cmdline" 2>/dev/null | awk '{ n = $1; sub(".*/", "", n); print n }'; }
pids=("$sim" $(pgrep -P "$sim"))
declare -A t0 nm
for p in "${pids[@]}"; do t0[$p]=$(ticks "$p"); nm[$p]=$(name "$p"); done
w0=$(date +%s%N)
sleep $((S - 2))
w1=$(date +%s%N)
declare -A pct
for p in "${pids[@]}"; do
  pct[$p]=$(awk -v a="${t0[$p]}" -v b="$(ticks "$p")" -v hz="$hz" -v w0="$w0" -v w1="$w1" \
    'BEGIN { printf "%.2f", 100 * (b - a) / hz / ((w1 - w0) / 1e9) }')
done
wait "$sim"; sim=
nodes=0 sum=0 worst=0
for p in "${pids[@]}"; do
  printf '%-16s pid %-7s %6s %% of a core\n' "${nm[$p]}" "$p" "${pct[$p]}"
  if [ "${nm[$p]}" = jaco2-sim-node ]; then
    nodes=$((nodes + 1))
    sum=$(awk -v a="$sum" -v b="${pct[$p]}" 'BEGIN { print a + b }')
    worst=$(awk -v a="$worst" -v b="${pct[$p]}" 'BEGIN { print (b > a ? b : a) }')
  fi
done
[ "$nodes" = 9 ] || { echo "bench_idle: found $nodes node processes, not 9"; sed 's/^/  | /' "$T/sim.log" | tail -5; exit 1; }
echo "nine nodes: $sum % of a core together, the busiest $worst % ($res; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
bench_row "a node process idling at 1 kHz (% of a core, the busiest of nine)" "<= 0.5 %" "$worst %" \
  "nine together $sum %" "$(goal_ratio "$worst" 0.5 le)"
