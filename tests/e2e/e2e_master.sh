#!/usr/bin/env bash
# End-to-end: nine jaco2-node processes (the firmware core and its CANopen
# stack) on a real vcan0, brought up and driven by the host's CANopen master
# (build/bin/jaco2-master-demo). Runs itself through tests/vcan/run.sh.
#
#   tests/e2e/e2e_master.sh            (what tests/suites.txt runs)
#   tests/e2e/e2e_master.sh --inner    (already on a vcan0)
#
# Scenarios: bring-up of nine nodes; a multi-joint move that ends within
# 1 deg of its goal; a refused out-of-range target; a restart of the host
# that moves nothing; a killed node that makes the rest hold with an event
# naming it; CAN FD on the vcan (socketcan-fd:vcan0), and socketcan-fd refused
# on a classic interface. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
if [ "${1:-}" != "--inner" ]; then
	exec tests/vcan/run.sh --timeout 900 -- tests/e2e/e2e_master.sh --inner
fi

BUS=socketcan:vcan0
NODE=build/bin/jaco2-node
# Under qemu TCG on a loaded machine the guest's processes run late by
# hundreds of ms, at times seconds: node lost after 3 s, nodes watch the host
# with 4 s, SDO timeout 1 s, moves at half the caps. (The defaults are 350 ms,
# 500 ms, 200 ms and 95 %; the Check suites test those.)
MASTER_BIN=build/bin/jaco2-master-demo
MASTER() { "$MASTER_BIN" --heartbeat-timeout 3000 --host-watch 4000 --sdo-timeout 1000 --speed 0.5 "$@"; }
TMP=$(mktemp -d /tmp/e2e_master.XXXXXX)
export ASAN_OPTIONS=detect_leaks=0
pass=0
fail=0
declare -A PIDS

ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && sed 's/^/     | /' "$2" | tail -n 25; }

start_nodes() {
	local id
	for id in 1 2 3 4 5 6 7 8 9; do
		"$NODE" --bus "$BUS" --id "$id" >"$TMP/node$id.log" 2>&1 &
		PIDS[$id]=$!
	done
	sleep 1
}
stop_nodes() {
	local id
	for id in "${!PIDS[@]}"; do kill "${PIDS[$id]}" 2>/dev/null; done
	for id in "${!PIDS[@]}"; do wait "${PIDS[$id]}" 2>/dev/null; done
	PIDS=()
}
trap 'stop_nodes; rm -rf "$TMP"' EXIT

# position_deg of node N in the last status line of a log (no Python: its
# start-up alone takes many seconds under qemu TCG)
pos() { field "$1" "$2" position_deg; }
tgt() { field "$1" "$2" target_deg; }
field() { grep '^{"status"' "$1" | tail -n 1 | grep -o "\"node\": $2, [^}]*" |
	sed -n "s/.*\"$3\": \([-0-9.]*\).*/\1/p"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'; }
now() { date +%s.%N; }
took() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f s", b - a }'; }

echo "@@ e2e_master: nine jaco2-node on vcan0, host master at 100 Hz"
start_nodes

# 1. bring-up of the nine nodes
t=$(now)
if MASTER --bus "$BUS" status >"$TMP/up.log" 2>&1 &&
	grep -q '"event": "bringup_ok"' "$TMP/up.log" &&
	[ "$(grep '^{"status"' "$TMP/up.log" | grep -o '"drive": "operation enabled"' | wc -l)" = 9 ]; then
	ok "bring-up: nine nodes operation enabled in CSP ($(took "$t"))"
else
	bad "bring-up" "$TMP/up.log"
fi

# 2. a multi-joint move: the master's targets end exactly at the goals, the
#    actuators (the minimal board's plant) follow within 1 deg
t=$(now)
if MASTER --bus "$BUS" --hold 5 move 177 183 177 183 177 183 >"$TMP/move.log" 2>&1; then
	good=1
	i=1
	for g in 177 183 177 183 177 183; do
		p=$(pos "$TMP/move.log" $i)
		q=$(tgt "$TMP/move.log" $i)
		near "$q" "$g" 0.0005 || { good=0; echo "     joint $i target $q, goal $g"; }
		near "$p" "$g" 1.0 || { good=0; echo "     joint $i at $p, goal $g"; }
		i=$((i + 1))
	done
	if [ $good = 1 ]; then ok "move: six joints at their goals within 1 deg ($(took "$t"))"; else bad "move" "$TMP/move.log"; fi
else
	bad "move (exit status)" "$TMP/move.log"
fi

# 3. an out-of-range target is refused with a clear message
MASTER --bus "$BUS" joint 2 320 >"$TMP/refuse.log" 2>&1
rc=$?
if [ $rc = 2 ] && grep -q "refused: joint 2 target 320.000 deg is outside its software position limits 50.000 ... 310.000 deg" "$TMP/refuse.log"; then
	ok "refusal: joint 2 at 320 deg refused"
else
	bad "refusal (rc=$rc)" "$TMP/refuse.log"
fi

# 4. a restart of the host moves nothing
MASTER --bus "$BUS" status >"$TMP/r1.log" 2>&1
MASTER --bus "$BUS" --hold 0.5 status >"$TMP/r2.log" 2>&1
good=1
for i in 1 2 3 4 5 6; do
	a=$(pos "$TMP/r1.log" $i) && b=$(pos "$TMP/r2.log" $i) || { good=0; break; }
	near "$a" "$b" 0.2 || { good=0; echo "     joint $i: $a then $b"; }
done
if [ $good = 1 ]; then ok "host restart: no joint moved more than 0.2 deg"; else bad "host restart" "$TMP/r2.log"; fi

# 5. a killed node: the rest hold (quick stop active, powered), the event names it
MASTER --bus "$BUS" --hold 10 up >"$TMP/kill.log" 2>&1 &
mpid=$!
end=$((SECONDS + 120))
while [ $SECONDS -lt $end ] && ! grep -q '"bringup_ok"\|"bringup_failed"' "$TMP/kill.log"; do sleep 0.2; done
sleep 0.5
if kill -9 "${PIDS[4]}"; then echo "     node 4 (pid ${PIDS[4]}) killed"; else echo "     kill of node 4 (pid ${PIDS[4]}) failed"; fi
wait "$mpid"
rc=$?
if [ $rc = 2 ] && grep -q '"event": "node_lost", "node": 4' "$TMP/kill.log" &&
	grep -q '"event": "hold", "node": 4, .*"text": "nodes 1 2 3 5 6 7 8 9 hold (quick stop active, powered): node 4 lost' "$TMP/kill.log"; then
	ok "node loss: node 4 killed, the others hold, event names node 4"
else
	bad "node loss (rc=$rc)" "$TMP/kill.log"
fi
grep -h '"event": "hold"' "$TMP/kill.log" | head -n 1 | sed 's/^/@@ e2e_master: /' | cut -c1-160

# 6. CAN FD on SocketCAN (socketcan-fd:vcan0, the vcan's MTU 72): the nine
#    nodes and the master send their PDOs as FD frames, the master picks the
#    fd map (every field in one TPDO), the arm comes up and reports
stop_nodes
BUS=socketcan-fd:vcan0
start_nodes
if MASTER --bus "$BUS" status >"$TMP/fd.log" 2>&1 &&
	grep -q '"event": "bringup_ok".*(PDO map fd)' "$TMP/fd.log" &&
	[ "$(grep '^{"status"' "$TMP/fd.log" | grep -o '"drive": "operation enabled"' | wc -l)" = 9 ] &&
	near "$(pos "$TMP/fd.log" 2)" 180 1.0; then
	ok "CAN FD on vcan0: nine nodes up on the fd map, joint 2 at $(pos "$TMP/fd.log" 2) deg"
else
	bad "CAN FD on vcan0" "$TMP/fd.log"
fi

# 7. socketcan-fd on an interface that carries classic frames only (MTU 16):
#    refused, naming the fix
#    (a vcan is made with MTU 72: set to 16, a classic-only interface)
ip link add dev vcanc type vcan && ip link set vcanc mtu 16 && ip link set vcanc up
timeout 120 "$NODE" --bus socketcan-fd:vcanc --id 1 >"$TMP/classic.log" 2>&1
rc=$?
if [ $rc = 1 ] && grep -q "socketcan-fd:vcanc: the interface carries classic frames only (MTU not 72).*ip link set vcanc mtu 72.*or use socketcan:vcanc" "$TMP/classic.log"; then
	ok "socketcan-fd on a classic interface: refused, naming the fix"
else
	bad "socketcan-fd on a classic interface (rc=$rc)" "$TMP/classic.log"
fi

echo "e2e_master: $pass passed, $fail failed"
[ $fail = 0 ]
