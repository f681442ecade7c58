#!/usr/bin/env bash
# Suite "telemetry_e2e": tests/telemetry/test_telemetry_e2e.py (pytest) on a
# bus, in a network namespace of its own (lo up, the multicast route, ttl=0):
#   - with --sim: jaco2-sim (nine node processes with the arm's physics) on
#     the simulated bus it starts (sim:PATH), in `unshare -n` on this machine;
#   - the simulated bus (jaco2-bus sim:PATH) when jaco2-node can use it:
#     `unshare -n` on this machine;
#   - else a real vcan0 through tests/vcan/run.sh (this kernel's if it has one,
#     else Debian's under qemu; TELEM_SLOW=1 there: everything is emulated).
# Suite "telemetry_cli_daemon" (--cli): tests/telemetry/test_cli_daemon.py, the
# `jaco2` command line beside the daemon, with jaco2-sim on the simulated bus
# in `unshare -n` as --sim does.
set -u
cd "$(dirname "$0")/../.."
ROOT=$(pwd -P)
. tests/tools/netns.sh
PYTEST=(build/venv/bin/python -m pytest -q -p no:cacheprovider tests/telemetry/test_telemetry_e2e.py)

if [ "${1:-}" = "--inner-vcan" ]; then
	slow=0
	[ "${VCAN_ROUTE:-}" = qemu ] && slow=1
	echo "@@ telemetry_e2e: nine jaco2-node on vcan0 (${VCAN_ROUTE:-?} route), jaco2 telemetry, Python LCM subscriber"
	exec env TELEM_BUS=socketcan:vcan0 TELEM_SLOW=$slow "${PYTEST[@]}"
fi

if [ "${1:-}" = "--cli" ]; then
	PYTEST=(build/venv/bin/python -m pytest -q -p no:cacheprovider tests/telemetry/test_cli_daemon.py)
	set -- --sim
	label="the jaco2 command line beside jaco2 telemetry --accept-commands, jaco2-sim (physics) on the simulated bus"
fi
if [ "${1:-}" = "--sim" ]; then
	sim=build/opt/bin/jaco2-sim
	[ -x "$sim" ] || sim=build/bin/jaco2-sim
	netns_run bash -c '
	  d=$(mktemp -d /tmp/telem_e2e.XXXXXX)
	  echo "@@ $0"
	  TELEM_BUS=sim:$d/bus TELEM_SIM=$1 "${@:2}"; rc=$?
	  rm -rf "$d"; exit $rc
	' "${label:-telemetry_e2e: jaco2-sim (physics) on the simulated bus, jaco2 telemetry, Python LCM subscriber}" \
	  "$ROOT/$sim" "${PYTEST[@]}"
	exit
fi

if build/bin/jaco2-node --help 2>&1 | grep -q 'sim:'; then
	netns_run bash -c '
	  d=$(mktemp -d /tmp/telem_e2e.XXXXXX)
	  build/bin/jaco2-bus "$d/bus" >"$d/bus.log" 2>&1 & bp=$!
	  for _ in $(seq 50); do [ -S "$d/bus" ] && break; sleep 0.1; done
	  echo "@@ telemetry_e2e: nine jaco2-node on the simulated bus, jaco2 telemetry, Python LCM subscriber"
	  TELEM_BUS=sim:$d/bus "$@"; rc=$?
	  kill $bp 2>/dev/null; wait $bp 2>/dev/null; rm -rf "$d"; exit $rc
	' telem "${PYTEST[@]}"
	exit
fi
exec env VCAN_SMP="${VCAN_SMP:-2}" tests/vcan/run.sh --timeout 600 -- "$ROOT/tests/telemetry/run.sh" --inner-vcan
