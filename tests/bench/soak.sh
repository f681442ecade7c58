#!/usr/bin/env bash
# make soak: the whole system at the highest SYNC rate the bus allows, for a
# long time -- nine node processes with physics (build/opt/bin/jaco2-sim, real
# time, the simulated 1 Mbit/s bus) and the host daemon (`jaco2 telemetry
# --rate R`, R the highest rate its frame budget accepts within 90 %), in a
# network namespace of its own (LCM stays in it). Prints the SYNCs sent in
# the window that had their status on LCM, the missing ones (their
# sync_count; tests/bench/lcm_statuses.py), late cycles, the bus's frames and load, frames
# the nodes' queues lost, and the RSS and open descriptors of every process at
# the start and at the end. The optimised builds, as `make run` runs them.
# A benchmark: figures only, never pass/fail.
#
#   tests/bench/soak.sh [SECONDS]     (default 3600; make bench runs bench_soak.sh, 30 s)
set -u
cd "$(dirname "$0")/../.."
S=${1:-3600}
[[ $S =~ ^[0-9]+$ ]] && [ "$S" -ge 15 ] || { echo "soak: SECONDS must be a whole number >= 15 (got '$S')"; exit 2; }
make --no-print-directory -s opt >/dev/null || { echo "soak: make opt failed"; exit 1; }
. tests/tools/netns.sh
T=$(mktemp -d /tmp/soak.XXXXXX)
trap 'rm -rf "$T"' EXIT
URL=$(env -u LCM_DEFAULT_URL build/opt/bin/jaco2 monitor --default-lcm-url) # the project's (ttl=0)
# The highest rate: what the daemon's frame budget names when asked for 1 kHz
# on a classic bus like the soak's (an empty jaco2-bus; before a bus is known a
# rate that an FD bus would carry passes)
build/opt/bin/jaco2-bus "$T/probe" >/dev/null 2>&1 & probe=$!
for _ in $(seq 400); do [ -S "$T/probe" ] && break; sleep 0.02; done
R=$(build/opt/bin/jaco2 telemetry -b "sim:$T/probe" --rate 1000 -d 1 2>&1 |
    sed -n 's/.*the highest rate within 90 % is \([0-9]*\) Hz.*/\1/p')
kill "$probe" 2>/dev/null; wait "$probe" 2>/dev/null
[ -n "$R" ] || R=1000 # 1 kHz fits
echo "soak: $S s at $R Hz SYNC (the highest rate within 90 % of the bus), nine nodes with physics + host"
netns_run bash -c '
  T=$1 S=$2 R=$3 URL=$4
  build/opt/bin/jaco2-sim -v -b sim:$T/bus -u $((S + 8)) >$T/sim.log 2>&1 & sim=$!
  for _ in $(seq 400); do [ -S $T/bus ] && break; sleep 0.02; done
  build/opt/bin/jaco2 telemetry -b sim:$T/bus --rate $R -q -d $((S + 4)) --lcm-url "$URL" \
    >$T/daemon.log 2>&1 & dm=$!
  sleep 4 # bring-up
  build/venv/bin/python tests/bench/lcm_statuses.py "$URL" $S >$T/lcm.json & lp=$!
  pids="$sim $(pgrep -P $sim | tr "\n" " ")$dm"
  sample() { # where
    for p in $pids; do
      n=$(tr "\0" " " </proc/$p/cmdline 2>/dev/null | awk "{ n = \$1; sub(\".*/\", \"\", n); print n }")
      rss=$(awk "/^VmRSS/ { print \$2 }" /proc/$p/status 2>/dev/null)
      fds=$(ls /proc/$p/fd 2>/dev/null | wc -l)
      echo "$1 $p ${n:-gone} ${rss:-0} $fds"
    done
  }
  sleep 1; sample start >$T/proc.txt
  sleep $((S - 2)); sample end >>$T/proc.txt
  wait $lp; wait $dm; wait $sim
' soak "$T" "$S" "$R" "$URL"
python3 - "$T" "$R" "$S" <<'PY'
import json, re, sys
T, R, S = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
def read(name):
    try:
        return open(f"{T}/{name}", encoding="utf-8", errors="replace").read()
    except OSError:
        return ""
lcm = json.loads(read("lcm.json") or "{}")
sim, daemon = read("sim.log"), read("daemon.log")
bus = re.search(r"jaco2-bus: (\d+) frames, (\d+) bits, mean load ([\d.]+)%", sim)
lost_rx = sum(int(x) for x in re.findall(r"rx overflow (\d+)", sim))
tx_failed = sum(int(x) for x in re.findall(r"tx failed (\d+)", sim))
pub = re.search(r"stopped \((\d+) status messages", daemon)
rows = {}
for line in read("proc.txt").split("\n"):
    f = line.split()
    if len(f) == 5:
        rows.setdefault(f[1], {"name": f[2]})[f[0]] = (int(f[3]), int(f[4]))
rec, span = lcm.get("with_status", 0), lcm.get("syncs", 0)
print(f"LCM statuses for {rec} of the {span} SYNCs sent in the window "
      f"({lcm.get('first_sync', '?')} .. {lcm.get('last_sync', '?')}; "
      f"{100.0 * rec / span if span else 0:.3f} %, {lcm.get('received', 0)} received); "
      f"missing {lcm.get('missing', '?')}, late cycles {lcm.get('late', '?')} "
      f"(worst gap {lcm.get('worst_gap_ms', '?')} ms), highest load published {lcm.get('max_load_percent', '?')} %")
if lcm.get("missing_syncs"):
    print("the SYNCs without a status (sync_count, the first 20): "
          + " ".join(str(k) for k in lcm["missing_syncs"]))
if pub:
    print(f"the daemon published {pub.group(1)} statuses in all")
if bus:
    print(f"bus: {bus.group(1)} frames, mean load {bus.group(3)} %")
print(f"frames lost in the nodes' RX queues {lost_rx}, sends failed {tx_failed}")
print(f"{'process':16} {'pid':>7} {'RSS start':>10} {'RSS end':>9} {'fds start':>9} {'fds end':>7}")
growth = 0
for pid, r in rows.items():
    s, e = r.get("start", (0, 0)), r.get("end", (0, 0))
    growth = max(growth, e[0] - s[0])
    print(f"{r['name']:16} {pid:>7} {s[0]:>8} kB {e[0]:>6} kB {s[1]:>9} {e[1]:>7}")
with open(f"{T}/summary", "w") as out:
    out.write(f"{rec} {span} {lcm.get('missing', 0)} {lcm.get('late', 0)} {growth} {lost_rx}\n")
PY
read -r rec span missing late growth lost <"$T/summary" 2>/dev/null || exit 1
if [ -n "${BENCH_ROWS:-}" ] || [ "${SOAK_ROW:-}" = 1 ]; then
  . tests/bench/lib.sh
  bench_row "soak ${S} s at $R Hz: LCM statuses per SYNC sent" "every SYNC, flat memory" \
    "$rec of $span, $missing missing, $late late, RSS +$growth kB" "frames lost in the nodes $lost" \
    "$(ratio_fmt "$(awk -v r="$rec" -v s="$span" 'BEGIN { printf "%.9g", s ? r / s : 0 }')" 3)"
fi
