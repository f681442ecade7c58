#!/usr/bin/env bash
# The simulated bus end to end: build/bin/jaco2-bus with real clients over
# its Unix socket -- delivery, arbitration, lockstep determinism, faults and
# control commands, the bridge, bad input. Closing line: "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
BUS=build/bin/jaco2-bus
BRIDGE=build/bin/jaco2-bus-bridge
TR=build/tests/simbus_traffic
T=$(mktemp -d /tmp/simbus-suite.XXXXXX)
pass=0
fail=0
pids=()
cleanup() {
	for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
	wait 2>/dev/null
	rm -rf "$T"
}
trap cleanup EXIT

ok() { pass=$((pass + 1)); echo "PASS $1"; }
ko() { fail=$((fail + 1)); echo "FAIL $1: $2"; }
# expect NAME COND_CMD... : passes when the command succeeds
expect() { local n=$1; shift; if "$@"; then ok "$n"; else ko "$n" "$*"; fi; }

# start_bus NAME ARGS... : runs the bus on $T/NAME.sock, waits for its socket
start_bus() {
	local name=$1; shift
	"$BUS" "$@" "$T/$name.sock" 2>"$T/$name.err" &
	local pid=$!
	pids+=("$pid")
	for _ in $(seq 100); do [ -S "$T/$name.sock" ] && break; sleep 0.05; done
	eval "${name}_pid=$pid"
}
wait_pid() { # wait_pid PID SECONDS
	for _ in $(seq $(($2 * 20))); do kill -0 "$1" 2>/dev/null || { wait "$1" 2>/dev/null; return 0; }; sleep 0.05; done
	return 1
}

# --- real-time delivery --------------------------------------------------------
start_bus rt -L "$T/rt.log"
"$TR" -b "sim:$T/rt.sock" -n listener -c 0 -w 1500 2>"$T/listener.err" &
lp=$!
sleep 0.3
"$TR" -b "sim:$T/rt.sock" -n talker -c 50 -p 2000 -l r -w 100 2>"$T/talker.err"
wait "$lp"
expect "realtime: every frame reaches the other client" grep -q "listener: sent 0 received 50" "$T/listener.err"
expect "realtime: the log holds every frame" test "$(grep -c ' sim0 100#' "$T/rt.log" 2>/dev/null || echo 0)" = 50
# the sender does not get its own frames back (SocketCAN's default)
expect "realtime: no echo to the sender" grep -q "talker: sent 50 received 0" "$T/talker.err"
stats=$("$BUS" ctl "$T/rt.sock" stats)
expect "ctl stats counts the frames" grep -q "^frames 50 " <<<"$stats"
load=$("$BUS" ctl "$T/rt.sock" load)
expect "ctl load answers" grep -qE '^load [0-9.]+% frames [0-9]+ bits [0-9]+' <<<"$load"

# the lockstep loop (canbus_done + CANBUS_TICK) on a real-time bus: ticks
# kept by the library on the wall clock, 20 steps of 10 ms
"$TR" -b "sim:$T/rt.sock" -A -n stepper -i 0x321 -c 20 -p 10000 -q
span=$(awk '/ sim0 321#/ { t = substr($1, 2, length($1) - 2) + 0; if (!n++) a = t; b = t } END { printf "%d", (b - a) * 1000 }' "$T/rt.log")
# (190 ms when nothing stalls; a stalled step is caught up on the wall clock, so
# a loaded machine gives less, never much more; unpaced steps would give ~0)
expect "local ticks: 20 steps of 10 ms span ${span} ms (190 expected)" awk -v s="$span" 'BEGIN { exit !(s >= 100 && s <= 400) }'

# receive filters: a listener of 0x100..0x10F only
"$TR" -b "sim:$T/rt.sock" -n picky -F 100:7F0 -c 0 -w 3000 -P 2>"$T/picky.err" >"$T/picky.out" &
pk=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q picky && break; sleep 0.05; done
"$TR" -b "sim:$T/rt.sock" -n mixed -i 0x0F8 -k 32 -c 64 -p 500 -q
wait "$pk"
expect "filters: only 0x100..0x10F arrive (32 of 64)" bash -c "grep -q 'received 32' '$T/picky.err' && ! grep -qvE ' 10[0-9A-F]#' '$T/picky.out'"

# --- control commands and bad input ----------------------------------------------
out=$("$BUS" ctl "$T/rt.sock" frobnicate 2>&1); rc=$?
expect "ctl: unknown command is refused" test "$rc" = 1
expect "ctl: ... with a clear message" grep -q "unknown command 'frobnicate'" <<<"$out"
out=$("$BUS" ctl "$T/rt.sock" drop 150 2>&1); rc=$?
expect "ctl: drop 150 is refused" bash -c "[ $rc = 1 ] && grep -q 'PERCENT 0..100' <<<\"\$0\"" "$out"
out=$("$BUS" ctl "$T/rt.sock" cut nobody 2>&1); rc=$?
expect "ctl: cut of an unknown client is refused" bash -c "[ $rc = 1 ] && grep -q \"no client 'nobody'\" <<<\"\$0\"" "$out"
out=$("$BUS" ctl "$T/nope.sock" load 2>&1); rc=$?
expect "ctl: no bus there" bash -c "[ $rc = 1 ] && grep -q 'connect: No such file' <<<\"\$0\"" "$out"
out=$("$TR" -b "sim:$T/rt.sock" -n fd -f -c 1 2>&1); rc=$?
expect "an FD frame on a classic bus is refused" bash -c "[ $rc = 1 ] && grep -q 'CAN FD frame on a bus without CAN FD' <<<\"\$0\"" "$out"
out=$("$TR" -b "bogus" -c 1 2>&1); rc=$?
expect "a bad spec is refused" bash -c "[ $rc = 1 ] && grep -q \"bad bus spec 'bogus'\" <<<\"\$0\"" "$out"
out=$("$BUS" "$T/rt.sock" 2>&1); rc=$?
expect "a second bus on the same socket is refused" bash -c "[ $rc = 1 ] && grep -q 'already running' <<<\"\$0\"" "$out"
out=$("$BUS" -b 2000000 "$T/x.sock" 2>&1); rc=$?
expect "a 2 Mbit/s nominal rate is refused" bash -c "[ $rc = 1 ] && grep -q \"bitrate '2000000': expected 1..1000000 bit/s\" <<<\"\$0\"" "$out"
out=$("$BUS" -b 0 "$T/x.sock" 2>&1); rc=$?
expect "a nominal rate of 0 is refused, not taken for 1 Mbit/s" bash -c "[ $rc = 1 ] && [ ! -e '$T/x.sock' ] && grep -q \"bitrate '0': expected 1..1000000 bit/s\" <<<\"\$0\"" "$out"
out=$("$BUS" --dbitrate=0 "$T/x.sock" 2>&1); rc=$?
expect "a data rate of 0 is refused" bash -c "[ $rc = 1 ] && grep -q \"dbitrate '0': expected 1..15000000 bit/s\" <<<\"\$0\"" "$out"
out=$("$BUS" -D 20000000 "$T/x.sock" 2>&1); rc=$?
expect "a 20 Mbit/s data rate is refused" bash -c "[ $rc = 1 ] && grep -q \"dbitrate '20000000': expected 1..15000000\" <<<\"\$0\"" "$out"
out=$("$BUS" -D 500000 "$T/x.sock" 2>&1); rc=$?
expect "a data rate below the nominal one is refused" bash -c "[ $rc = 1 ] && grep -q 'bad bitrates' <<<\"\$0\"" "$out"
out=$("$BUS" 2>&1); rc=$?
expect "no PATH: usage, status 1" bash -c "[ $rc = 1 ] && grep -q 'Examples:' <<<\"\$0\"" "$out"

# the bus's own checks, by hand-made protocol messages
raw=$(python3 tests/sim/simbus_raw.py "$T/rt.sock" 2>&1)
echo "$raw" | grep -E '^(PASS|FAIL)' | sed 's/^/  raw: /'
rp=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\1/p' <<<"$raw")
rf=$(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\2/p' <<<"$raw")
pass=$((pass + ${rp:-0})); fail=$((fail + ${rf:-1}))

# cut a node off: it neither sends nor receives
"$TR" -b "sim:$T/rt.sock" -n victim -i 0x300 -c 400 -p 5000 -w 300 2>"$T/victim.err" &
vp=$!
"$TR" -b "sim:$T/rt.sock" -n other -i 0x310 -c 400 -p 5000 -w 300 2>"$T/other.err" &
op=$!
for _ in $(seq 50); do "$BUS" ctl "$T/rt.sock" clients | grep -q victim && break; sleep 0.05; done
out=$("$BUS" ctl "$T/rt.sock" cut victim)
expect "cut: accepted ($out)" test "$out" = "ok cut 1 client"
wait "$vp" "$op"
"$BUS" ctl "$T/rt.sock" clear >/dev/null
nv=$(grep -c ' sim0 300#' "$T/rt.log"); no=$(grep -c ' sim0 310#' "$T/rt.log")
expect "cut: the victim stops sending ($nv of 400 on the bus)" test "$nv" -lt 360
expect "cut: the others go on (310: $no of 400)" test "$no" = 400
expect "cut: the victim hears less ($(cat "$T/victim.err"))" \
	bash -c "! grep -q 'received 400' '$T/victim.err'"

# delay: a round trip through a responder takes 2 x the delay at least
"$TR" -b "sim:$T/rt.sock" -n echo -r 200:201 -c 0 -w 2500 2>/dev/null &
ep=$!
sleep 0.2
"$BUS" ctl "$T/rt.sock" delay 20000 >/dev/null
ping=$("$TR" -b "sim:$T/rt.sock" -n pinger -i 0x200 -x 5 -q 2>&1)
"$BUS" ctl "$T/rt.sock" delay 0 >/dev/null
med=$(sed -n 's/.*median \([0-9.]*\).*/\1/p' <<<"$ping")
expect "delay 20 ms: round trip ${med:-?} us >= 40000" awk -v m="${med:-0}" 'BEGIN { exit !(m >= 40000) }'
kill "$ep" 2>/dev/null; wait "$ep" 2>/dev/null

# an idle lockstep bus sleeps (no busy loop once the last participant left)
start_bus idle -l
"$TR" -b "sim:$T/idle.sock" -A -n brief -c 5 -p 1000 -q
sleep 0.5
cpu0=$(awk '{ print $14 + $15 }' "/proc/$idle_pid/stat")
sleep 1
cpu1=$(awk '{ print $14 + $15 }' "/proc/$idle_pid/stat")
expect "lockstep: an idle bus uses no CPU ($((cpu1 - cpu0)) ticks in 1 s)" test $((cpu1 - cpu0)) -le 5
"$BUS" ctl "$T/idle.sock" quit >/dev/null

# listen_to LISTENER LINGER_MS TALKER ID COUNT PERIOD_US: a listener on the
# real-time bus hears a talker out ($T/LISTENER.err says what it received)
listen_to() {
	"$TR" -b "sim:$T/rt.sock" -n "$1" -c 0 -w "$2" 2>"$T/$1.err" &
	local lp=$!
	sleep 0.1
	"$TR" -b "sim:$T/rt.sock" -n "$3" -i "$4" -c "$5" -p "$6" -q
	wait "$lp"
}

# drop 100 %: nothing arrives, the bus still carries the frames
"$BUS" ctl "$T/rt.sock" drop 100 7 >/dev/null
listen_to l2 600 t2 0x400 10 1000
expect "drop 100: no frame arrives" grep -q "received 0" "$T/l2.err"
expect "drop 100: counted" grep -qE "dropped 10 " <<<"$("$BUS" ctl "$T/rt.sock" stats)"
"$BUS" ctl "$T/rt.sock" clear >/dev/null

# bit errors (corrupt): error frames, retransmission, every frame arrives once
"$BUS" ctl "$T/rt.sock" corrupt 5 11 >/dev/null
listen_to l3 1500 t3 0x410 200 500
expect "corrupt 5: every frame arrives" grep -q "received 200" "$T/l3.err"
st3=$("$BUS" ctl "$T/rt.sock" stats)
expect "corrupt 5: error frames counted" grep -qE "error_frames [1-9][0-9]* " <<<"$st3"
expect "corrupt 5: nothing garbled, nothing more lost" grep -qE "dropped 10 garbled 0 " <<<"$st3"
"$BUS" ctl "$T/rt.sock" clear >/dev/null
# one client's transceiver fails (txerr): it goes bus-off again and again, little
# of it arrives, the others' frames all do
"$TR" -b "sim:$T/rt.sock" -n t4 -c 0 -w 3000 2>/dev/null &
t4=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q t4 && break; sleep 0.05; done
expect "txerr: answered" grep -q "^ok txerr 1 client" <<<"$("$BUS" ctl "$T/rt.sock" txerr t4 100)"
expect "txerr: bad percentage refused" grep -q "error: usage: txerr" <<<"$("$BUS" ctl "$T/rt.sock" txerr t4 150 2>&1)"
expect "txerr: unknown client named" grep -q "no client 'nobody'" <<<"$("$BUS" ctl "$T/rt.sock" txerr nobody 10 2>&1)"
kill "$t4" 2>/dev/null; wait "$t4" 2>/dev/null
"$TR" -b "sim:$T/rt.sock" -n bad -i 0x450 -c 400 -p 1000 -q &
bp=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q ' bad' && break; sleep 0.01; done
"$BUS" ctl "$T/rt.sock" txerr bad 100 >/dev/null
"$TR" -b "sim:$T/rt.sock" -n good -i 0x430 -c 50 -p 2000 -q
wait "$bp"
st5=$("$BUS" ctl "$T/rt.sock" stats)
expect "txerr 100: the client went bus-off" grep -qE " bus_off [1-9][0-9]* bus_off_discarded [1-9]" <<<"$st5"
expect "txerr 100: the other client's 50 frames all arrived" test "$(grep -c ' sim0 430#' "$T/rt.log")" = 50
expect "txerr 100: fewer than the failing client's 400 frames arrived" test "$(grep -c ' sim0 450#' "$T/rt.log")" -lt 400
# the bus tells the failing client its controller state: each frame after the
# fault takes it bus-off; recovered (told after 128 x 11 bit times of a silent
# bus, by the bus's own timer) it ends error active with its counters at 0
"$TR" -b "sim:$T/rt.sock" -n eoff -i 0x470 -c 6 -p 250000 -w 600 2>"$T/eoff.err" &
ep=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q ' eoff' && break; sleep 0.01; done
"$BUS" ctl "$T/rt.sock" txerr eoff 100 >/dev/null
wait "$ep"
expect "txerr 100: the client is told its bus-offs, then its recovery" \
	grep -qE "^eoff: controller error active tec 0 rec 0 bus-offs [1-5]$" "$T/eoff.err"
"$BUS" ctl "$T/rt.sock" clear >/dev/null

# a stuck-dominant transceiver: nothing gets through while it lasts, the sender
# goes bus-off (told), released it recovers and its later frames arrive
"$TR" -b "sim:$T/rt.sock" -n st1 -i 0x480 -c 150 -p 20000 -w 300 2>"$T/st1.err" &
sp=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q ' st1' && break; sleep 0.01; done
expect "stuck: answered" grep -q "^ok stuck st1: the bus reads dominant" <<<"$("$BUS" ctl "$T/rt.sock" stuck st1)"
sleep 0.3
n_stuck=$(grep -c ' sim0 480#' "$T/rt.log")
sleep 0.2
n_still=$(grep -c ' sim0 480#' "$T/rt.log")
"$BUS" ctl "$T/rt.sock" unstuck st1 >/dev/null
wait "$sp"
n_after=$(grep -c ' sim0 480#' "$T/rt.log")
expect "stuck: no frame while it lasts ($n_stuck, $n_still)" test "$n_stuck" = "$n_still"
expect "stuck: frames again after the release ($n_after of 150)" test "$n_after" -gt "$n_still" -a "$n_after" -lt 150
expect "stuck: the sender was bus-off and is told its recovery" \
	grep -qE "^st1: controller error active tec 0 rec 0 bus-offs [1-9]" "$T/st1.err"
# a babbling client floods the bus with its identifier at its rate
"$TR" -b "sim:$T/rt.sock" -n bab -c 0 -w 8000 2>/dev/null &
bb=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q ' bab' && break; sleep 0.01; done
expect "babble: answered" grep -q "^ok babble 1 client 0x001 at 1000 Hz" <<<"$("$BUS" ctl "$T/rt.sock" babble bab 1000)"
sleep 0.4
"$BUS" ctl "$T/rt.sock" babble bab 0 >/dev/null
babbled() { "$BUS" ctl "$T/rt.sock" stats | sed -n 's/^client #[0-9]* bab tx \([0-9]*\) .*/\1/p'; }
n_bab=$(babbled)
sleep 0.1
n_bab2=$(babbled)
# (0.4 s of sleep, and the control commands' own time on a loaded machine)
expect "babble: about 1000 frames a second ($n_bab)" test "${n_bab:-0}" -gt 100 -a "${n_bab:-0}" -lt 3000
expect "babble 0 stops it" test "$((n_bab2 - n_bab))" -le 1
expect "babble: bad rate refused" grep -q "error: usage: babble" <<<"$("$BUS" ctl "$T/rt.sock" babble bab fast 2>&1)"
kill "$bb" 2>/dev/null; wait "$bb" 2>/dev/null
"$BUS" ctl "$T/rt.sock" clear >/dev/null

# backpressure: a sender faster than the wire blocks instead of losing frames
"$TR" -b "sim:$T/rt.sock" -n sink -c 0 -w 15000 2>"$T/sink.err" &
sk=$!
for _ in $(seq 100); do "$BUS" ctl "$T/rt.sock" clients | grep -q sink && break; sleep 0.05; done
"$TR" -b "sim:$T/rt.sock" -n flood -i 0x500 -c 20000 -p 0 -l 8 -q
wait "$sk"
expect "backpressure: 20000 frames sent back to back all arrive" grep -q "received 20000" "$T/sink.err"
expect "backpressure: no queue overflow" grep -qE "queue_full 0$" <<<"$("$BUS" ctl "$T/rt.sock" stats | sed -n 2p)"
"$BUS" ctl "$T/rt.sock" quit >/dev/null
expect "ctl quit stops the bus" wait_pid "$rt_pid" 5

# --- lockstep ------------------------------------------------------------------------
lockstep_run() { # lockstep_run NAME SEED
	start_bus "$1" -l -n 3 -x -s "$2" -d 5 -c 5 -L "$T/$1.log"
	"$TR" -b "sim:$T/$1.sock" -L -n resp -r 100:101 -c 0 -w 50 -q &
	local a=$!
	"$TR" -b "sim:$T/$1.sock" -L -n node1 -i 0x100 -k 3 -c 2000 -p 500 -l r -s 11 -q &
	local b=$!
	"$TR" -b "sim:$T/$1.sock" -L -n node2 -i 0x080 -k 5 -c 2000 -p 333 -l r -s 12 -w 10 -q
	wait "$a" "$b"
	wait_pid "$(eval echo "\$${1}_pid")" 10
}
lockstep_run ls1 99
lockstep_run ls2 99
lockstep_run ls3 100
n1=$(wc -l <"$T/ls1.log")
expect "lockstep: the run carried frames ($n1)" test "$n1" -gt 3000
if ! cmp -s "$T/ls1.log" "$T/ls2.log"; then # what differs, for whoever reads the log
	wc -l "$T/ls1.log" "$T/ls2.log"; diff "$T/ls1.log" "$T/ls2.log" | head -n 12; tail -n 3 "$T/ls1.err" "$T/ls2.err"
fi
expect "lockstep: two runs, byte-identical logs" cmp -s "$T/ls1.log" "$T/ls2.log"
expect "lockstep: another fault seed, another log" bash -c "! cmp -s '$T/ls1.log' '$T/ls3.log'"
echo "@@ simbus lockstep, dense (4000 frames/s, 3 processes): $(sed -n 's/^jaco2-bus: //p' "$T/ls1.err" | tail -1)"
# speed at a control loop's pace: three processes stepping every 1 ms,
# woken at their steps (CANBUS_LS_WAKE_AT_T, what docs/simbus.md advises
# for nodes), one frame each per step, one of them answered at the next
# step; 2 s of virtual time
start_bus sp -l -n 3 -x
"$TR" -b "sim:$T/sp.sock" -A -n echo -r 100:101 -c 2000 -i 0x300 -p 1000 -q &
a=$!
"$TR" -b "sim:$T/sp.sock" -A -n n1 -i 0x100 -c 2000 -p 1000 -q &
b=$!
"$TR" -b "sim:$T/sp.sock" -A -n n2 -i 0x200 -c 2000 -p 1000 -q
wait "$a" "$b"; wait_pid "$sp_pid" 10
speed=$(sed -n 's/.*(\([0-9.]*\)x real time).*/\1/p' "$T/sp.err")
echo "@@ simbus lockstep, 1 ms steps (3 processes, woken at their steps): $(sed -n 's/^jaco2-bus: //p' "$T/sp.err" | tail -1)"
# (its speed against real time is a figure of the machine's load, printed above
# and measured by make bench; what must hold is that the run completed)
expect "lockstep: the 1 ms-step run completed and reported its speed (${speed:-?}x)" test -n "$speed"

# a participant killed mid-run stops holding time: the others go on
start_bus kill -l -n 2 -x -L "$T/kill.log"
"$TR" -b "sim:$T/kill.sock" -L -n doomed -i 0x600 -c 1000000 -p 1000 -q 2>/dev/null &
dp=$!
"$TR" -b "sim:$T/kill.sock" -L -n survivor -i 0x100 -c 3000 -p 1000 -q 2>"$T/survivor.err" &
sv=$!
for _ in $(seq 100); do
	t=$("$BUS" ctl "$T/kill.sock" time 2>/dev/null | awk '{ print $2 + 0 }')
	[ "${t:-0}" -gt 200000000 ] && break; sleep 0.05
done
kill -9 "$dp"; wait "$dp" 2>/dev/null
wait_pid "$sv" 20; rc=$?
expect "lockstep: after a participant is killed the survivor finishes" test "$rc" = 0
wait_pid "$kill_pid" 5
expect "lockstep: ... all its 3000 frames on the bus" test "$(grep -c ' 100#' "$T/kill.log")" = 3000

# a participant woken only at its own times still gets every frame
start_bus wt -l -n 2 -x -L "$T/wt.log"
"$TR" -b "sim:$T/wt.sock" -A -n late -i 0x700 -c 10 -p 100000 2>"$T/late.err" &
a=$!
"$TR" -b "sim:$T/wt.sock" -L -n quick -i 0x100 -c 500 -p 1000 -w 10 -q
wait "$a"; wait_pid "$wt_pid" 5
expect "lockstep: a WAKE_AT_T participant reads every frame at its ticks" grep -q "late: sent 10 received 500" "$T/late.err"
expect "lockstep: a WAKE_AT_T participant runs alongside ($(grep -c ' 700#' "$T/wt.log") of 10)" test "$(grep -c ' 700#' "$T/wt.log")" = 10
"$TR" -b "sim:$T/wt.sock" -n x -c 0 2>/dev/null # nothing: the bus is gone

# wake filters: a WAKE_ON_RX participant woken only by 0x7FF reads the
# 0x100 frames of the other at its own 10 ms steps, so its answers (0x101)
# go out at those steps, none before the first; it still gets all 100
start_bus wf -l -n 2 -x -L "$T/wf.log"
"$TR" -b "sim:$T/wf.sock" -L -n lazy -i 0x7F0 -c 10 -p 10000 -r 100:101 -W 7ff:7ff 2>"$T/lazy.err" &
a=$!
"$TR" -b "sim:$T/wf.sock" -L -n eager -i 0x100 -c 100 -p 1000 -w 10 -q
wait "$a"; wait_pid "$wf_pid" 5
first=$(grep -m1 ' 101#' "$T/wf.log" | sed 's/^(\([0-9.]*\)).*/\1/')
expect "lockstep: wake filters: the lazy participant read every frame ($(cat "$T/lazy.err"))" grep -q "lazy: sent 10 received 100 replied 100" "$T/lazy.err"
expect "lockstep: wake filters: its first answer at its first step, 10 ms (${first:-none})" \
	awk -v t="${first:-0}" 'BEGIN { exit !(t >= 0.010 && t < 0.011) }'

# arbitration and timing end to end: two nodes send at virtual time 0
start_bus arb -l -n 2 -x -L "$T/arb.log"
"$TR" -b "sim:$T/arb.sock" -L -n hi -i 0x200 -l 0 -c 1 -p 1000 -q &
a=$!
"$TR" -b "sim:$T/arb.sock" -L -n lo -i 0x000 -l 0 -c 1 -p 1000 -q
wait "$a"; wait_pid "$arb_pid" 5
# 000# is 53 bits: received at 50 us; 200# starts at 53 us and is 53 + 2
# stuff bits... exactly what canbits says: check the first line and order
expect "lockstep: 000# wins and arrives at 50 us" test "$(head -1 "$T/arb.log")" = "(0.000050) sim0 000#"
expect "lockstep: 200# waits for it" grep -q ' sim0 200#$' <<<"$(sed -n 2p "$T/arb.log")"

# --- CAN FD bus and the bridge (sim -> sim) ----------------------------------------------
start_bus fda -D 5000000 -L "$T/fda.log"
start_bus fdb -D 5000000 -L "$T/fdb.log"
"$BRIDGE" "sim:$T/fda.sock" "sim:$T/fdb.sock" 2>"$T/bridge.err" &
bp=$!
pids+=("$bp")
# the bridge is the only client of both buses until the traffic starts
for _ in $(seq 200); do
	"$BUS" ctl "$T/fda.sock" clients 2>/dev/null | grep -qv "^no clients" && "$BUS" ctl "$T/fdb.sock" clients 2>/dev/null | grep -qv "^no clients" && break
	sleep 0.05
done
"$TR" -b "sim:$T/fda.sock" -n fdtalker -f -B -l r -c 30 -p 1000 -w 200 -q
"$TR" -b "sim:$T/fdb.sock" -n back -i 0x7F0 -c 5 -p 1000 -w 200 -q
# on a loaded machine the bridge may still be copying: wait until B has
# carried A's 30 frames and its own 5 (at most 10 s)
for _ in $(seq 200); do
	nb=$("$BUS" ctl "$T/fdb.sock" stats | sed -n 's/^frames \([0-9]*\) .*/\1/p')
	[ "${nb:-0}" -ge 35 ] && break
	sleep 0.05
done
sleep 0.2
kill "$bp"; wait "$bp" 2>/dev/null
expect "FD: BRS frames in the log" test "$(grep -c '##1' "$T/fda.log")" = 30
expect "bridge: A's frames on B" test "$(grep -c '##1' "$T/fdb.log")" = 30
expect "bridge: B's frames back on A" test "$(grep -c ' sim0 7F0#' "$T/fda.log")" = 5
expect "bridge: reports its counts" grep -q "30 frames sim:.* (0 refused), 5 frames back" "$T/bridge.err"
"$BUS" ctl "$T/fda.sock" quit >/dev/null; "$BUS" ctl "$T/fdb.sock" quit >/dev/null

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
