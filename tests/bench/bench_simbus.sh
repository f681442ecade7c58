#!/usr/bin/env bash
# The simulated bus: frames per second it sustains and its latency, against
# a raw Unix-socket round trip measured in the same run. Figures only, never
# pass/fail. (The binaries are the project's sanitized builds: ASan + UBSan.)
set -u
cd "$(dirname "$0")/../.."
BUS=build/bin/jaco2-bus
TR=build/tests/simbus_traffic
T=$(mktemp -d /tmp/bench-simbus.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null; wait 2>/dev/null; rm -rf "$T"' EXIT
start_bus() { # start_bus NAME ARGS...
	local n=$1; shift
	"$BUS" "$@" "$T/$n.sock" 2>"$T/$n.err" &
	for _ in $(seq 100); do [ -S "$T/$n.sock" ] && break; sleep 0.05; done
}
now() { date +%s.%N; }

# 1. the peer: a raw SOCK_SEQPACKET round trip between two processes
raw=$(build/tests/simbus_rawrtt 20000)
raw_med=$(sed -n 's/.*median \([0-9.]*\).*/\1/p' <<<"$raw")
echo "raw unix round trip:     $raw"

# 2. latency through the bus (real time, 1 Mbit/s): ping -> echo -> back
start_bus lat
"$TR" -b "sim:$T/lat.sock" -n echo -r 200:201 -c 0 -w 15000 -q &
sleep 0.3
ping=$("$TR" -b "sim:$T/lat.sock" -n ping -i 0x200 -l 8 -x 2000 -q)
"$BUS" ctl "$T/lat.sock" quit >/dev/null
med=$(sed -n 's/^rtt_us.*median \([0-9.]*\).*/\1/p' <<<"$ping")
p99=$(sed -n 's/^rtt_us.*p99 \([0-9.]*\).*/\1/p' <<<"$ping")
read -r w1 w2 <<<"$(sed -n 's/^wire_us_at_1M ping \([0-9]*\) reply \([0-9]*\)/\1 \2/p' <<<"$ping")"
wire=$((w1 + w2))
echo "bus round trip:          $(grep "^rtt_us" <<<"$ping") (wire time of the two frames: $wire us)"
awk -v m="$med" -v w="$wire" -v r="$raw_med" 'BEGIN {
	o = m - w; printf "  bus overhead per round trip: %.1f us = %.1f x the raw round trip (%.1f us); %.1f us per hop\n", o, o / r, r, o / 2 }'

# 3. sustained frames/s, real time: CAN FD 1/8 Mbit/s, 8-byte BRS frames
#    every 50 us from one node, all received by another
start_bus rt -D 8000000
"$TR" -b "sim:$T/rt.sock" -n sink -c 0 -w 4500 2>"$T/sink.err" &
sp=$!
sleep 0.3
t0=$(now)
"$TR" -b "sim:$T/rt.sock" -n src -f -B -l 8 -c 40000 -p 50 -q
t1=$(now)
wait "$sp"
st=$("$BUS" ctl "$T/rt.sock" stats | head -2 | tr '\n' ' ')
"$BUS" ctl "$T/rt.sock" quit >/dev/null
got=$(sed -n 's/.*received \([0-9]*\).*/\1/p' "$T/sink.err")
awk -v g="$got" -v a="$t0" -v b="$t1" -v s="$st" 'BEGIN {
	printf "real time, FD 1M/8M:     %d of 40000 frames delivered, %.0f frames/s offered for %.2f s (%s)\n", g, 40000 / (b - a), b - a, s }'

# 4. sustained frames/s, lockstep: three participants, 8-byte classic frames
#    at 75 % load of virtual 1 Mbit/s, as fast as the machine goes
start_bus ls -l -n 3 -x
t0=$(now)
"$TR" -b "sim:$T/ls.sock" -L -n n1 -i 0x100 -k 4 -l 8 -c 20000 -p 300 -q &
"$TR" -b "sim:$T/ls.sock" -L -n n2 -i 0x180 -k 4 -l 8 -c 20000 -p 300 -q &
"$TR" -b "sim:$T/ls.sock" -L -n n3 -i 0x700 -c 0 -w 6000 -q
wait
sleep 0.3
t1=$(now)
line=$(sed -n 's/^jaco2-bus: //p' "$T/ls.err" | tail -1)
frames=$(sed -n 's/^\([0-9]*\) frames.*/\1/p' <<<"$line")
awk -v f="$frames" -v a="$t0" -v b="$t1" -v l="$line" 'BEGIN {
	printf "lockstep, 3 participants: %.0f frames/s of real time (%s)\n", f / (b - a), l }'
echo "machine load while measuring: $(cut -d' ' -f1-3 /proc/loadavg) (2 cores shared; lockstep speed follows it)"
