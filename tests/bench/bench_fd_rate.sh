#!/usr/bin/env bash
# The SYNC rate on CAN FD (docs/performance.md): bench_pdo_rate.sh on the
# simulated bus at 1 Mbit/s arbitration and DBITRATE data (jaco2-sim
# --dbitrate; default 8 Mbit/s): the master takes the map fd_shared (every
# field of a node in one FD TPDO at every SYNC, one RPDO from the master for
# every node). The goal is 1 kHz: its worst-case frame budget is 875.6 bit
# times a cycle at 1/8 Mbit/s (87.6 %, at most 1 028 Hz); at 1/5 Mbit/s
# 1 168.8 (at most 768 Hz; docs/host.md, "CAN FD"). The ratio is statuses
# per SYNC times RATE / 1000. A RATE the daemon refuses before the bus is
# replaced by the highest it names for the data phase (then another map may
# be taken: the row names it). Figures only, never pass/fail.
#   tests/bench/bench_fd_rate.sh [RATE [SECONDS [DBITRATE]]]   (default 1000 Hz, 20 s, 8000000)
# (BENCH_RATE_SECONDS=S: the default SECONDS; bench_pdo_rate.sh)
set -u
cd "$(dirname "$0")/../.."
RATE=${1:-1000}
SECS=${2:-${BENCH_RATE_SECONDS:-20}}
DBR=${3:-8000000}
if [ -z "${JACO2:-}" ]; then
	JACO2=build/opt/bin/jaco2
	[ -x "$JACO2" ] || JACO2=build/bin/jaco2
fi
MAX=$("$JACO2" telemetry --bus sim:/nonexistent --rate "$RATE" --duration 1 2>&1 |
      sed -n 's/.*on a CAN FD bus.* at most \([0-9]*\) Hz.*/\1/p')
if [ -n "$MAX" ]; then
	echo "bench_fd_rate: $RATE Hz is over 90 % of a CAN FD bus by the worst-case budget; at most $MAX Hz: measuring at $MAX Hz"
	RATE=$MAX
fi
BENCH_DBITRATE=$DBR exec tests/bench/bench_pdo_rate.sh "$RATE" "$SECS"
