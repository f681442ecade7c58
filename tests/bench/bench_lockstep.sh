#!/usr/bin/env bash
# Lockstep speed: the simulated arm (nine nodes with physics on the simulated
# bus, build/opt/bin/jaco2-sim -c lockstep) run as fast as the machine goes,
# with and without the host (the telemetry daemon, `jaco2 telemetry --clock
# lockstep`, bringing the arm up and running its 100 Hz SYNC cycle) as a
# participant, in both modes: one process per node (and one for the bus), and
# --one-process (the nine nodes and the bus in one process). Prints simulated
# seconds per second of real time (x real time) and whether the runs with one
# seed wrote byte-identical bus logs: two runs of each mode, and the two modes
# against each other. The optimised builds, as `make run` runs them. Figures
# only, never pass/fail.
#
#   tests/bench/bench_lockstep.sh [SECONDS]    (simulated seconds, default 10)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh
S=${1:-10}
make --no-print-directory -s opt >/dev/null || { echo "bench_lockstep: make opt failed"; exit 1; }
. tests/tools/netns.sh
T=$(mktemp -d /tmp/bench_lockstep.XXXXXX)
trap 'rm -rf "$T"' EXIT

# One run in a network namespace of its own (LCM stays in it): DIR HOSTS
# [jaco2-sim OPTION]. Prints the wall time and the CPU time of every process
# of the run (user + system, from bash's `times`), in ms.
run() {
  mkdir -p "$1"
  netns_run bash -c '
    d=$1 hosts=$2 s=$3 mode=$4
    t0=$(date +%s%N)
    build/opt/bin/jaco2-sim -b sim:$d/bus -c lockstep -H $hosts -u $s -s 1 -L $d/bus.log $mode \
      >$d/sim.log 2>&1 & sp=$!
    if [ $hosts = 1 ]; then
      for _ in $(seq 400); do [ -S $d/bus ] && break; sleep 0.01; done
      build/opt/bin/jaco2 telemetry -b sim:$d/bus --clock lockstep -q >$d/daemon.log 2>&1 & dp=$!
    fi
    wait $sp; rc=$?
    t1=$(date +%s%N)
    [ $hosts = 1 ] && { kill $dp 2>/dev/null; wait $dp 2>/dev/null; }
    [ $rc = 0 ] || { echo "bench_lockstep: jaco2-sim exited $rc:" >&2; tail -5 $d/sim.log >&2; exit 1; }
    times >$d/times # (not in a pipe: a subshell has no children)
    cpu=$(tail -1 $d/times | awk "{ for (i = 1; i <= 2; i++) { split(\$i, a, /[ms]/); t += a[1] * 60 + a[2] } printf \"%d\", t * 1000 }")
    echo $(( (t1 - t0) / 1000000 )) $cpu
  ' run "$1" "$2" "$S" "${3:-}"
}

xrt() { awk -v s="$S" -v ms="$1" 'BEGIN { printf "%.2f", s * 1000 / ms }'; }

same_logs() { if cmp -s "$1/bus.log" "$2/bus.log"; then echo identical; else echo DIFFERENT; fi; }
best_of() { awk -v a="$1" -v b="$2" 'BEGIN { print (a > b ? a : b) }'; }

# Each mode: two runs with the host, one without. Sets x_best_MODE, x_n_MODE
# (wall time) and c_MODE (simulated time per CPU time with the host: the
# speed where the processes never wait for a CPU, which a loaded machine
# does not show in its wall time).
measure() {
  local m=$1 opt=$2 ms_a ms_b ms_n cpu_a cpu_b cpu_n
  read -r ms_a cpu_a < <(run "$T/$m.a" 1 "$opt") || exit 1
  read -r ms_b cpu_b < <(run "$T/$m.b" 1 "$opt") || exit 1
  read -r ms_n cpu_n < <(run "$T/$m.n" 0 "$opt") || exit 1
  [ -n "$ms_n" ] || exit 1
  local x_a x_b x_n
  x_a=$(xrt "$ms_a") x_b=$(xrt "$ms_b") x_n=$(xrt "$ms_n")
  echo "$m: nine nodes + host, $S s simulated: $ms_a ms and $ms_b ms of real time ($x_a x, $x_b x real time), CPU $cpu_a and $cpu_b ms"
  echo "$m:   the two bus logs ($(wc -l <"$T/$m.a/bus.log") frames, seed 1): $(same_logs "$T/$m.a" "$T/$m.b")"
  echo "$m: nine nodes alone,  $S s simulated: $ms_n ms of real time ($x_n x real time), CPU $cpu_n ms"
  eval "x_best_$m=$(best_of "$x_a" "$x_b") x_n_$m=$x_n c_$m=$(xrt "$(( cpu_a < cpu_b ? cpu_a : cpu_b ))")"
}
measure procs ""
measure one --one-process
same=identical
for p in "procs.a procs.b" "one.a one.b" "procs.a one.a" "procs.n one.n"; do
  set -- $p
  [ "$(same_logs "$T/$1" "$T/$2")" = identical ] || same=DIFFERENT
done
echo "bus logs of both modes, with and without the host: $same"
echo "machine load while measuring: $(cut -d' ' -f1-3 /proc/loadavg) (2 cores shared; lockstep speed follows it)"
echo "simulated time per CPU time with the host: one process ${c_one}x, a process per node ${c_procs}x"
bench_row "lockstep, nine nodes with physics + host (x real time)" ">= 20x, logs identical" \
  "${x_best_one}x one process (${c_one}x of CPU time), logs $same" \
  "a process per node ${x_best_procs}x (${c_procs}x of CPU); nine nodes alone ${x_n_one}x (${x_n_procs}x)" \
  "$(goal_ratio "$x_best_one" 20 ge)"
