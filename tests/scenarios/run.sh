#!/usr/bin/env bash
# Integration scenarios of the simulated arm (build/bin/jaco2-sim) driven
# over CAN with CANopen by build/tests/scn_driver, and the launcher's
# process handling.
#
#   tests/scenarios/run.sh            sim bus, lockstep clock (the scenarios,
#                                     determinism, speed) + process handling
#   tests/scenarios/run.sh --vcan     the same scenarios but thermal on a
#                                     real vcan0 (through tests/vcan/run.sh),
#                                     real time
#   tests/scenarios/run.sh --inner    (what --vcan runs inside the runner)
#   SCENARIOS="hold speed" tests/scenarios/run.sh    a subset
#
# Prints one line per check and "N passed, N failed"; exit 1 on a failure.
set -u
cd "$(dirname "$0")/../.."
mode=sim
case "${1:-}" in
--vcan) VCAN_SMP=${VCAN_SMP:-2} exec tests/vcan/run.sh --timeout 900 --env SCENARIOS -- tests/scenarios/run.sh --inner ;;
--inner) mode=vcan ;;
"") ;;
*) echo "usage: $0 [--vcan]" >&2; exit 2 ;;
esac

pass=0
fail=0
ok() { pass=$((pass + 1)); echo "PASS $1"; }
ko() { fail=$((fail + 1)); echo "FAIL $1"; }
T=$(mktemp -d /tmp/scn.XXXXXX)
SIM=build/bin/jaco2-sim
# real time in the vcan guest (qemu TCG): the optimised build without
# sanitizers, since nine sanitized 1 kHz nodes do not keep up there
[ "$mode" = vcan ] && SIM=build/opt/bin/jaco2-sim
DRV=build/tests/scn_driver
# lockstep: the nine nodes and the bus in one process (jaco2-sim
# --one-process, the same frames, faster); the determinism checks run the
# other mode too and compare. The process handling below needs a process per node.
ONE=--one-process
launched=()
cleanup() {
	for p in "${launched[@]}"; do kill "$p" 2>/dev/null; done
	wait 2>/dev/null
	rm -rf "$T"
}
trap cleanup EXIT

# the options each scenario needs from the simulator
opts_of() {
	case $1 in
	finger) echo "-o 1:10" ;;
	# a warm room (50 degC); the air around finger 1 at 160 degC from 20 s:
	# heat the current does not make (docs/simulation.md, section 6)
	thermal) if [ "$mode" = vcan ]; then echo "-o 1:10 -a 62 -a 7:200@3"; else echo "-o 1:10 -a 50 -a 7:160@20"; fi ;;
	torque) echo "-p 0,180,180,0,0,180" ;;
	*) echo "" ;;
	esac
}

# run_scn NAME SCENARIO LOG [extra jaco2-sim options]: prints the driver's
# output; status of the driver
run_scn() {
	local name=$1 scn=$2 log=$3
	shift 3
	local bus sim_pid rc
	if [ "$mode" = vcan ]; then
		bus=socketcan:vcan0
		# shellcheck disable=SC2046
		$SIM -b $bus -L "$log" $(opts_of "$scn") "$@" 2>"$T/$name.err" &
		sim_pid=$!
		sleep 1.5
	else
		bus=sim:$T/$name.bus
		# shellcheck disable=SC2046
		$SIM -b "$bus" -c lockstep -H 1 -L "$log" $(opts_of "$scn") ${ONE:+$ONE} "$@" 2>"$T/$name.err" &
		sim_pid=$!
		for _ in $(seq 200); do [ -S "$T/$name.bus" ] && break; sleep 0.05; done
	fi
	launched+=("$sim_pid")
	timeout 900 $DRV --bus "$bus" "$scn" >"$T/$name.out" 2>&1
	rc=$?
	kill -TERM "$sim_pid" 2>/dev/null
	wait "$sim_pid" 2>/dev/null
	sed 's/^/    /' "$T/$name.out"
	grep -h 'real time' "$T/$name.err" | grep jaco2-sim | sed 's/^/    /'
	[ "$rc" = 0 ] || tail -5 "$T/$name.err" | sed 's/^/    sim: /'
	return $rc
}

# On the vcan every scenario but thermal: its heat takes 60-100 s to reach
# the fault whatever the room (the air's 200 degC is jaco2-sim's most, the
# winding's time constant the rest), all of it real time under qemu TCG, and
# nothing in it depends on the bus; the lockstep run checks it
# (SCENARIOS=thermal tests/scenarios/run.sh --vcan runs it there too).
if [ "$mode" = vcan ]; then
	SCENARIOS=${SCENARIOS:-hold speed finger limit torque}
else
	SCENARIOS=${SCENARIOS:-hold speed finger thermal limit torque}
fi
for s in $SCENARIOS; do
	t0=$(date +%s.%N)
	if run_scn "$s" "$s" "$T/$s.log"; then
		ok "scenario $s ($mode) $(tail -1 "$T/$s.out")"
	else
		ko "scenario $s ($mode) $(tail -1 "$T/$s.out")"
	fi
	echo "    $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f s of real time", b - a }')"
	if [ "$s" = thermal ] && [ "$mode" = sim ]; then
		sp=$(grep -ho '([0-9.]*x real time)' "$T/$s.err" | tail -1)
		echo "@@ sim_scenarios: lockstep thermal hold, 9 nodes + driver: $sp"
	fi
done

if [ "$mode" = sim ]; then
	# two lockstep runs of the same scenario, one in one process and one with
	# a process per node: byte-identical frame logs; another seed: different
	# (the sensors' noise reaches the PDOs)
	run_scn det1 torque "$T/det1.log" -s 7 >/dev/null
	ONE='' run_scn det2 torque "$T/det2.log" -s 7 >/dev/null
	run_scn det3 torque "$T/det3.log" -s 8 >/dev/null
	# After the driver has left, the nine nodes go on in lockstep until the
	# launcher stops them, a real-time moment: compare what both logs hold,
	# up to the earlier one's last time stamp (the driver's whole scenario).
	last_ts() { tail -1 "$1" | sed 's/^(\([0-9.]*\)).*/\1/'; }
	upto() { awk -v t="$2" '{ s = substr($1, 2, length($1) - 2) + 0; if (s < t) print }' "$1"; }
	te=$(printf '%s\n%s\n' "$(last_ts "$T/det1.log")" "$(last_ts "$T/det2.log")" | sort -g | head -1)
	upto "$T/det1.log" "$te" >"$T/det1.cut"
	upto "$T/det2.log" "$te" >"$T/det2.cut"
	upto "$T/det3.log" "$te" >"$T/det3.cut"
	n1=$(wc -l <"$T/det1.cut")
	host_end=$(grep -n ' 6[0-9A-F][0-9A-F]#' "$T/det1.log" | tail -1 | cut -d: -f1)
	if [ "$n1" -gt 1000 ] && [ "$n1" -ge "${host_end:-999999}" ] && cmp -s "$T/det1.cut" "$T/det2.cut"; then
		ok "two lockstep runs (seed 7; one process, a process per node) give byte-identical logs ($n1 frames up to ${te} s, the scenario's last request at line $host_end)"
	else
		ko "two lockstep runs differ or are short ($n1 frames up to $te s, last request at line ${host_end:-?}): $(cmp "$T/det1.cut" "$T/det2.cut" 2>&1)"
	fi
	if ! cmp -s "$T/det1.cut" "$T/det3.cut"; then
		ok "another seed gives another log"
	else
		ko "seed 8 gave the same log as seed 7"
	fi
	# the bus loses a share of frames (seeded, from the start): the log holds
	# what was delivered; the same seed loses the same frames (in both modes)
	for r in 1 2; do
		o=; [ $r = 1 ] && o=$ONE
		$SIM -b "sim:$T/drop$r.bus" -c lockstep -u 2 -f drop:50 -s 3 -L "$T/drop$r.log" $o 2>"$T/drop$r.err"
	done
	nd=$(wc -l <"$T/drop1.log")
	if [ "$nd" -ge 60 ] && [ "$nd" -le 120 ] && cmp -s "$T/drop1.log" "$T/drop2.log"; then
		ok "drop:50 (lockstep, 2 s): $nd of 180 heartbeats delivered, the same in two runs"
	else
		ko "drop:50: $nd of 180 frames delivered; runs equal: $(cmp "$T/drop1.log" "$T/drop2.log" 2>&1 || true)"
	fi
	grep -h 'real time' "$T/drop1.err" | grep jaco2-sim | sed 's/^/    /'
	# bit errors: each hit frame is sent again, so every heartbeat arrives,
	# later; the same seed gives the same log
	for r in 1 2; do
		o=; [ $r = 1 ] && o=$ONE
		$SIM -b "sim:$T/err$r.bus" -c lockstep -u 2 -f corrupt:20 -s 3 -L "$T/err$r.log" $o 2>"$T/err$r.err"
	done
	ne=$(wc -l <"$T/err1.log")
	if [ "$ne" -ge 175 ] && cmp -s "$T/err1.log" "$T/err2.log" && ! cmp -s "$T/err1.log" "$T/drop1.log"; then
		ok "corrupt:20 (lockstep, 2 s): $ne heartbeats delivered (retransmitted), the same in two runs"
	else
		ko "corrupt:20: $ne frames delivered; runs equal: $(cmp "$T/err1.log" "$T/err2.log" 2>&1 || true)"
	fi
fi

# ---- process handling ----
bus_arg() { if [ "$mode" = vcan ]; then echo socketcan:vcan0; else echo "sim:$T/$1.bus"; fi; }
pids_of() { sed -n 's/.*pids //p' "$1" 2>/dev/null | head -1; }
wait_pids() { for _ in $(seq 100); do [ -n "$(pids_of "$1")" ] && return 0; sleep 0.05; done; return 1; }
alive_count() { local n=0; for p in $1; do kill -0 "$p" 2>/dev/null && n=$((n + 1)); done; echo $n; }
# nine pids, or the checks below would pass on nothing
nine() { [ "$(echo "$1" | wc -w)" = 9 ] || { ko "launcher did not list nine node pids: '$1'"; return 1; }; }

# killing one node leaves the others running (and on the bus)
b=$(bus_arg kill)
$SIM -b "$b" -L "$T/kill.log" 2>"$T/kill.err" &
sp=$!
launched+=("$sp")
wait_pids "$T/kill.err"
sleep 1
pids=$(pids_of "$T/kill.err")
nine "$pids"
p3=$(echo "$pids" | awk '{ print $3 }')
kill -KILL "$p3"
tk=$EPOCHREALTIME
# node 3's last heartbeats may reach the log late (a guest under TCG held
# six of them, 0.6 s, past a fixed wait; with two CPUs a frame waits in its
# CPU's queue while the other CPU's frames pass): its count is taken once
# node 2 has sent three heartbeats without one more of node 3's, and "silent"
# means none stamped after the kill (the log's times are the bus's, on
# SocketCAN the kernel's when the frame reached the logger's socket)
after_kill() { awk -v t="$tk" -v id=" $1#" 'index($0, id) { s = substr($1, 2, length($1) - 2) + 0; if (s > t) n++ } END { print n + 0 }' "$T/kill.log"; }
d1=-1 c0=0
for _ in $(seq 150); do
	sleep 0.1
	d=$(grep -c ' 703#' "$T/kill.log") c=$(grep -c ' 702#' "$T/kill.log")
	if [ "$d" != "$d1" ]; then d1=$d c0=$c; elif [ "$c" -ge $((c0 + 3)) ]; then break; fi
done
c1=$(grep -c ' 702#' "$T/kill.log")
# node 2 heartbeats on (within 1.5 s, up to 15 s where qemu holds the bus up)
for _ in $(seq 150); do
	sleep 0.1
	c2=$(grep -c ' 702#' "$T/kill.log")
	[ "$c2" -gt $((c1 + 2)) ] && break
done
sleep 0.3
c2=$(grep -c ' 702#' "$T/kill.log")
d2=$(grep -c ' 703#' "$T/kill.log")
late3=$(after_kill 703) late2=$(after_kill 702)
if [ "$(alive_count "$pids")" = 8 ] && kill -0 "$sp" 2>/dev/null && [ "$c2" -gt "$c1" ] && [ "$late2" -gt 0 ] && [ "$late3" = 0 ]; then
	ok "node 3 killed: 8 nodes and the launcher go on, node 2 still heartbeats ($c1 -> $c2, $late2 sent after the kill), node 3 is silent (none after the kill; $d1 -> $d2 logged)"
else
	ko "after killing node 3: $(alive_count "$pids") nodes alive, heartbeats of 2: $c1 -> $c2 ($late2 after the kill), of 3: $d1 -> $d2 ($late3 after the kill)"
fi
if grep -q 'node 3 (pid [0-9]*) killed by signal 9.*; the others go on' "$T/kill.err"; then
	ok "the launcher reports the killed node"
else
	ko "no report of the killed node: $(cat "$T/kill.err")"
fi
# SIGTERM stops everything: no process left
kill -TERM "$sp"
wait "$sp"
rc=$?
sleep 0.2
left=$(alive_count "$pids")
busleft=0
[ "$mode" = sim ] && busleft=$(pgrep -f "jaco2-bus.*$T/kill.bus" | wc -l)
if [ "$rc" = 0 ] && [ "$left" = 0 ] && [ "$busleft" = 0 ]; then
	ok "SIGTERM: exit 0, no node or bus process left"
else
	ko "SIGTERM: exit $rc, $left nodes and $busleft bus processes left"
fi

# SIGINT (Ctrl-C) the same, and a killed launcher leaves no orphans
b=$(bus_arg int)
$SIM -b "$b" 2>"$T/int.err" &
sp=$!
wait_pids "$T/int.err"
sleep 0.5
pids=$(pids_of "$T/int.err")
nine "$pids"
kill -INT "$sp"
wait "$sp"
rc=$?
sleep 0.2
if [ "$rc" = 0 ] && [ "$(alive_count "$pids")" = 0 ]; then
	ok "SIGINT: exit 0, every node stopped"
else
	ko "SIGINT: exit $rc, $(alive_count "$pids") nodes left"
fi
b=$(bus_arg orphan)
$SIM -b "$b" 2>"$T/orphan.err" &
sp=$!
wait_pids "$T/orphan.err"
sleep 0.5
pids=$(pids_of "$T/orphan.err")
nine "$pids"
kill -KILL "$sp"
wait "$sp" 2>/dev/null
for _ in $(seq 50); do [ "$(alive_count "$pids")" = 0 ] && break; sleep 0.1; done
busleft=0
[ "$mode" = sim ] && busleft=$(pgrep -f "jaco2-bus.*$T/orphan.bus" | wc -l)
if [ "$(alive_count "$pids")" = 0 ] && [ "$busleft" = 0 ]; then
	ok "launcher killed with SIGKILL: its nodes and bus stop too (no orphans)"
else
	ko "launcher killed: $(alive_count "$pids") nodes and $busleft bus processes left"
fi

# a sensor failure and a cut node, injected at a time
b=$(bus_arg faults)
$SIM -b "$b" -L "$T/faults.log" -f sensor:4:encoder@0.5 -f cut:5@0.5 2>"$T/faults.err" &
sp=$!
launched+=("$sp")
wait_pids "$T/faults.err"
# 2 s of heartbeats: node 6 sends 15 or more (up to 20 s where qemu runs slow)
for _ in $(seq 200); do
	sleep 0.1
	[ "$(grep -c ' 706#' "$T/faults.log")" -ge 20 ] && break
done
kill -TERM "$sp"
wait "$sp"
if grep -q ' 084#0073' "$T/faults.log"; then
	ok "sensor:4:encoder: node 4 sends EMCY 0x7300 (sensor fault)"
else
	ko "no sensor EMCY from node 4: $(grep ' 084#' "$T/faults.log" | head -3)"
fi
n5=$(grep -c ' 705#' "$T/faults.log")
n6=$(grep -c ' 706#' "$T/faults.log")
if [ "$n6" -ge 15 ] && [ "$n5" -le 8 ]; then
	ok "cut:5@0.5: node 5 went silent ($n5 heartbeats, node 6 $n6)"
else
	ko "cut:5: node 5 sent $n5 heartbeats, node 6 $n6"
fi

# arguments
$SIM --help 2>"$T/help" >/dev/null
if grep -q '^Usage: jaco2-sim' "$T/help" && grep -q 'Examples:' "$T/help"; then
	ok "--help: usage with examples on stderr"
else
	ko "--help: $(head -2 "$T/help")"
fi
check_bad() {
	local want=$1
	shift
	"$SIM" "$@" >/dev/null 2>"$T/bad"
	local rc=$?
	if [ "$rc" = 1 ] && grep -q -- "$want" "$T/bad"; then
		ok "jaco2-sim $* -> exit 1, '$want'"
	else
		ko "jaco2-sim $* -> exit $rc: $(head -1 "$T/bad")"
	fi
}
check_bad "--bus is required"
check_bad "bad bus spec" -b foo:bar
check_bad "bad pose" -b sim:/tmp/x -p 1,2,3
check_bad "bad clock" -b sim:/tmp/x -c fast
check_bad "lockstep needs the simulated bus" -b socketcan:vcan0 -c lockstep
check_bad "drop needs the simulated bus" -b socketcan:vcan0 -f drop:5
check_bad "corrupt needs the simulated bus" -b socketcan:vcan0 -f corrupt:5
check_bad "drop:PCT or corrupt:PCT, 0-100" -b sim:/tmp/x -f corrupt:150
check_bad "bad fault" -b sim:/tmp/x -f sensor:3:magnet
check_bad "bad fault" -b sim:/tmp/x -f cut:12
check_bad "bad rate" -b sim:/tmp/x -r 7
check_bad "not possible" -b sim:/tmp/x -p 180,20,180,180,180,180
check_bad "unrecognized option" -b sim:/tmp/x --frobnicate
check_bad "one-process needs --clock lockstep" -b sim:/tmp/x --one-process
if [ "$mode" = sim ]; then
	build/bin/jaco2-bus --lockstep "$T/busy.bus" 2>/dev/null &
	bp=$!
	launched+=("$bp")
	for _ in $(seq 100); do [ -S "$T/busy.bus" ] && break; sleep 0.05; done
	check_bad "one already serves" -b "sim:$T/busy.bus" -c lockstep --one-process
	kill "$bp" 2>/dev/null
fi

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
