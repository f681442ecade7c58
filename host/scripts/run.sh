#!/usr/bin/env bash
# make run: the main job. Starts the simulated arm (jaco2-sim: nine node
# processes, firmware core + CANopen on the simulated board and the arm's
# physics; without it, nine jaco2-node processes on a minimal plant), the host daemon `jaco2 telemetry` that brings the arm up
# with the CANopen master and publishes it on LCM, and the live view
# `jaco2 monitor`, on the best bus there is:
#
#   1. vcan0, when this kernel has SocketCAN (used as is, or created as root);
#   2. else the project's simulated bus (jaco2-bus sim:PATH), when the nodes
#      can use it (jaco2-node --bus sim:PATH);
#   3. else a real vcan0 in Debian's kernel under qemu (tests/vcan/run.sh,
#      docs/vcan.md): the same programs, run inside the guest; the live view
#      prints plain lines there (no terminal in the guest).
#
# It runs the optimised builds of build/opt/bin (make opt; -O2, no
# sanitizers: an instrumented daemon grows without bound over a long run).
# It says what it runs. Ctrl-C (SIGINT) or SIGTERM stops everything it started
# and leaves nothing running. LCM stays on this machine (ttl=0) unless
# LCM_DEFAULT_URL says otherwise. The daemon takes commands
# (--accept-commands): from another terminal of this machine, the arm's
# commands (build/bin/jaco2 joint 2 150, ... recover) go through it.
#
#   host/scripts/run.sh [--route vcan|sim|qemu] [--duration SEC] [--plain]
#
# Environment: RUN_BUS_PATH (sim bus socket, default a fresh directory under
# /tmp), VCAN_SMP (qemu route CPUs, default 2), RUN_QEMU_TIMEOUT (default 86400 s),
# RUN_TELEMETRY_ARGS (more options for the daemon, e.g. --heartbeat-timeout 2000).
set -u
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
cd "$ROOT"
BIN=$ROOT/build/bin     # the operator's jaco2 (what the docs show)
OPT=$ROOT/build/opt/bin # what runs here: optimised, not instrumented
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}

route=""
duration=""
plain=""
inner=""
while [ $# -gt 0 ]; do
	case "$1" in
	--route) route=${2:-}; shift 2 ;;
	--duration) duration=${2:-}; shift 2 ;;
	--plain) plain=--plain; shift ;;
	--inner) inner=1; shift ;;
	-h | --help)
		sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'
		exit 0
		;;
	*) echo "run.sh: unknown argument '$1' (--route vcan|sim|qemu, --duration SEC, --plain)" >&2; exit 1 ;;
	esac
done
case "$route" in "" | vcan | sim | qemu) ;; *) echo "run.sh: --route '$route': expected vcan, sim or qemu" >&2; exit 1 ;; esac
if [ -n "$duration" ] && ! [[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]]; then
	echo "run.sh: --duration '$duration': expected seconds" >&2
	exit 1
fi

for b in jaco2 jaco2-node jaco2-bus; do
	if [ ! -x "$OPT/$b" ]; then
		echo "run.sh: $OPT/$b is not built (make opt)" >&2
		exit 2
	fi
done

# The simulated arm: jaco2-sim (physics, nine nodes at 1 kHz) where built,
# else the nine minimal jaco2-node.
SIM=""
[ -x "$OPT/jaco2-sim" ] && SIM=$OPT/jaco2-sim
BUSBIN=$OPT/jaco2-bus
node_has_sim() { [ -n "$SIM" ] || "$OPT/jaco2-node" --help 2>&1 | grep -q 'sim:'; }
have_vcan() { ip link show vcan0 >/dev/null 2>&1; }

created_vcan=""
if [ -z "$route" ]; then
	if have_vcan; then
		route=vcan
	elif [ "$(id -u)" = 0 ] && ip link add vcan0 type vcan 2>/dev/null; then
		created_vcan=1
		route=vcan
	elif node_has_sim; then
		route=sim
	else
		route=qemu
	fi
fi

if [ "$route" = qemu ] && [ -z "$inner" ]; then
	echo "make run: this kernel has no SocketCAN (no vcan0) and no node program here takes a sim: bus,"
	echo "  so the arm runs on a real vcan0 inside Debian's kernel under qemu (tests/vcan/run.sh)."
	echo "  Ctrl-C stops the guest and everything in it."
	args=(--inner --route vcan --plain)
	[ -n "$duration" ] && args+=(--duration "$duration")
	env VCAN_SMP="${VCAN_SMP:-2}" "$ROOT/tests/vcan/run.sh" --timeout "${RUN_QEMU_TIMEOUT:-86400}" \
		--env ASAN_OPTIONS -- "$ROOT/host/scripts/run.sh" "${args[@]}" &
	runner=$!
	stop_guest() {
		trap - INT TERM
		# the runner stops qemu, the guest and all in it (TERM: a background job of
		# this script starts with SIGINT ignored)
		kill -TERM "$runner" 2>/dev/null
		wait "$runner" 2>/dev/null
		echo "make run: stopped; the qemu guest and everything in it are gone, nothing left running."
		exit "$1"
	}
	trap 'stop_guest 130' INT
	trap 'stop_guest 143' TERM
	wait "$runner"
	rc=$?
	echo "make run: the guest has stopped (status $rc); nothing left running."
	exit $rc
fi

# ---- from here on: every process is ours, started below --------------------
pids=()
tmp=$(mktemp -d /tmp/jaco2-run.XXXXXX)
cleanup() {
	trap - INT TERM EXIT
	local p left
	for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
	# up to 3 s to stop cleanly (the daemon quick-stops the drives first)
	for _ in $(seq 30); do
		left=0
		for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && left=1; done
		[ $left = 0 ] && break
		sleep 0.1
	done
	for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
	wait 2>/dev/null
	[ -n "$created_vcan" ] && ip link del vcan0 2>/dev/null
	rm -rf "$tmp"
	echo "make run: stopped; nothing left running."
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

case "$route" in
vcan)
	if ! have_vcan; then echo "run.sh: no vcan0 here" >&2; exit 2; fi
	ip link set vcan0 up 2>/dev/null
	bus=socketcan:vcan0
	what="vcan0 (SocketCAN${created_vcan:+, created for this run}${VCAN_ROUTE:+, inside the $VCAN_ROUTE runner})"
	;;
sim)
	sock=${RUN_BUS_PATH:-$tmp/jaco2.bus}
	"$BUSBIN" "$sock" >"$tmp/bus.log" 2>&1 &
	pids+=($!)
	for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
	[ -S "$sock" ] || { echo "run.sh: jaco2-bus did not open $sock:"; cat "$tmp/bus.log"; exit 2; }
	bus=sim:$sock
	what="the simulated bus jaco2-bus $sock (1 Mbit/s, bit-accurate timing)"
	;;
esac

# LCM needs a multicast route; say so rather than fail obscurely.
if ! ip route get 239.255.76.67 >/dev/null 2>&1; then
	echo "run.sh: no route to 239.255.76.67 for LCM (as root: ip route add 224.0.0.0/4 dev lo)" >&2
	exit 2
fi

echo "make run: the JACO2 arm, simulated, on $what"
if [ -n "$SIM" ]; then
	echo "  simulated arm        $SIM --bus $bus   (nine node processes, IDs 1-6 joints, 7-9 fingers, physics)"
else
	echo "  nine actuator nodes  $OPT/jaco2-node --bus $bus --id 1..9   (joints 1-6, fingers 7-9, minimal plant)"
fi
echo "  host daemon          $OPT/jaco2 telemetry --bus $bus --accept-commands   (bring-up, SYNC 100 Hz, LCM)"
[ "${VCAN_ROUTE:-}" = qemu ] && echo "                       (--sdo-timeout 2000 --heartbeat-timeout 5000 --host-watch 10000: everything is emulated here)"
echo "  live view            $OPT/jaco2 monitor $plain"
echo "  LCM                  ${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}  channels JACO2_STATUS, JACO2_EVENT; commands on the daemon's own channel (docs/telemetry.md)"
echo "                       (make spy decodes them; logs in $tmp)"
if [ "${VCAN_ROUTE:-}" = qemu ]; then
	echo "  commands             only inside the guest: its LCM (ttl=0) does not leave it"
else
	echo "  commands             from another terminal of this machine: $BIN/jaco2 joint 2 150"
fi
echo

if [ -n "$SIM" ]; then
	"$SIM" --bus "$bus" >"$tmp/sim.log" 2>&1 &
	pids+=($!)
else
	for id in 1 2 3 4 5 6 7 8 9; do
		"$OPT/jaco2-node" --bus "$bus" --id "$id" >"$tmp/node$id.log" 2>&1 &
		pids+=($!)
	done
fi
sleep 0.3
# Under qemu (TCG) everything runs emulated: give SDO answers and heartbeats more time.
targs=()
[ "${VCAN_ROUTE:-}" = qemu ] && targs+=(--sdo-timeout 2000 --heartbeat-timeout 5000 --host-watch 10000)
targs+=(${RUN_TELEMETRY_ARGS:-})
"$OPT/jaco2" telemetry --bus "$bus" --accept-commands "${targs[@]}" >"$tmp/telemetry.log" 2>&1 &
pids+=($!)

margs=($plain)
[ -n "$duration" ] && margs+=(--duration "$duration")
# <&0: the view takes keys from this terminal (a background job would get /dev/null)
"$OPT/jaco2" monitor "${margs[@]}" <&0 &
mon=$!
pids+=($mon)
wait "$mon"
