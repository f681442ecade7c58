#!/usr/bin/env bash
# Lockstep speed: the simulated arm (nine node processes with physics on the
# simulated bus, build/opt/bin/jaco2-sim -c lockstep) run as fast as the
# machine goes, with and without the host (the telemetry daemon, `jaco2
# telemetry --clock lockstep`, bringing the arm up and running its 100 Hz
# SYNC cycle) as a participant. Prints simulated seconds per second of real
# time (x real time) and whether two runs with one seed wrote byte-identical
# bus logs. The optimised builds, as `make run` runs them. Figures only, never
# pass/fail.
#
#   tests/bench/bench_lockstep.sh [SECONDS]    (simulated seconds, default 10)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
S=${1:-10}
make --no-print-directory -s opt >/dev/null || { echo "bench_lockstep: make opt failed"; exit 1; }
command -v unshare >/dev/null || { echo "bench_lockstep: unshare (util-linux) needed for a private network namespace"; exit 1; }
T=$(mktemp -d /tmp/bench_lockstep.XXXXXX)
trap 'rm -rf "$T"' EXIT

# One run in a network namespace of its own (LCM stays in it): DIR HOSTS.
# Prints the wall time in ms.
run() {
  mkdir -p "$1"
  unshare -rn bash -c '
    ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 1
    d=$1 hosts=$2 s=$3
    t0=$(date +%s%N)
    build/opt/bin/jaco2-sim -b sim:$d/bus -c lockstep -H $hosts -u $s -s 1 -L $d/bus.log \
      >$d/sim.log 2>&1 & sp=$!
    if [ $hosts = 1 ]; then
      for _ in $(seq 400); do [ -S $d/bus ] && break; sleep 0.01; done
      build/opt/bin/jaco2 telemetry -b sim:$d/bus --clock lockstep -q \
        --lcm-url "udpm://239.255.76.67:7667?ttl=0" >$d/daemon.log 2>&1 & dp=$!
    fi
    wait $sp; rc=$?
    t1=$(date +%s%N)
    [ $hosts = 1 ] && { kill $dp 2>/dev/null; wait $dp 2>/dev/null; }
    [ $rc = 0 ] || { echo "bench_lockstep: jaco2-sim exited $rc:" >&2; tail -5 $d/sim.log >&2; exit 1; }
    echo $(( (t1 - t0) / 1000000 ))
  ' run "$1" "$2" "$S"
}

xrt() { awk -v s="$S" -v ms="$1" 'BEGIN { printf "%.2f", s * 1000 / ms }'; }

ms_a=$(run "$T/a" 1) || exit 1
ms_b=$(run "$T/b" 1) || exit 1
ms_n=$(run "$T/n" 0) || exit 1
frames=$(wc -l <"$T/a/bus.log")
if cmp -s "$T/a/bus.log" "$T/b/bus.log"; then same=identical; else same=DIFFERENT; fi
x_a=$(xrt "$ms_a") x_b=$(xrt "$ms_b") x_n=$(xrt "$ms_n")
echo "nine nodes + host, $S s simulated: $ms_a ms and $ms_b ms of real time ($x_a x, $x_b x real time)"
echo "  the two bus logs ($frames frames, seed 1): $same"
echo "nine nodes alone,  $S s simulated: $ms_n ms of real time ($x_n x real time)"
echo "machine load while measuring: $(cut -d' ' -f1-3 /proc/loadavg) (2 cores shared; lockstep speed follows it)"
best=$(awk -v a="$x_a" -v b="$x_b" 'BEGIN { print (a > b ? a : b) }')
bench_row "lockstep, nine nodes with physics + host (x real time)" ">= 20x, logs identical" \
  "${best}x, logs $same" "nine nodes alone ${x_n}x" "$(goal_ratio "$best" 20 ge)"
