#!/usr/bin/env bash
# End-to-end: nine jaco2-node processes (the firmware core and its CANopen
# stack) on a real vcan0, brought up and driven by the host's CANopen master
# (build/opt/bin/jaco2-master-demo). Runs itself through tests/vcan/run.sh.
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
# The optimised builds (build/opt/bin, no sanitizers): under qemu TCG the
# sanitized nodes and master made this suite 213 s against 159 (and 73 with
# the checks below in one awk per log); the sanitized ones run the same code
# on the simulated bus in the other suites (sim_scenarios, host_examples, faults).
NODE=build/opt/bin/jaco2-node
# Under qemu TCG on a loaded machine the guest's processes run late by
# hundreds of ms, at times seconds: node lost after 3 s, nodes watch the host
# with 4 s, SDO timeout 1 s, moves at half the caps. (The defaults are 350 ms,
# 500 ms, 200 ms and 95 %; the Check suites test those.)
MASTER_BIN=build/opt/bin/jaco2-master-demo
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
	pause 1
}
stop_nodes() {
	local id
	for id in "${!PIDS[@]}"; do kill "${PIDS[$id]}" 2>/dev/null; done
	for id in "${!PIDS[@]}"; do wait "${PIDS[$id]}" 2>/dev/null; done
	PIDS=()
}
trap 'stop_nodes; rm -rf "$TMP"' EXIT

# Every process started in the guest costs about half a second under qemu
# TCG (its binary and libraries translated anew): the checks read a log once,
# in one awk, and time with bash's own clock. (Six joints checked with a
# grep, sed and awk pipeline each took about 30 s.)
# status LOG: "NODE TARGET_DEG POSITION_DEG" ("?" where missing) for every node of the last
# status line (no Python: its start-up alone takes many seconds there)
status() {
	awk '/^\{"status"/ { line = $0 }
	     END { n = split(line, part, /"node": /)
	           for (i = 2; i <= n; i++) {
	             t = p = "?"
	             if (match(part[i], /"target_deg": [-0-9.]+/)) t = substr(part[i], RSTART + 14, RLENGTH - 14)
	             if (match(part[i], /"position_deg": [-0-9.]+/)) p = substr(part[i], RSTART + 16, RLENGTH - 16)
	             print part[i] + 0, t, p } }' "$1"
}
# read_status LOG: TGT[n] and POS[n] of every node in the log's last status line
declare -A TGT POS
read_status() {
	TGT=() POS=()
	local id t p
	while read -r id t p; do TGT[$id]=$t POS[$id]=$p; done < <(status "$1")
}
# near A B TOL: |A - B| <= TOL, both numbers with up to 3 decimals (what the
# status lines print), in bash's integers
mdeg() {
	local v=$1 sign=1 int frac
	[[ $v =~ ^-?[0-9]+(\.[0-9]{1,3})?$ ]] || return 1
	[[ $v == -* ]] && sign=-1 v=${v#-}
	int=${v%%.*} frac=000
	[[ $v == *.* ]] && frac=${v#*.}000
	echo $((sign * (10#$int * 1000 + 10#${frac:0:3})))
}
near() {
	local a b t
	a=$(mdeg "$1") && b=$(mdeg "$2") && t=$(mdeg "$3") || return 1
	local d=$((a - b))
	((d < 0)) && d=$((-d))
	((d <= t))
}
# now, since and pause without a process
. tests/tools/clock.sh
took() { echo "$(since "$1") s"; }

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
	read_status "$TMP/move.log"
	for g in 177 183 177 183 177 183; do
		q=${TGT[$i]:-} p=${POS[$i]:-}
		near "$q" "$g" 0 || { good=0; echo "     joint $i target $q, goal $g"; }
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
read_status "$TMP/r1.log"
declare -A BEFORE
for i in 1 2 3 4 5 6; do BEFORE[$i]=${POS[$i]:-}; done
read_status "$TMP/r2.log"
for i in 1 2 3 4 5 6; do
	a=${BEFORE[$i]} b=${POS[$i]:-}
	near "$a" "$b" 0.2 || { good=0; echo "     joint $i: '$a' then '$b'"; }
done
if [ $good = 1 ]; then ok "host restart: no joint moved more than 0.2 deg"; else bad "host restart" "$TMP/r2.log"; fi

# 5. a killed node: the rest hold (quick stop active, powered), the event names it
MASTER --bus "$BUS" --hold 10 up >"$TMP/kill.log" 2>&1 &
mpid=$!
end=$((SECONDS + 120))
while [ $SECONDS -lt $end ]; do
	log=$(<"$TMP/kill.log")
	[[ $log == *'"bringup_ok"'* || $log == *'"bringup_failed"'* ]] && break
	pause 0.2
done
pause 0.5
if kill -9 "${PIDS[4]}"; then echo "     node 4 (pid ${PIDS[4]}) killed"; else echo "     kill of node 4 (pid ${PIDS[4]}) failed"; fi
# the master holds the rest until its --hold ends or it is stopped: once it
# has said so, stopped as a user would (SIGTERM), it exits 2 (a node lost)
end=$((SECONDS + 60))
while [ $SECONDS -lt $end ]; do
	log=$(<"$TMP/kill.log")
	[[ $log == *'"event": "hold", "node": 4,'* ]] && break
	pause 0.2
done
pkill -TERM -f "^$MASTER_BIN .*--hold 10 up\$"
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
	read_status "$TMP/fd.log" && near "${POS[2]:-}" 180 1.0; then
	ok "CAN FD on vcan0: nine nodes up on the fd map, joint 2 at ${POS[2]} deg"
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
