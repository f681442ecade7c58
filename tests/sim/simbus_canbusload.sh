#!/usr/bin/env bash
# "The simulated bus's load figure agrees with can-utils' canbusload -e on
# the same traffic": plays traffic on jaco2-bus (real-time clock, 1 Mbit/s),
# copies it with jaco2-bus-bridge onto a real vcan0 (tests/vcan/run.sh gives
# one, in a qemu guest where this kernel has no CAN) and compares what
# `canbusload -e vcan0@1000000` counted with the bus's own figures:
# frames and bits must be equal, and so the load over the run.
#
#   tests/sim/simbus_canbusload.sh            (runs itself on a vcan)
#   tests/sim/simbus_canbusload.sh --inner    (on a host that has vcan0)
#
# canbusload (can-utils 2020.11, Debian 12) sums per frame, in its exact
# mode, the stuffed length of SOF..CRC plus 13 bits (CRC delimiter, ACK,
# ACK delimiter, EOF, intermission) -- the definition of firmware/can/canbits.c
# for classic data frames. (It counts data bytes for remote frames too, so
# the traffic here has none; docs/simbus.md.) It prints one line per
# second; the sums of its lines cover the whole run.
set -u
cd "$(dirname "$0")/../.."
if [ "${1:-}" != --inner ]; then
	exec tests/vcan/run.sh --timeout 400 -- tests/sim/simbus_canbusload.sh --inner
fi

pass=0
fail=0
ok() { pass=$((pass + 1)); echo "PASS $1"; }
ko() { fail=$((fail + 1)); echo "FAIL $1"; }
T=$(mktemp -d /tmp/cbl.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null' EXIT

if ! ip link show vcan0 >/dev/null 2>&1; then
	echo "no vcan0 here"; echo "0 passed, 1 failed"; exit 1
fi
build/bin/jaco2-bus -L "$T/bus.log" -S -i vcan0 "$T/bus.sock" >"$T/bus.load" 2>"$T/bus.err" &
pids+=($!)
for _ in $(seq 100); do [ -S "$T/bus.sock" ] && break; sleep 0.1; done
build/bin/jaco2-bus-bridge "sim:$T/bus.sock" socketcan:vcan0 2>"$T/bridge.err" &
bp=$!
pids+=("$bp")
canbusload -e vcan0@1000000 >"$T/cbl.out" 2>&1 &
cp=$!
pids+=("$cp")
candump -L -n 2300 vcan0 >"$T/candump.log" 2>&1 &
dp=$!
pids+=("$dp")
sleep 2

# the same traffic canbusload watches: base and extended identifiers,
# random lengths and payloads
# random lengths and payloads, steady for 5 s so that the full seconds of
# both tools see the same load whatever the phase of their seconds
build/tests/simbus_traffic -b "sim:$T/bus.sock" -n base -i 0x100 -k 37 -l r -s 5 -c 1500 -p 3333 -q &
a=$!
build/tests/simbus_traffic -b "sim:$T/bus.sock" -n ext -e -i 0x1234567 -k 11 -l r -s 6 -c 800 -p 6250 -q
wait "$a"
# The senders are done, but on a loaded machine (a qemu guest on a busy host)
# the bus may still be working through its backlog in real time: wait until it
# has carried every frame (or 60 s) before reading the tools' counts.
for _ in $(seq 600); do
	carried=$(build/bin/jaco2-bus ctl "$T/bus.sock" stats | sed -n 's/^frames \([0-9]*\) .*/\1/p')
	[ "${carried:-0}" -ge 2300 ] && break
	sleep 0.1
done
sleep 3 # canbusload prints every second: let it print the last of the traffic
# candump -n 2300 ends by itself once it has seen every frame
for _ in $(seq 50); do kill -0 "$dp" 2>/dev/null || break; sleep 0.1; done
kill "$cp" "$dp" 2>/dev/null
wait "$cp" "$dp" 2>/dev/null
stats=$(build/bin/jaco2-bus ctl "$T/bus.sock" stats)
# and back: a frame sent on vcan0 by cansend reaches the simulated bus
build/tests/simbus_traffic -b "sim:$T/bus.sock" -n watcher -c 0 -w 3000 -P -q >"$T/watcher.out" 2>&1 &
wp=$!
for _ in $(seq 50); do build/bin/jaco2-bus ctl "$T/bus.sock" clients | grep -q watcher && break; sleep 0.1; done
cansend vcan0 5A5#C0FFEE
wait "$wp"
kill "$bp" 2>/dev/null
wait "$bp" 2>/dev/null
build/bin/jaco2-bus ctl "$T/bus.sock" quit >/dev/null

bus_frames=$(sed -n 's/^frames \([0-9]*\) .*/\1/p' <<<"$stats")
bus_bits=$(sed -n 's/^frames [0-9]* bits \([0-9]*\) .*/\1/p' <<<"$stats")
read -r cbl_frames cbl_bits cbl_lines cbl_peak <<<"$(awk '$1 ~ /^vcan0@/ { f += $2; b += $3; n++; p = $5 + 0 > p ? $5 + 0 : p }
	END { print f + 0, b + 0, n + 0, p + 0 }' "$T/cbl.out")"
read -r bus_lines bus_peak <<<"$(awk '$1 ~ /^vcan0@/ { n++; p = $5 + 0 > p ? $5 + 0 : p } END { print n + 0, p + 0 }' "$T/bus.load")"
dump=$(grep -c ' vcan0 ' "$T/candump.log")
# the per-second figures: median over the full seconds (first and last
# seconds with traffic are partial for one tool or the other)
med() { awk '$1 ~ /^vcan0@/ && $2 > 0 { v[n++] = $5 + 0 } END {
	if (n < 3) { print -1; exit } m = 0; for (i = 1; i < n - 1; i++) w[m++] = v[i]
	for (i = 0; i < m; i++) for (j = i + 1; j < m; j++) if (w[j] < w[i]) { t = w[i]; w[i] = w[j]; w[j] = t }
	print w[int(m / 2)] }' "$1"; }
cbl_med=$(med "$T/cbl.out")
bus_med=$(med "$T/bus.load")
echo "bus:        $bus_frames frames, $bus_bits bits"
echo "canbusload: $cbl_frames frames, $cbl_bits bits in $cbl_lines one-second lines"
echo "candump:    $dump frames"
echo "--- canbusload -e:"; grep vcan0 "$T/cbl.out" | grep -v ' 0%$' | head -12
echo "--- jaco2-bus -S:"; grep -v ' 0.00%' "$T/bus.load" | head -12
[ "${bus_frames:-0}" -eq 2300 ] && ok "the bus carried the 2300 frames" || ko "the bus carried ${bus_frames:-?} frames, not 2300"
[ "$dump" -eq 2300 ] && ok "candump saw them all on vcan0" || ko "candump saw $dump frames"
# the transport's socketcan side: receive filters; CAN FD on a 72-byte MTU
# with socketcan-fd:, refused with socketcan: (classic on any interface)
build/tests/simbus_traffic -b socketcan:vcan0 -n sc -F 5A6:7FF -c 0 -w 8000 -P -q >"$T/sc.out" 2>&1 &
scp=$!
candump -L -n 1 vcan0,042:7FF >"$T/fd.log" 2>&1 &
fdp=$!
# wait until both listeners' filters are in the kernel (ASan start-up under TCG
# is slow, and slower still on a loaded machine): /proc/net/can lists them
for _ in $(seq 200); do
	f=$(cat /proc/net/can/rcvlist_fil 2>/dev/null)
	grep -qi '5a6' <<<"$f" && grep -qi '042' <<<"$f" && break
	sleep 0.1
done
[ -r /proc/net/can/rcvlist_fil ] || sleep 2
cansend vcan0 123#01
cansend vcan0 5A6#02
build/tests/simbus_traffic -b socketcan:vcan0 -n fdclassic -i 0x42 -f -B -l 12 -c 1 -q >"$T/fdclassic.out" 2>&1
fdclassic=$?
build/tests/simbus_traffic -b socketcan-fd:vcan0 -n fdsend -i 0x42 -f -B -l 12 -c 1 -q
wait "$scp"
for _ in $(seq 30); do kill -0 "$fdp" 2>/dev/null || break; sleep 0.1; done
kill "$fdp" 2>/dev/null
grep -q ' 5A6#02$' "$T/sc.out" && ! grep -q '123#01' "$T/sc.out" &&
	ok "socketcan: the filter passes 5A6 and holds back 123" || ko "socketcan filter: $(cat "$T/sc.out")"
grep -qE ' vcan0 042##[13579BDF]' "$T/fd.log" && ok "socketcan: a CAN FD frame with BRS goes out ($(cut -d' ' -f3 "$T/fd.log"))" ||
	ko "socketcan FD: $(cat "$T/fd.log")"
[ "$fdclassic" -ne 0 ] && grep -q 'socketcan:vcan0: send: CAN FD frame on a bus without CAN FD' "$T/fdclassic.out" &&
	ok "socketcan: (classic) refuses to send a CAN FD frame, naming why" ||
	ko "socketcan: sent or refused an FD frame wrongly (exit $fdclassic): $(cat "$T/fdclassic.out")"
grep -q ' 5A5#C0FFEE$' "$T/watcher.out" && ok "bridge back: cansend on vcan0 reaches a sim client" ||
	ko "bridge back: the cansend frame did not reach the sim bus: $(cat "$T/watcher.out")"
[ "$cbl_frames" -eq "${bus_frames:-0}" ] && ok "canbusload counted the same frames ($cbl_frames)" ||
	ko "canbusload counted $cbl_frames frames, the bus ${bus_frames:-?}"
[ "$cbl_bits" -eq "${bus_bits:-0}" ] && ok "canbusload -e counted the same bits ($cbl_bits)" ||
	ko "canbusload -e counted $cbl_bits bits, the bus ${bus_bits:-?}"
# load over the run: both figures are bits / (1 Mbit/s x seconds) -- equal bits
# give equal load; the per-second lines differ only by where the seconds fall
awk -v a="$cbl_bits" -v b="${bus_bits:-0}" 'BEGIN { exit !(a == b && a > 0) }' &&
	ok "load agrees: $(awk -v b="$cbl_bits" 'BEGIN { printf "%.4f", b / 1e6 }') s of bus time per the two" ||
	ko "load disagrees"
# Per second, the two count a frame in the second they see it: the bus when
# it ends on the wire, canbusload when it reads it -- under the qemu route
# (TCG) a descheduled canbusload reads a backlog late, so its seconds are
# reported, not compared (the sums above are exact).
echo "per second (median of full seconds): bus ${bus_med}%, canbusload ${cbl_med}% (integer)"
echo "@@ simbus vs canbusload -e: bus $bus_frames frames $bus_bits bits, canbusload $cbl_frames frames $cbl_bits bits ; per second: bus ${bus_med}%, canbusload ${cbl_med}%"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
