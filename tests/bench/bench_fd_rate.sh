#!/usr/bin/env bash
# The SYNC rate on CAN FD (docs/performance.md): bench_pdo_rate.sh on the
# simulated bus at 1 Mbit/s arbitration and 5 Mbit/s data (jaco2-sim
# --dbitrate 5000000): the master takes the map fd (every field of a node in
# one FD TPDO at every SYNC). The goal is 1 kHz; the fd map's worst-case
# frame budget fits 90 % up to 612 Hz (docs/host.md, "CAN FD"), so the
# default is 600 Hz and the ratio is statuses per SYNC times RATE / 1000. A
# RATE the daemon refuses is replaced by the highest it names (then another
# map may be taken: the row names it). Figures only, never pass/fail.
#   tests/bench/bench_fd_rate.sh [RATE [SECONDS]]   (default 600 Hz, 20 s)
set -u
cd "$(dirname "$0")/../.."
RATE=${1:-600}
SECS=${2:-20}
JACO2=${JACO2:-build/bin/jaco2}
MAX=$("$JACO2" telemetry --bus sim:/nonexistent --rate "$RATE" --duration 1 2>&1 |
      sed -n 's/.*on a CAN FD bus.* at most \([0-9]*\) Hz.*/\1/p')
if [ -n "$MAX" ]; then
	echo "bench_fd_rate: $RATE Hz is over 90 % of a CAN FD bus by the worst-case budget; at most $MAX Hz: measuring at $MAX Hz"
	RATE=$MAX
fi
BENCH_DBITRATE=5000000 exec tests/bench/bench_pdo_rate.sh "$RATE" "$SECS"
