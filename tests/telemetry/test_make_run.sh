#!/usr/bin/env bash
# Suite "make_run": host/scripts/run.sh (what `make run` runs) started in the
# background in a session of its own, on the bus it picks; checks that the
# live view shows telemetry of nine enabled drives, sends SIGINT (Ctrl-C),
# and checks that it exits and that no process of its session is left.
# Then the same with SIGTERM. Where this kernel has no vcan, run.sh goes
# through qemu: one SIGINT run here (the guest must go), then both signals
# again inside the guest (tests/vcan/run.sh), where run.sh starts the nodes,
# the daemon and the view itself. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && tail -n 30 "$2" | sed 's/^/     | /'; }
TMP=$(mktemp -d /tmp/make_run.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
WAIT_UP=${MAKE_RUN_WAIT:-300}

left() { ps -o pid=,args= -s "$1" 2>/dev/null; }

one_run() { # SIGNAL
	local sig=$1 log=$TMP/run-$1.log sid t rc
	# In a session of its own, with SIGINT as a terminal's Ctrl-C finds it (a
	# shell's background job would start with SIGINT ignored).
	python3 -c 'import os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_DFL)
os.setsid()
os.execv(sys.argv[1], sys.argv[1:])' host/scripts/run.sh --plain >"$log" 2>&1 </dev/null &
	sid=$!
	t=0
	while [ $t -lt "$WAIT_UP" ] && kill -0 "$sid" 2>/dev/null; do
		grep -q '^status sync=.* enabled=9/9 ' "$log" && grep -q '^status .*bus_load=[1-9]' "$log" && break
		sleep 1
		t=$((t + 1))
	done
	if grep -q '^status sync=.* enabled=9/9 ' "$log"; then
		ok "$sig: telemetry arrives (nine drives enabled) after ${t} s: $(grep -m1 '^make run: the JACO2' "$log" | cut -c1-90)"
	else
		bad "$sig: no telemetry of nine enabled drives within ${WAIT_UP} s" "$log"
	fi
	kill -s "$sig" "$sid" 2>/dev/null
	t=0
	while kill -0 "$sid" 2>/dev/null && [ $t -lt 300 ]; do sleep 0.1; t=$((t + 1)); done
	if kill -0 "$sid" 2>/dev/null; then
		bad "$sig: run.sh still running 30 s after the signal" "$log"
		kill -KILL -- -"$sid" 2>/dev/null
	else
		wait "$sid" 2>/dev/null
		rc=$?
		ok "$sig: run.sh exited (status $rc) $((t / 10)).$((t % 10)) s after the signal"
	fi
	sleep 0.5
	if [ -z "$(left "$sid")" ]; then
		ok "$sig: no process of its session is left"
	else
		bad "$sig: processes left: $(left "$sid" | tr '\n' ';')"
		kill -KILL -- -"$sid" 2>/dev/null
	fi
	grep -q 'nothing left running' "$log" && ok "$sig: says it stopped everything" ||
		bad "$sig: no closing message" "$log"
}

if [ "${1:-}" = "--inner" ] || ip link show vcan0 >/dev/null 2>&1 ||
	build/bin/jaco2-node --help 2>&1 | grep -q 'sim:'; then
	[ "${1:-}" = "--inner" ] && prefix="in the ${VCAN_ROUTE:-?} guest: " || prefix=""
	echo "@@ make_run: ${prefix}host/scripts/run.sh started, telemetry checked, stopped by SIGINT and by SIGTERM"
	one_run INT
	one_run TERM
	echo "$pass passed, $fail failed"
	[ $fail = 0 ]
	exit
fi
# Here run.sh itself picks its route (the simulated bus with jaco2-sim where
# it is built, else qemu); inside the guest it takes the guest's vcan0.
echo "@@ make_run: run.sh on the route it picks here (its 'ok INT' line names the bus) stopped by SIGINT; then on vcan0 inside the qemu guest, SIGINT and SIGTERM"
one_run INT
outer_pass=$pass outer_fail=$fail
inner=$TMP/inner.log
env VCAN_SMP="${VCAN_SMP:-2}" tests/vcan/run.sh --timeout 900 -- "$(pwd -P)/tests/telemetry/test_make_run.sh" --inner 2>&1 |
	grep -v '^@@ ' | tee "$inner" | grep -E '^(ok|FAIL|     \|)'
ip=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\1/p' "$inner")
if=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\2/p' "$inner")
[ -z "$ip" ] && { ip=0; if=1; echo "FAIL the guest run printed no result"; tail -n 20 "$inner"; }
echo "$((outer_pass + ip)) passed, $((outer_fail + if)) failed"
[ $((outer_fail + if)) = 0 ]
