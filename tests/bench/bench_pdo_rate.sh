#!/usr/bin/env bash
# The SYNC rate on classic CAN (docs/performance.md): jaco2-sim (nine node
# processes with the arm's physics) on the simulated bus at 1 Mbit/s, then
# `jaco2 telemetry --rate RATE` for SECONDS, and an LCM subscriber
# beside it. Prints the PDO map the master picked with its frame budget, the
# SYNCs sent, the statuses published and received, how many of the SYNCs had
# their status on LCM and the sync_count of those that did not
# (tests/bench/lcm_statuses.py), and the bus load the master measured (exact
# stuffed frames, wire time over the last second).
# Figures only, never pass/fail.
#   tests/bench/bench_pdo_rate.sh [RATE [SECONDS]]   (default 400 Hz, 20 s)
# BENCH_RATE_SECONDS=S: the default SECONDS, also of bench_fd_rate.sh (the
# issue's figure is 60 s: BENCH_RATE_SECONDS=60 make bench).
# With BENCH_DBITRATE=BPS the bus is CAN FD (jaco2-sim -D BPS, 1 Mbit/s
# arbitration; tests/bench/bench_fd_rate.sh), and the row is the FD one.
# Runs in a network namespace of its own (unshare -n: lo up, the multicast
# route), so that its LCM traffic stays apart from any other run.
set -u
cd "$(dirname "$0")/../.."
RATE=${1:-400}
SECS=${2:-${BENCH_RATE_SECONDS:-20}}
# The daemon make run runs, optimised (build/opt/bin; JACO2=build/bin/jaco2:
# the sanitized one), as the simulated arm: its latency is the product's,
# ASan's and UBSan's checks are not.
if [ -z "${JACO2:-}" ]; then
	JACO2=build/opt/bin/jaco2
	[ -x "$JACO2" ] || JACO2=build/bin/jaco2
fi
SIM=build/opt/bin/jaco2-sim
[ -x "$SIM" ] || SIM=build/bin/jaco2-sim
if [ "${BENCH_RATE_INNER:-}" != 1 ]; then
	. tests/tools/netns.sh
	netns_run env BENCH_RATE_INNER=1 JACO2="$JACO2" BENCH_DBITRATE="${BENCH_DBITRATE:-}" "$0" "$RATE" "$SECS"
	exit
fi
T=$(mktemp -d /tmp/bench-rate.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null; wait 2>/dev/null; rm -rf "$T"' EXIT
DBR=${BENCH_DBITRATE:-}
"$SIM" --bus "sim:$T/bus" ${DBR:+--dbitrate "$DBR"} >"$T/sim.log" 2>&1 &
for _ in $(seq 100); do grep -q "nine nodes" "$T/sim.log" && break; sleep 0.1; done
# the subscriber: every JACO2_STATUS until the daemon has gone, against the
# SYNCs it sent (tests/bench/lcm_statuses.py), on the project's URL
URL=$("$JACO2" monitor --default-lcm-url)
build/venv/bin/python tests/bench/lcm_statuses.py "$URL" --until "$T/done" \
  --daemon-log "$T/daemon.log" >"$T/sub.json" 2>"$T/sub.log" &
sub=$!
for _ in $(seq 200); do [ -e "$T/done.listening" ] && break; sleep 0.05; done
"$JACO2" telemetry --bus "sim:$T/bus" --rate "$RATE" --duration "$SECS" >"$T/daemon.log" 2>&1
touch "$T/done"
wait "$sub"
echo "jaco2 telemetry --rate $RATE for $SECS s, nine jaco2-sim nodes, simulated bus 1 Mbit/s${DBR:+ (CAN FD, data phase $DBR bit/s)}:"
sed -n 's/^jaco2 telemetry: --rate .*: \(.*\)$/  refused: \1/p' "$T/daemon.log"
sed -n 's/^jaco2 telemetry: bus .*SYNC \([0-9]*\) Hz, PDO map \([a-z_]*\) (budget \([0-9.]*\) %.*/  PDO map \2, frame budget \3 % at \1 Hz (worst-case stuffing)/p' "$T/daemon.log"
sed -n 's/^jaco2 telemetry: stopped (\(.*\))$/  \1/p' "$T/daemon.log"
sed -n 's/^jaco2 telemetry: cycle latency from SYNC: \(.*\)$/  cycle latency from SYNC: \1/p' "$T/daemon.log"
sed 's/^/  /' "$T/sub.log"
python3 - "$T/sub.json" "$T/sub.row" >"$T/sub.txt" <<'PY'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    s = {}
print(f"subscriber: {s.get('received', 0)} statuses received; {s.get('with_status', 0)} of the "
      f"{s.get('syncs', '?')} SYNCs sent had theirs, {s.get('missing', '?')} missing; "
      f"bus load in them: median {s.get('median_load_percent')} %, max {s.get('max_load_percent')} %")
if s.get("missing_syncs"):
    print("  the SYNCs without a status (sync_count, the first 20): "
          + " ".join(str(k) for k in s["missing_syncs"]))
with open(sys.argv[2], "w") as row:   # for the row below
    print(s.get("with_status", 0), s.get("max_load_percent"), file=row)
PY
sed 's/^/  /' "$T/sub.txt"
echo "  EMCY 0x8A00 (command timeouts): $(grep -c '"code": 35328' "$T/daemon.log"), nodes lost: $(grep -c 'lost: no heartbeat' "$T/daemon.log"), master stalls: $(grep -c 'the master stalled' "$T/daemon.log")"
# make bench's row: a status for every SYNC at RATE, the load within 90 %
. tests/bench/lib.sh
syncs=$(sed -n 's/.*; \([0-9]*\) SYNCs sent.*/\1/p' "$T/daemon.log")
read -r got maxload <"$T/sub.row"
map=$(sed -n 's/^jaco2 telemetry: bus .*PDO map \([a-z_]*\) (budget \([0-9.]*\) %.*/\1, budget \2 %/p' "$T/daemon.log")
if [ -n "$DBR" ]; then
  bench_row "CAN FD at $RATE Hz for $SECS s: LCM statuses per SYNC (load <= 90 %)" \
    ">= 1000 Hz, every SYNC" "${got:-0} of ${syncs:-?} SYNCs, load max ${maxload:-?} %" \
    "PDO map ${map:-?}; 1/$((DBR / 1000000)) Mbit/s" "$(ratio_fmt "$(awk -v g="${got:-0}" -v s="${syncs:-0}" \
      -v r="$RATE" 'BEGIN { printf "%.9g", (s > 0 ? (g / s) * (r / 1000) : 0) }')")"
  exit 0
fi
bench_row "classic CAN at $RATE Hz for $SECS s: LCM statuses per SYNC (load <= 90 %)" \
  ">= 400 Hz, every SYNC" "${got:-0} of ${syncs:-?} SYNCs, load max ${maxload:-?} %" \
  "PDO map ${map:-?}" "$(ratio_fmt "$(awk -v g="${got:-0}" -v s="${syncs:-0}" -v r="$RATE" \
    'BEGIN { printf "%.9g", (s > 0 ? (g / s) * (r / 400) : 0) }')")"
# and the host's cycle latency: SYNC to the status on LCM, against the wire
# time of the cycle's frames measured in the same run plus 200 us
lat=$(sed -n 's/^jaco2 telemetry: cycle latency from SYNC: //p' "$T/daemon.log")
p50=$(sed -n 's/.*status published p50 \([0-9]*\) us.*/\1/p' <<<"$lat")
p99=$(sed -n 's/.*status published p50 [0-9]* us, p99 \([0-9]*\) us.*/\1/p' <<<"$lat")
wire=$(sed -n 's/.*wire time of a cycle \([0-9]*\) us.*/\1/p' <<<"$lat")
bench_row "host cycle latency at $RATE Hz: SYNC to status on LCM, p99" "<= wire time + 200 us" \
  "p50 ${p50:-?} us, p99 ${p99:-?} us ($JACO2)" "wire time of a cycle ${wire:-?} us" \
  "$(ratio_fmt "$(awk -v p="${p99:-0}" -v w="${wire:-0}" 'BEGIN { printf "%.9g", (p > 0 ? (w + 200) / p : 0) }')")"
