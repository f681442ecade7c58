#!/usr/bin/env bash
# Suite "make_run": host/scripts/run.sh (what `make run` runs) started in the
# background in a session of its own, on the bus it picks; checks that the
# live view shows telemetry of nine enabled drives, sends SIGINT (Ctrl-C: to
# its process group, as a terminal does), and checks that it exits with
# status 0 and its closing line, that no process of its session is left and
# nothing of it in /tmp, and that its run folder (named at the start and at
# the exit) holds the bus's candump log, the LCM log, the daemon's events and
# each process's log, none empty. Then the same with SIGTERM to its process
# group. Where this kernel has no vcan, run.sh goes through qemu: one SIGINT
# run here (the guest must go), then both signals again inside the guest
# (tests/vcan/run.sh), where run.sh starts the nodes, the daemon and the view
# itself. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && tail -n 30 "$2" | sed 's/^/     | /'; }
. tests/telemetry/session.sh
TMP=$(mktemp -d /tmp/make_run.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
WAIT_UP=${MAKE_RUN_WAIT:-300}

left() { ps -o pid=,args= -s "$1" 2>/dev/null; }

# The run folder of a stopped run: named at the start and at the exit, holds
# every record, none empty; nothing of the run left in /tmp.
check_folder() { # SIGNAL LOG RUNDIR
	local sig=$1 log=$2 dir=$3 f missing="" tmpdir pid
	grep -q "^  run folder  *$dir " "$log" && ok "$sig: names its run folder at the start" ||
		bad "$sig: the start does not name the run folder $dir" "$log"
	grep -q "Run folder: $dir\$" "$log" && ok "$sig: names its run folder in the closing line" ||
		bad "$sig: the closing line does not name the run folder $dir" "$log"
	for f in can.log telemetry.lcm events.jsonl run.json logs/jaco2-telemetry.log logs/lcm-logger.log; do
		[ -s "$dir/$f" ] || missing="$missing $f"
	done
	[ -s "$dir/logs/jaco2-sim.log" ] || [ -s "$dir/logs/jaco2-node-1.log" ] || missing="$missing logs/<arm>.log"
	[ -z "$missing" ] && ok "$sig: the run folder holds can.log, telemetry.lcm, events.jsonl, run.json, logs/ ($(du -sk "$dir" | cut -f1) kB)" ||
		bad "$sig: missing or empty in $dir:$missing" "$log"
	# can.log in candump format, the LCM log a log (its magic first), events JSON
	if grep -qE '^\([0-9]+\.[0-9]{6}\) [a-z0-9]+ [0-9A-F]{3}#' "$dir/can.log" &&
		[ "$(head -c 4 "$dir/telemetry.lcm" | od -An -tx1 | tr -d ' ')" = eda1da01 ] &&
		grep -q '^{"utime": ' "$dir/events.jsonl"; then
		ok "$sig: can.log is candump format, telemetry.lcm an LCM log, events.jsonl JSON lines"
	else
		bad "$sig: a record of $dir is not in its format" "$dir/events.jsonl"
	fi
	tmpdir=$(sed -n 's/^  temporary  *\(\/tmp\/[^ ]*\) .*/\1/p' "$log")
	pid=$(sed -n 's/.*"daemon_pid": \([0-9]*\).*/\1/p' "$dir/run.json")
	# the channel file's folder as host/telemetry/command_channel.cpp names it
	local chdir=/tmp/jaco2-$(id -u)
	[[ ${XDG_RUNTIME_DIR:-} == /* ]] && chdir=$XDG_RUNTIME_DIR/jaco2
	if [ -n "$tmpdir" ] && [ ! -e "$tmpdir" ] && [ -n "$pid" ] &&
		[ ! -e "$chdir/telemetry-$pid.channel" ]; then
		ok "$sig: nothing left in /tmp ($tmpdir and the daemon's channel file are gone)"
	else
		bad "$sig: left in /tmp: '${tmpdir:-no temporary folder named}' or $chdir/telemetry-${pid:-?}.channel" "$log"
	fi
}

one_run() { # SIGNAL
	local sig=$1 log=$TMP/run-$1.log dir=$TMP/run-$1 sid t rc
	RUN_DIR=$dir in_session "$log" host/scripts/run.sh --plain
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
	# to the process group, as a terminal's Ctrl-C (run.sh leads its session)
	kill -s "$sig" -- -"$sid" 2>/dev/null
	t=0
	while kill -0 "$sid" 2>/dev/null && [ $t -lt 300 ]; do sleep 0.1; t=$((t + 1)); done
	if kill -0 "$sid" 2>/dev/null; then
		bad "$sig: run.sh still running 30 s after the signal" "$log"
		kill -KILL -- -"$sid" 2>/dev/null
	else
		wait "$sid" 2>/dev/null
		rc=$?
		local want=143
		[ "$sig" = INT ] && want=0
		[ "$rc" = "$want" ] && ok "$sig: run.sh exited with status $rc $((t / 10)).$((t % 10)) s after the signal" ||
			bad "$sig: run.sh exited with status $rc, not $want" "$log"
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
	check_folder "$sig" "$log" "$dir"
}

# make run on a terminal: make (a makefile of one recipe, run.sh, as the
# project's `run`) under a pseudo-terminal, Ctrl-C typed once telemetry
# shows: make must exit 0, with run.sh's closing line and no make error.
tty_run() {
	local log=$TMP/tty.log dir=$TMP/run-tty res pid
	printf 'run:\n\t@%s/host/scripts/run.sh --plain\n' "$(pwd -P)" >"$TMP/Makefile"
	RUN_DIR=$dir python3 -c '
import os, pty, select, sys, time
pid, fd = pty.fork()
if pid == 0:
    os.execvp("make", ["make", "--no-print-directory", "-f", sys.argv[1], "run"])
out, typed, end = b"", None, time.time() + float(sys.argv[2])
while time.time() < end:
    if select.select([fd], [], [], 0.2)[0]:
        try:
            chunk = os.read(fd, 4096)
        except OSError:
            break
        if not chunk:
            break
        out += chunk
    if typed is None and b"enabled=9/9" in out:
        os.write(fd, b"\x03")   # Ctrl-C, as typed
        typed = time.time()
        end = typed + 30
sys.stdout.write(out.decode("utf-8", "replace"))
_, st = os.waitpid(pid, 0)
print("\n@@ typed=%s make-status=%d" % (typed is not None, os.waitstatus_to_exitcode(st)))
' "$TMP/Makefile" "$WAIT_UP" >"$log" 2>&1 </dev/null
	res=$(sed -n 's/^@@ typed=\(.*\) make-status=\(.*\)$/\1 \2/p' "$log")
	if [ "$res" = "True 0" ] && grep -q 'Run folder: ' "$log" && ! grep -q 'make: \*\*\*' "$log"; then
		ok "make on a terminal, Ctrl-C: make exits 0, run.sh's closing line, no make error"
	else
		bad "make on a terminal, Ctrl-C: typed, make's status = '$res' (want 'True 0'), a closing line, no 'make: ***'" "$log"
	fi
	pid=$(sed -n 's/.*"daemon_pid": \([0-9]*\).*/\1/p' "$dir/run.json" 2>/dev/null)
	if [ -n "$pid" ] && [ "$pid" != 0 ] && ! kill -0 "$pid" 2>/dev/null; then
		ok "make on a terminal, Ctrl-C: the daemon (pid $pid) is gone"
	else
		bad "make on a terminal, Ctrl-C: daemon pid '${pid:-none}' still running or never started" "$log"
	fi
}

if [ "${1:-}" = "--inner" ] || ip link show vcan0 >/dev/null 2>&1 ||
	build/bin/jaco2-node --help 2>&1 | grep -q 'sim:'; then
	[ "${1:-}" = "--inner" ] && prefix="in the ${VCAN_ROUTE:-?} guest: " || prefix=""
	echo "@@ make_run: ${prefix}host/scripts/run.sh started, telemetry checked, stopped by SIGINT and by SIGTERM"
	one_run INT
	one_run TERM
	[ "${1:-}" = "--inner" ] || tty_run
	echo "$pass passed, $fail failed"
	[ $fail = 0 ]
	exit
fi
# Here run.sh itself picks its route (the simulated bus with jaco2-sim where
# it is built, else qemu); inside the guest it takes the guest's vcan0.
echo "@@ make_run: run.sh on the route it picks here (its 'ok INT' line names the bus) stopped by SIGINT; then on vcan0 inside the qemu guest, SIGINT and SIGTERM"
one_run INT
tty_run
outer_pass=$pass outer_fail=$fail
inner=$TMP/inner.log
env VCAN_SMP="${VCAN_SMP:-2}" tests/vcan/run.sh --timeout 900 -- "$(pwd -P)/tests/telemetry/test_make_run.sh" --inner 2>&1 |
	grep -v '^@@ ' | tee "$inner" | grep -E '^(ok|FAIL|     \|)'
ip=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\1/p' "$inner")
if=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\2/p' "$inner")
[ -z "$ip" ] && { ip=0; if=1; echo "FAIL the guest run printed no result"; tail -n 20 "$inner"; }
echo "$((outer_pass + ip)) passed, $((outer_fail + if)) failed"
[ $((outer_fail + if)) = 0 ]
