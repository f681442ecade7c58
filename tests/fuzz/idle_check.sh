#!/usr/bin/env bash
# What a campaign on idle CPU (run.sh --idle) costs the rest of the machine:
# harnesses fuzzed by `tests/fuzz/run.sh --idle` (default two: one per core), stopped
# and let run in turn (SIGSTOP, SIGCONT) while a probe at normal priority
# measures, ROUNDS times each way:
#   - wake-ups: 2 500 sleeps of 1 ms, how late each woke (median, 99th
#     percentile) and its wait on the run queue per time slice
#     (/proc/self/schedstat), what a real-time loop of the project sees;
#   - CPU-bound work: the CPU time of a fixed loop (what a benchmark sees);
#   - the machine's steal time meanwhile (/proc/stat: time a virtual
#     machine's CPUs were ready but its host ran something else).
# Figures only, never pass/fail: other load on the machine moves them more
# than anything; compare the two columns of the same run.
#
#   tests/fuzz/idle_check.sh [ROUNDS [NAME ...]]   (default 6, node master; after make fuzz-build)
set -u
cd "$(dirname "$0")/../.."
R=${1:-6}
[[ $R =~ ^[0-9]+$ ]] && [ "$R" -ge 1 ] || { echo "idle_check: ROUNDS must be a whole number >= 1 (got '$R')"; exit 2; }
shift $(($# > 0 ? 1 : 0))
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(node master)
for n in "${names[@]}"; do
  [ -x "build/fuzz/fuzz_$n" ] || { echo "idle_check: no build/fuzz/fuzz_$n (make fuzz-build)"; exit 2; }
done
T=$(mktemp -d /tmp/idle_check.XXXXXX)
runs=() fz=()
cleanup() {
  [ ${#fz[@]} -gt 0 ] && kill -CONT "${fz[@]}" 2>/dev/null
  [ ${#fz[@]} -gt 0 ] && kill "${fz[@]}" 2>/dev/null
  wait 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
secs=$((R * 30 + 60))
for n in "${names[@]}"; do
  tests/fuzz/run.sh --idle -t "$secs" "$n" >"$T/$n.out" 2>&1 &
  runs+=($!)
done
# the harness processes themselves (run.sh's children), once they run
for i in "${!names[@]}"; do
  n=${names[$i]} p=
  for _ in $(seq 100); do p=$(pgrep -P "${runs[$i]}" -x "fuzz_$n") && break; sleep 0.1; done
  [ -n "$p" ] || { echo "idle_check: fuzz_$n did not start:"; cat "$T/$n.out"; exit 1; }
  fz+=("$p")
done
sleep 5 # past loading the corpora
cat >"$T/probe.py" <<'EOF'
import sys, time
def sched():
    f = open("/proc/self/schedstat").read().split()
    return int(f[1]), int(f[2])
if sys.argv[1] == "wake":
    n, late = 2500, []
    w0, s0 = sched()
    for _ in range(n):
        t = time.monotonic() + 0.001
        time.sleep(0.001)
        late.append(time.monotonic() - t)
    w1, s1 = sched()
    late.sort()
    print(f"{1e6 * late[n // 2]:.0f} {1e6 * late[n * 99 // 100]:.0f} {(w1 - w0) / max(s1 - s0, 1) / 1e3:.1f}")
else:
    c = time.process_time()
    sum(range(30_000_000))
    print(f"{time.process_time() - c:.3f}")
EOF
steal() { awk -v hz="$(getconf CLK_TCK)" '/^cpu / { printf "%d", 1000 * $9 / hz }' /proc/stat; }
printf '%-6s %-8s %14s %14s %16s %12s %10s\n' round harness "late median" "late p99" "run-queue wait" "CPU loop" steal
for r in $(seq "$R"); do
  for mode in stopped running; do
    if [ $mode = running ]; then kill -CONT "${fz[@]}"; sleep 0.5; else kill -STOP "${fz[@]}"; sleep 0.2; fi
    s0=$(steal)
    read -r med p99 wait < <(python3 "$T/probe.py" wake)
    cpu=$(python3 "$T/probe.py" cpu)
    printf '%-6s %-8s %11s us %11s us %13s us %10s s %7s ms\n' "$r" "$mode" "$med" "$p99" "$wait" "$cpu" \
      $(($(steal) - s0)) | tee -a "$T/rows"
  done
done
kill -CONT "${fz[@]}"
median() { sort -n | awk '{ a[NR] = $1 } END { print NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
for mode in stopped running; do
  m() { awk -v m=$mode -v f="$1" '$2 == m { print $f }' "$T/rows" | median; }
  echo "median, harnesses $mode: late $(m 3) us, p99 $(m 5) us, run-queue wait $(m 7) us, CPU loop $(m 9) s, steal $(m 11) ms"
done
for i in "${!names[@]}"; do
  cpu=$(awk '{ print $14 + $15 }' "/proc/${fz[$i]}/stat" 2>/dev/null)
  echo "fuzz_${names[$i]} got $(awk -v t="${cpu:-0}" -v hz="$(getconf CLK_TCK)" 'BEGIN { printf "%.0f", t / hz }') CPU s"
done
echo "($R rounds; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
