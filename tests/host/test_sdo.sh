#!/usr/bin/env bash
# Suite "host_sdo": `jaco2 sdo read|write` and `jaco2 scan` against the
# simulated arm (build/bin/jaco2-sim: nine nodes on a jaco2-bus of their own,
# sim:PATH): a read with name and unit, a write read back, writes refused
# before they go out (range, read-only) and by the node (--raw) with their
# abort codes named, an unknown object, a node that does not answer, and
# scan finding the nine nodes. Prints "N passed, N failed".
#
#   tests/host/test_sdo.sh           the simulated bus (what tests/suites.txt runs)
#   tests/host/test_sdo.sh --vcan    the same on a real vcan0 (tests/vcan/run.sh)
set -u
cd "$(dirname "$0")/../.."
if [ "${1:-}" = "--vcan" ]; then
	exec tests/vcan/run.sh --timeout 1800 -- tests/host/test_sdo.sh --inner-vcan
fi
J=${JACO2:-build/bin/jaco2}
SIM=build/bin/jaco2-sim
export ASAN_OPTIONS=detect_leaks=0
TMP=$(mktemp -d /tmp/host_sdo.XXXXXX)
BUS="sim:$TMP/bus"
# under qemu (the vcan route without a native vcan) everything runs late
SLOW=1
if [ "${1:-}" = "--inner-vcan" ]; then
	BUS=socketcan:vcan0
	[ "${VCAN_ROUTE:-}" = qemu ] && SLOW=10
fi
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }

"$SIM" --bus "$BUS" >"$TMP/sim.log" 2>&1 &
SIM_PID=$!
trap 'kill $SIM_PID 2>/dev/null; wait $SIM_PID 2>/dev/null; rm -rf "$TMP"' EXIT
# the nine nodes answer once they have booted
for _ in $(seq $((100 * SLOW))); do
	"$J" sdo read 9 0x1000 --bus "$BUS" --sdo-timeout 100 >/dev/null 2>&1 && break
	sleep 0.2
done
echo "@@ host_sdo: jaco2-sim on $BUS"

# run NAME WANT_RC STDOUT_PATTERN STDERR_PATTERN ARGS... : exit status, and
# both patterns (an empty pattern: that stream must be empty).
run() {
	local name=$1 want=$2 opat=$3 epat=$4 out err rc
	shift 4
	# a slow route gets a longer answer timeout (unless the case sets one)
	[ "$SLOW" -gt 1 ] && [ "$1" = sdo ] && ! grep -q -- --sdo-timeout <<<"$*" && set -- "$@" --sdo-timeout $((500 * SLOW))
	out=$(timeout $((60 * SLOW)) "$J" "$@" 2>"$TMP/err"); rc=$?
	err=$(cat "$TMP/err")
	if [ $rc -ne "$want" ]; then bad "$name: exit $rc, want $want (out: $out; err: $err)"; return; fi
	if [ -n "$opat" ]; then grep -qE -- "$opat" <<<"$out" || { bad "$name: stdout lacks /$opat/: $out"; return; }
	else [ -z "$out" ] || { bad "$name: printed on stdout: $out"; return; }; fi
	if [ -n "$epat" ]; then grep -qE -- "$epat" <<<"$err" || { bad "$name: stderr lacks /$epat/: $err"; return; }
	else [ -z "$err" ] || { bad "$name: printed on stderr: $err"; return; }; fi
	ok "$name"
}

run "read a string entry by name" 0 '^node 1 0x1008:00 Manufacturer device name = "JACO2 big actuator \(75 mm, joints 1-3\)"  \(VISIBLE_STRING, const\)$' '' \
	sdo read 1 0x1008:0 --bus "$BUS"
run "read with its unit: joint 2's lower limit" 0 '^node 2 0x607D:01 Software position limit: Min position limit = 50000 0.001 deg  \(INTEGER32, rw\)$' '' \
	sdo read 2 0x607D:1 --bus "$BUS"
run "read, the index without 0x and sub" 0 '^node 4 0x1017:00 Producer heartbeat time = 100 ms \(0x0064\)' '' \
	sdo read 4 1017 --bus="$BUS"
run "write" 0 '^node 4 0x1017:00 Producer heartbeat time := 250 ms \(0x00FA\)  written$' '' \
	sdo write 4 0x1017:0 250 --bus "$BUS"
run "the write read back" 0 '= 250 ms \(0x00FA\)' '' sdo read 4 0x1017:0 -b "$BUS"
run "write in hex" 0 ':= 100 ms \(0x0064\)  written' '' sdo write 4 0x1017:0 0x64 --bus "$BUS"
run "write above the type's range refused before it goes out" 1 '' \
	'0x1017:00 Producer heartbeat time: 70000 is above its range 0\.\.65535 ms: the node refuses it \(0x06090031 Value of parameter written too high \(download only\)\); nothing sent' \
	sdo write 1 0x1017:0 70000 --bus "$BUS"
run "write above the entry's range (per actuator kind) refused" 1 '' \
	'0x6080:00 Max motor speed: 9 is above its range 1\.\.6 rpm \(big actuator\): the node refuses it \(0x06090031 ' \
	sdo write 2 0x6080:0 9 --bus "$BUS"
run "write below the entry's range refused" 1 '' \
	'0x6080:00 Max motor speed: 0 is below its range 1\.\.[0-9]+ rpm \(finger actuator\): the node refuses it \(0x06090032 Value of parameter written too low' \
	sdo write 8 0x6080:0 0 --bus "$BUS"
run "write of a read-only entry refused" 1 '' \
	'0x6041:00 Statusword is read-only \(ro\): the node refuses a write \(0x06010002 Attempt to write a read only object\); nothing sent' \
	sdo write 1 0x6041:0 1 --bus "$BUS"
run "--raw write of a read-only entry: the node's abort, named" 2 '' \
	'^jaco2 sdo: node 1 0x6041:00 download: aborted by the node: 0x06010002 Attempt to write a read only object$' \
	sdo write 1 0x6041:0 --raw '01 00' --bus "$BUS"
run "--raw write out of range: the node's abort, named" 2 '' \
	'node 3 0x6080:00 download: aborted by the node: 0x0609003[01] ' \
	sdo write 3 0x6080:0 --raw '09 00 00 00' --bus "$BUS"
run "read of a write-only entry refused" 1 '' \
	'0x2030:00 Torque sensor zero is write-only: the node refuses a read \(0x06010001 Attempt to read a write only object\)' \
	sdo read 1 0x2030:0 --bus "$BUS"
run "unknown object: the node's abort, named" 2 '' \
	'^jaco2 sdo: node 1 0x5000:00 upload: aborted by the node: 0x06020000 Object does not exist in the object dictionary$' \
	sdo read 1 0x5000:0 --bus "$BUS"
run "unknown sub-index: the node's abort, named" 2 '' \
	'node 1 0x1018:09 upload: aborted by the node: 0x06090011 Sub-index does not exist' \
	sdo read 1 0x1018:9 --bus "$BUS"
run "unknown entry written without --raw: refused, says how" 1 '' \
	'0x5000:00 \(not in the JACO2 object dictionary\): its type is unknown here; give the bytes with --raw HEX' \
	sdo write 1 0x5000:0 5 --bus "$BUS"
run "--raw read prints the bytes" 0 '^node 7 0x1018:02 Identity object: Product code = \[4 bytes: 03 00 00 00\]' '' \
	sdo read 7 0x1018:2 --raw --bus "$BUS"
run "a node that is not there: timeout, says what to do" 2 '' \
	'node 42 0x1000:00 upload: no answer \(timeout\): 0x05040000 SDO protocol timed out \(is there a node with this ID on this bus\? `jaco2 scan' \
	sdo read 42 0x1000 --bus "$BUS" --sdo-timeout 100
run "bad node ID" 1 '' "node ID '200': expected 1\.\.127" sdo read 200 0x1000 --bus "$BUS"
run "bad address" 1 '' "object '0x1000-1': expected INDEX:SUB" sdo read 1 0x1000-1 --bus "$BUS"
run "not a number" 1 '' "'fast' is not a whole number \(decimal, or hex after 0x\) of UNSIGNED16 in ms" \
	sdo write 1 0x1017:0 fast --bus "$BUS"
run "missing VALUE" 1 '' 'write takes NODE INDEX:SUB VALUE, got 2 arguments' sdo write 1 0x1017:0 --bus "$BUS"
run "neither read nor write" 1 '' "expected read or write, got 'get'" sdo get 1 0x1000
run "bus that is not there: which, and how to start one" 2 '' \
	"sim:$TMP/none: connect: No such file or directory .*; start the simulated arm and its bus with .build/bin/jaco2-sim --bus sim:$TMP/none." \
	sdo read 1 0x1000 --bus "sim:$TMP/none"

# scan: the nine nodes, their NMT state and identity
out=$(timeout $((60 * SLOW)) "$J" scan --bus "$BUS" --sdo-timeout $((300 * SLOW)) 2>"$TMP/err"); rc=$?
rows=$(grep -cE '^ +[1-9]  pre-operational +0x00020192  0x00000000  0x0000000[123]  0x00010000  0x0000000[1-9]  JACO2 (big|small|finger) actuator' <<<"$out")
if [ $rc -eq 0 ] && [ "$rows" = 9 ] && grep -q "^9 nodes answered on $BUS (IDs 1-127)$" <<<"$out" &&
	[ "$(grep -c 'finger actuator' <<<"$out")" = 3 ]; then
	ok "scan finds the nine nodes with state and identity"
else
	bad "scan: exit $rc, $rows rows: $out $(cat "$TMP/err")"
fi
run "scan of a range" 0 '^3 nodes answered on .* \(IDs 4-6\)$' '' scan --bus "$BUS" --ids 4-6 --sdo-timeout $((300 * SLOW))
run "scan where nobody answers: exit 2, says what to do" 2 '^0 nodes answered' \
	'no node answered on .* \(IDs 20-30\): is the arm on this bus and powered\?' \
	scan --bus "$BUS" --ids 20-30 --listen 0 --sdo-timeout 50
# A heartbeat with no SDO server behind it (the host's ID 127, as a master
# sends): not counted as a node, named after the count.
case $BUS in
sim:*) hbif="interface='jaco2sim', channel='${BUS#sim:}'" ;;
*) hbif="interface='socketcan', channel='${BUS#socketcan:}'" ;;
esac
build/venv/bin/python -c "
import can, time
with can.Bus($hbif) as b:
    end = time.monotonic() + $((20 * SLOW))
    while time.monotonic() < end:
        b.send(can.Message(arbitration_id=0x77F, data=[0x05], is_extended_id=False))
        time.sleep(0.05)
" >"$TMP/hb.err" 2>&1 &
hb=$!
sleep 1
run "scan beside a master's heartbeat: 127 not counted, named" 0 \
	"^0 nodes answered on .* \(IDs 100-127\); heartbeat only: 127 \(the host's ID: a master's heartbeat\)$" '' \
	scan --bus "$BUS" --ids 100-127 --sdo-timeout $((300 * SLOW))
kill $hb 2>/dev/null
wait $hb 2>/dev/null
run "scan --ids bad" 1 '' "--ids '9-1': expected A-B" scan --ids 9-1
run "scan --sdo-timeout bad" 1 '' "--sdo-timeout '0': expected 10\.\.60000 ms" scan --sdo-timeout=0

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
