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
# It says what it runs. LCM stays on this machine (ttl=0) unless
# LCM_DEFAULT_URL says otherwise. Every LCM message of the run carries its run
# id (JACO2_RUN_ID, drawn here, 16 hex digits; in run.json): the live view
# warns when another run publishes on the same URL, jaco2 plot keeps this
# run's messages, and the daemon refuses commands for another run. The daemon takes commands
# (--accept-commands): from another terminal of this machine, the arm's
# commands (build/bin/jaco2 joint 2 150, ... recover) go through it.
#
# Every run keeps a run folder, named at the start and in the closing line:
# build/runs/<UTC date-time>/ (build/runs/latest links to the newest), or
# --run-dir DIR / RUN_DIR=DIR. It holds can.log (candump format, every frame
# of the bus), telemetry.lcm (LCM log of every message of the run's LCM),
# events.jsonl (the daemon's events, one JSON a line), run.json (what ran,
# when, the daemon's pid, the run id) and logs/ (each process's output);
# `jaco2 plot FOLDER` draws it. Ctrl-C (SIGINT) stops everything it started
# and exits 0 with the closing line; SIGTERM the same, status 143. Nothing is
# left running, nothing in /tmp (the bus socket's directory goes at exit).
#
#   host/scripts/run.sh [--route vcan|sim|qemu] [--duration SEC] [--plain] [--run-dir DIR]
#
# Environment: RUN_DIR (the run folder), RUN_BUS_PATH (sim bus socket, default
# a fresh directory under /tmp; given without --route, it picks the sim route), VCAN_SMP (qemu route CPUs, default 2),
# RUN_QEMU_TIMEOUT (default 86400 s), RUN_TELEMETRY_ARGS (more options for the
# daemon, e.g. --heartbeat-timeout 2000).
set -u
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
cd "$ROOT"
# Under make on a terminal (make run), Ctrl-C would reach make too, and make
# ends itself by SIGINT once its recipe is done, whatever the recipe's
# status. So this script takes the terminal in a process group of its own:
# Ctrl-C reaches it and what it started, make sees it exit 0 and exits 0.
# The terminal goes back to make's group at the end.
if [ -t 0 ] && [ -n "${MAKELEVEL:-}" ] && [ -z "${RUN_TTY_PGRP:-}" ]; then
	exec python3 -c 'import os, signal, sys
os.environ["RUN_TTY_PGRP"] = str(os.tcgetpgrp(0))
if os.tcgetpgrp(0) == os.getpgrp():  # not when make runs in the background
    signal.signal(signal.SIGTTOU, signal.SIG_IGN)
    os.setpgid(0, 0)
    os.tcsetpgrp(0, os.getpgrp())
    signal.signal(signal.SIGTTOU, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
os.execv(sys.argv[1], sys.argv[1:])' "$0" "$@"
fi
give_tty_back() {
	[ -n "${RUN_TTY_PGRP:-}" ] && [ -t 0 ] && python3 -c 'import os, signal, sys
signal.signal(signal.SIGTTOU, signal.SIG_IGN)
os.tcsetpgrp(0, int(sys.argv[1]))' "$RUN_TTY_PGRP" 2>/dev/null
	return 0
}
trap give_tty_back EXIT
BIN=$ROOT/build/bin     # the operator's jaco2 (what the docs show)
OPT=$ROOT/build/opt/bin # what runs here: optimised, not instrumented
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}

route=""
duration=""
plain=""
inner=""
run_dir=${RUN_DIR:-}
while [ $# -gt 0 ]; do
	case "$1" in
	--route) route=${2:-}; shift 2 ;;
	--duration) duration=${2:-}; shift 2 ;;
	--plain) plain=--plain; shift ;;
	--run-dir)
		[ -n "${2:-}" ] || { echo "run.sh: --run-dir needs a folder" >&2; exit 1; }
		run_dir=$2; shift 2 ;;
	--inner) inner=1; shift ;;
	-h | --help)
		sed -n '2,/^set -u$/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
		exit 0
		;;
	*) echo "run.sh: unknown argument '$1' (--route vcan|sim|qemu, --duration SEC, --plain, --run-dir DIR)" >&2; exit 1 ;;
	esac
done
case "$route" in "" | vcan | sim | qemu) ;; *) echo "run.sh: --route '$route': expected vcan, sim or qemu" >&2; exit 1 ;; esac
route_given=$route # the route asked for (--route), or "" when picked below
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
# The LCM URL from its one source (host/telemetry/telemetry.hpp, or
# $LCM_DEFAULT_URL), and this run's id: 64 random bits, never 0.
LCM_URL=$("$OPT/jaco2" monitor --default-lcm-url)
export JACO2_RUN_ID=${JACO2_RUN_ID:-}
while [ -z "$JACO2_RUN_ID" ] || [ "$JACO2_RUN_ID" = 0000000000000000 ]; do
	JACO2_RUN_ID=$(od -An -N8 -tx8 /dev/urandom | tr -d ' \n')
done
# The LCM logger of the lcm python package (build/venv, make deps).
LCM_LOGGER=$(ls "$ROOT"/build/venv/lib/python3*/site-packages/bin/lcm-logger 2>/dev/null | head -n 1)

# The simulated arm: jaco2-sim (physics, nine nodes at 1 kHz) where built,
# else the nine minimal jaco2-node.
SIM=""
[ -x "$OPT/jaco2-sim" ] && SIM=$OPT/jaco2-sim
BUSBIN=$OPT/jaco2-bus
node_has_sim() { [ -n "$SIM" ] || "$OPT/jaco2-node" --help 2>&1 | grep -q 'sim:'; }
have_vcan() { ip link show vcan0 >/dev/null 2>&1; }

created_vcan=""
if [ -z "$route" ] && [ -n "${RUN_BUS_PATH:-}" ]; then
	route=sim # a simulated bus was named: that one, even where vcan0 exists
fi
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

# ---- the run folder ----------------------------------------------------------
# Given (--run-dir, RUN_DIR): that folder, new or empty. Else a new
# build/runs/<UTC time>/ and build/runs/latest pointing at it; inside a
# vcan runner whose host files are read-only (the qemu guest): $VCAN_OUT/run,
# which the outer run.sh moves into its own run folder.
stamp=$(date -u +%Y%m%d-%H%M%S)
latest=""
if [ -z "$run_dir" ]; then
	if [ -n "$inner" ] && [ -n "${VCAN_OUT:-}" ] && ! [ -w "$ROOT/build" ]; then
		run_dir=$VCAN_OUT/run
	else
		run_dir=$ROOT/build/runs/$stamp
		latest=$ROOT/build/runs/latest
		n=1
		while [ -e "$run_dir" ]; do run_dir=$ROOT/build/runs/$stamp-$n; n=$((n + 1)); done
	fi
fi
if [ -e "$run_dir" ] && [ -n "$(ls -A "$run_dir" 2>/dev/null)" ]; then
	echo "run.sh: run folder $run_dir exists and is not empty: name a new one (--run-dir DIR or RUN_DIR)" >&2
	exit 1
fi
if ! mkdir -p "$run_dir/logs" 2>/dev/null; then
	echo "run.sh: cannot create the run folder $run_dir: name a writable one (--run-dir DIR or RUN_DIR)" >&2
	exit 1
fi
run_dir=$(cd "$run_dir" && pwd -P)
if [ -n "$latest" ]; then
	ln -sfn "$(basename "$run_dir")" "$latest.new" && mv -Tf "$latest.new" "$latest"
fi
# What ran (jaco2 plot reads the daemon's pid: LCM on this machine may carry
# other runs' messages too). Written at the start, completed at the end.
write_meta() { # STOPPED_UTC EXIT
	{
		printf '{"started_utc": "%s", "route": "%s", "bus": "%s", "lcm_url": "%s",\n' \
			"$started" "$route${VCAN_ROUTE:+ ($VCAN_ROUTE runner)}" "${bus:-}" "$LCM_URL"
		printf ' "daemon_pid": %s, "run_id": "%s", "arm": "%s",\n' "${daemon_pid:-0}" "$JACO2_RUN_ID" "${SIM:-jaco2-node x9}"
		printf ' "files": {"can": "can.log", "lcm": "telemetry.lcm", "events": "events.jsonl", "logs": "logs/"},\n'
		printf ' "stopped_utc": "%s", "exit": %s}\n' "$1" "${2:-null}"
	} >"$run_dir/run.json"
}
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
bus=""
daemon_pid=""
write_meta "" ""

if [ "$route" = qemu ] && [ -z "$inner" ]; then
	if [ -n "$route_given" ]; then
		echo "make run: --route qemu: the arm runs on a real vcan0 inside Debian's kernel under qemu"
		echo "  (tests/vcan/run.sh), as asked; this machine's own bus is not used."
	else
		echo "make run: no vcan0 here and none could be made (no SocketCAN in this kernel, or not root),"
		echo "  and no node program here takes a sim: bus, so the arm runs on a real vcan0 inside"
		echo "  Debian's kernel under qemu (tests/vcan/run.sh)."
	fi
	echo "  Ctrl-C stops the guest and everything in it."
	echo "  run folder           $run_dir   (kept; jaco2 plot draws it)"
	args=(--inner --route vcan --plain)
	[ -n "$duration" ] && args+=(--duration "$duration")
	# The guest writes its run folder into the runner's directory (kept:
	# --keep), made under a base of this run's own in build/vcan-out (the
	# guest binds it at its host path, which must not be under its tmpfs
	# /tmp): <base>/<id>/run/, copied into ours when the guest has stopped.
	mkdir -p "$ROOT/build/vcan-out"
	guest_base=$(mktemp -d "$ROOT/build/vcan-out/make-run.XXXXXX") ||
		{ echo "run.sh: cannot create a directory in $ROOT/build/vcan-out" >&2; exit 2; }
	env VCAN_SMP="${VCAN_SMP:-2}" VCAN_OUT_BASE="$guest_base" "$ROOT/tests/vcan/run.sh" --keep \
		--timeout "${RUN_QEMU_TIMEOUT:-86400}" --env ASAN_OPTIONS -- "$ROOT/host/scripts/run.sh" "${args[@]}" &
	runner=$!
	collect_guest() {
		local g
		for g in "$guest_base"/*/run; do
			[ -d "$g" ] || continue
			cp -a "$g"/. "$run_dir"/ 2>/dev/null
			[ -f "$g/../console.log" ] && cp "$g/../console.log" "$run_dir/logs/qemu-console.log"
		done
		rm -rf "$guest_base"
	}
	stop_guest() {
		trap '' INT TERM
		# the runner stops qemu, the guest and all in it (TERM: a background job of
		# this script starts with SIGINT ignored)
		kill -TERM "$runner" 2>/dev/null
		wait "$runner" 2>/dev/null
		collect_guest
		echo "make run: stopped; the qemu guest and everything in it are gone, nothing left running. Run folder: $run_dir"
		give_tty_back
		exit "$1"
	}
	trap 'stop_guest 0' INT
	trap 'stop_guest 143' TERM
	trap 'stop_guest 129' HUP
	wait "$runner"
	rc=$?
	collect_guest
	echo "make run: the guest has stopped (status $rc); nothing left running. Run folder: $run_dir"
	give_tty_back
	exit $rc
fi

# ---- from here on: every process is ours, started below --------------------
# Only the bus socket lives in /tmp (a Unix socket path must be short).
arm_pids=()    # the simulated arm (and the sim bus, stopped last)
host_pids=()   # the daemon and the live view: stopped first (the daemon
               # quick-stops the drives and says so on LCM)
rec_pids=()    # the recorders: stopped after the daemon, to keep its last words
bus_pid=""
tmp=$(mktemp -d /tmp/jaco2-run.XXXXXX)
# TERM, then up to 3 s to stop cleanly, then KILL.
stop_all() { # PID...
	local p left
	[ $# -gt 0 ] || return 0
	for p in "$@"; do kill -TERM "$p" 2>/dev/null; done
	for _ in $(seq 30); do
		left=0
		for p in "$@"; do kill -0 "$p" 2>/dev/null && left=1; done
		[ $left = 0 ] && break
		sleep 0.1
	done
	for p in "$@"; do kill -KILL "$p" 2>/dev/null; done
}
finish_rc=""
cleanup() {
	local rc=$?
	[ -n "$finish_rc" ] && rc=$finish_rc
	# A second Ctrl-C or a TERM to the whole group must not cut this short.
	trap '' INT TERM HUP
	trap - EXIT
	stop_all "${host_pids[@]}"
	sleep 0.2 # the daemon's last events reach the LCM logger
	stop_all "${arm_pids[@]}" "${rec_pids[@]}"
	stop_all $bus_pid
	wait 2>/dev/null
	[ -n "$created_vcan" ] && ip link del vcan0 2>/dev/null
	rm -rf "$tmp"
	write_meta "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$rc"
	echo "make run: stopped; nothing left running. Run folder: $run_dir"
	echo "  (plots: $BIN/jaco2 plot $run_dir)"
	give_tty_back
	exit "$rc"
}
trap cleanup EXIT
# Ctrl-C is how the operator ends a run: status 0 (make prints no error).
trap 'finish_rc=0; exit 0' INT
trap 'finish_rc=143; exit 143' TERM
trap 'finish_rc=129; exit 129' HUP

case "$route" in
vcan)
	if ! have_vcan; then echo "run.sh: no vcan0 here" >&2; exit 2; fi
	ip link set vcan0 up 2>/dev/null
	bus=socketcan:vcan0
	what="vcan0 (SocketCAN${created_vcan:+, created for this run}${VCAN_ROUTE:+, inside the $VCAN_ROUTE runner})"
	if command -v candump >/dev/null; then
		candump -L vcan0 >"$run_dir/can.log" 2>"$run_dir/logs/candump.log" &
		rec_pids+=($!)
		canlog="candump -L vcan0 > $run_dir/can.log"
	else
		canlog="none: candump is not installed (apt-get install can-utils)"
	fi
	;;
sim)
	sock=${RUN_BUS_PATH:-$tmp/jaco2.bus}
	"$BUSBIN" --log "$run_dir/can.log" "$sock" >"$run_dir/logs/jaco2-bus.log" 2>&1 &
	bus_pid=$!
	for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
	[ -S "$sock" ] || { echo "run.sh: jaco2-bus did not open $sock:"; cat "$run_dir/logs/jaco2-bus.log"; exit 2; }
	bus=sim:$sock
	what="the simulated bus jaco2-bus $sock (1 Mbit/s, bit-accurate timing)"
	canlog="jaco2-bus --log $run_dir/can.log"
	;;
esac

# LCM's udpm needs a multicast route; say so rather than fail obscurely.
group=${LCM_URL#udpm://}
group=${group%%[:?]*}
if [ "$group" != "$LCM_URL" ] && ! ip route get "$group" >/dev/null 2>&1; then
	echo "run.sh: no route to $group for LCM (as root: ip route add 224.0.0.0/4 dev lo)" >&2
	exit 2
fi

echo "make run: the JACO2 arm, simulated, on $what"
echo "  run folder           $run_dir   (kept; jaco2 plot draws it)"
if [ -n "$SIM" ]; then
	echo "  simulated arm        $SIM --bus $bus   (nine node processes, IDs 1-6 joints, 7-9 fingers, physics)"
else
	echo "  nine actuator nodes  $OPT/jaco2-node --bus $bus --id 1..9   (joints 1-6, fingers 7-9, minimal plant)"
fi
echo "  host daemon          $OPT/jaco2 telemetry --bus $bus --accept-commands   (bring-up, SYNC 100 Hz, LCM)"
[ "${VCAN_ROUTE:-}" = qemu ] && echo "                       (--sdo-timeout 2000 --heartbeat-timeout 5000 --host-watch 10000: everything is emulated here)"
echo "  live view            $OPT/jaco2 monitor $plain"
echo "  LCM                  $LCM_URL  channels JACO2_STATUS, JACO2_EVENT; commands on the daemon's own channel (docs/telemetry.md)"
echo "  run id               $JACO2_RUN_ID   (in every LCM message of this run; run.json)"
echo "                       (make spy decodes them)"
if [ "${VCAN_ROUTE:-}" = qemu ]; then
	echo "  commands             only inside the guest: its LCM (ttl=0) does not leave it"
else
	echo "  commands             from another terminal of this machine: $BIN/jaco2 joint 2 150"
fi
echo "  recorded             bus: $canlog"
if [ -n "$LCM_LOGGER" ]; then
	echo "                       LCM: lcm-logger $run_dir/telemetry.lcm; events: $run_dir/events.jsonl"
else
	echo "                       LCM: none: lcm-logger is missing (make deps installs build/venv); events: $run_dir/events.jsonl"
fi
echo "  temporary            $tmp   (removed at exit)"
echo

# The LCM logger first: it hears the bring-up from its first event.
if [ -n "$LCM_LOGGER" ]; then
	"$LCM_LOGGER" --quiet --force --flush-interval=200 "$run_dir/telemetry.lcm" >"$run_dir/logs/lcm-logger.log" 2>&1 &
	rec_pids+=($!)
fi
if [ -n "$SIM" ]; then
	"$SIM" --bus "$bus" >"$run_dir/logs/jaco2-sim.log" 2>&1 &
	arm_pids+=($!)
else
	for id in 1 2 3 4 5 6 7 8 9; do
		"$OPT/jaco2-node" --bus "$bus" --id "$id" >"$run_dir/logs/jaco2-node-$id.log" 2>&1 &
		arm_pids+=($!)
	done
fi
sleep 0.3
# Under qemu (TCG) everything runs emulated: give SDO answers and heartbeats more time.
targs=()
[ "${VCAN_ROUTE:-}" = qemu ] && targs+=(--sdo-timeout 2000 --heartbeat-timeout 5000 --host-watch 10000)
targs+=(${RUN_TELEMETRY_ARGS:-})
"$OPT/jaco2" telemetry --bus "$bus" --accept-commands "${targs[@]}" \
	>"$run_dir/events.jsonl" 2>"$run_dir/logs/jaco2-telemetry.log" &
daemon_pid=$!
host_pids+=($daemon_pid)
write_meta "" ""

margs=($plain)
[ -n "$duration" ] && margs+=(--duration "$duration")
# <&0: the view takes keys from this terminal (a background job would get /dev/null)
"$OPT/jaco2" monitor "${margs[@]}" <&0 &
mon=$!
host_pids+=($mon)
wait "$mon"
