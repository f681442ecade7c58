#!/usr/bin/env bash
# Suite "firmware_arm_node": a mixed arm on the simulated bus. Node N (3 by
# default, or the first argument) is the Cortex-M4F image under qemu
# (build/arm/fw-mps2-an386-node.elf: the whole node, SysTick 1 kHz, SLCAN on
# its UART) put on the bus by build/bin/jaco2-slcan-bridge; the other eight
# are Linux processes (jaco2-node --bus sim:PATH). The host master (jaco2)
# brings the nine up and moves joint N; python-canopen reads the image's OD.
#
#   tests/arm/mixed_arm.sh [N]
#
# Checks: the image's footprint and no heap (tests/tools/arm_size.sh); the
# image answers on its UART and its heartbeat reaches the bus; the HAL checks
# it ran on itself (semihosting argument `check`); bring-up (nine
# drives operation enabled); joint N moved to the goal (within 1 deg, as the
# master and the image's 0x6064 read it); the image's OD read by
# python-canopen agrees with its EDS and with a Linux node of its type.
# Lost communication: the bridge is cut while the master holds the arm; the
# master names node N and the rest hold, the image stops and holds on its own
# (read back through a new bridge, whose lines the image all takes). Measured, not asserted (a slow machine may run qemu late): the image's
# heartbeat period on the bus against its 0x1017, in wall time.
# Timeouts are generous (a loaded machine); no timing is asserted.
set -u
cd "$(dirname "$0")/../.."
N=${1:-3}
GOAL=170
ELF=build/arm/fw-mps2-an386-node.elf
PY=${PY:-build/venv/bin/python}  # PY=...: another venv with tests/requirements.txt
# The optimised node where it is built (eight sanitized nodes at 1 kHz fall
# behind on a loaded machine), else the sanitized one.
NODE=build/opt/bin/jaco2-node
[ -x "$NODE" ] && [ "$NODE" -nt firmware/boards/linux-node/main.c ] || NODE=build/bin/jaco2-node
TMP=$(mktemp -d /tmp/mixed_arm.XXXXXX)
BUS=$TMP/bus
export ASAN_OPTIONS=detect_leaks=0
# An LCM URL of our own: no daemon of another run answers for this arm.
export LCM_DEFAULT_URL="udpm://239.255.76.67:$((20000 + RANDOM % 20000))?ttl=0"
# The master's timeouts for a loaded machine (the defaults are 350, 500 and
# 200 ms; the master's own suites test those).
# --cmd-timeout too (0x2040, default 50 ms): a starved qemu reads its RPDOs late.
MASTER() { timeout 300 build/bin/jaco2 "$1" "${@:2}" --bus "sim:$BUS" --heartbeat-timeout 3000 \
	--host-watch 4000 --sdo-timeout 1000 --cmd-timeout 2000 --speed 0.5; }
pass=0
fail=0
PIDS=()
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && sed 's/^/     | /' "$2" | tail -n 25; }
cleanup() {
	local p
	for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
	for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
	rm -rf "$TMP"
}
trap cleanup EXIT
# wait_for SECONDS FILE PATTERN: until FILE has a line matching PATTERN
wait_for() {
	local end=$((SECONDS + $1))
	while [ $SECONDS -lt $end ]; do grep -q "$3" "$2" 2>/dev/null && return 0; sleep 0.2; done
	return 1
}
field() { grep '^{"status"' "$1" | tail -n 1 | grep -o "\"node\": $2, [^}]*" |
	sed -n "s/.*\"$3\": \([-0-9.]*\).*/\1/p"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'; }

echo "@@ firmware_arm_node: node $N the Cortex-M4F image under qemu (SLCAN), 8 Linux nodes ($NODE), sim bus"
# 1. the image: size, no heap
if tests/tools/arm_size.sh build/arm/libfwcore.a "$ELF" >"$TMP/size.log" 2>&1; then
	ok "node image built without heap functions"
else
	bad "node image footprint/heap check" "$TMP/size.log"
fi
arm-none-eabi-size "$ELF"
read -r text data bss _ < <(arm-none-eabi-size "$ELF" | tail -n 1)
echo "@@ Cortex-M4F node image: flash $((text + data)) B, RAM $((data + bss)) B (incl. 16 KiB stack)"

# 2. the bus, the image and its bridge, the eight Linux nodes
build/bin/jaco2-bus -L "$TMP/bus.log" "$BUS" >"$TMP/bus.out" 2>&1 &
PIDS+=($!)
end=$((SECONDS + 30))
until build/bin/jaco2-bus ctl "$BUS" time >/dev/null 2>&1 || [ $SECONDS -ge $end ]; do sleep 0.1; done
qemu-system-arm -M mps2-an386 -nographic -monitor none \
	-semihosting-config "enable=on,target=native,arg=fw,arg=id=$N,arg=check" -kernel "$ELF" \
	-serial "unix:$TMP/serial,server=on,wait=off" >"$TMP/qemu.log" 2>&1 &
PIDS+=($!)
build/bin/jaco2-slcan-bridge -N "$N" -w 60 "unix:$TMP/serial" "sim:$BUS" >"$TMP/bridge.log" 2>&1 &
BRIDGE=$!
PIDS+=($!)
hb=$(printf '70%X' "$N")
if wait_for 60 "$TMP/qemu.log" "node $N up" && wait_for 60 "$TMP/bus.log" " $hb#"; then
	ok "the image is node $N on the bus (its heartbeat $hb through the bridge)"
else
	bad "the image did not come up on the bus" "$TMP/qemu.log"
	sed 's/^/     | /' "$TMP/bridge.log"
fi
# the HAL checks the image ran on itself before its node started (`check`)
grep '^qemu-mps2 node: hal check' "$TMP/qemu.log" | sed 's/^qemu-mps2 node: /  /'
if grep -q '^qemu-mps2 node: hal check: [0-9]* passed, 0 failed' "$TMP/qemu.log" &&
	! grep -q '^qemu-mps2 node: hal check: FAIL' "$TMP/qemu.log"; then
	ok "the image's HAL checks (firmware/selftest/hal_check.h) on the Cortex-M4F: none failed"
else
	bad "the image's HAL checks" "$TMP/qemu.log"
fi
for id in 1 2 3 4 5 6 7 8 9; do
	[ "$id" = "$N" ] && continue
	"$NODE" --bus "sim:$BUS" --id "$id" >"$TMP/node$id.log" 2>&1 &
	PIDS+=($!)
done
sleep 1

# 3. bring-up of the mixed arm
if MASTER status >"$TMP/up.log" 2>&1 && grep -q '"event": "bringup_ok"' "$TMP/up.log" &&
	[ "$(grep '^{"status"' "$TMP/up.log" | grep -o '"drive": "operation enabled"' | wc -l)" = 9 ]; then
	ok "bring-up: nine nodes operation enabled, node $N the image"
else
	bad "bring-up" "$TMP/up.log"
fi

# 4. move joint N
if MASTER joint "$N" "$GOAL" --hold 3 >"$TMP/move.log" 2>&1; then
	p=$(field "$TMP/move.log" "$N" position_deg)
	q=$(field "$TMP/move.log" "$N" target_deg)
	if near "$q" "$GOAL" 0.0005 && near "$p" "$GOAL" 1.0; then
		ok "joint $N (the image) moved to $GOAL deg: at $p deg"
	else
		bad "joint $N target $q, at $p, goal $GOAL" "$TMP/move.log"
	fi
else
	bad "move of joint $N (exit status)" "$TMP/move.log"
fi

# 5. the image's OD through python-canopen, beside a Linux node of its type
case $N in 1|2|3) eds=jaco2_big peer=$((N % 3 + 1));; 4|5|6) eds=jaco2_small peer=$(((N - 3) % 3 + 4));;
	*) eds=jaco2_finger peer=$(((N - 6) % 3 + 7));; esac
if timeout 120 env PYTHONDONTWRITEBYTECODE=1 "$PY" tests/arm/read_od.py "$BUS" "$N" "$peer" \
	"firmware/od/eds/$eds.eds" "$GOAL" >"$TMP/od.log" 2>&1; then
	cat "$TMP/od.log"
	ok "python-canopen read the image's OD (EDS and the Linux node $peer agree)"
else
	bad "python-canopen on the image" "$TMP/od.log"
fi

# 6. measured: the image's heartbeat period on the bus (wall time) against
#    its 0x1017, over the run so far (SysTick drives it: a late qemu shows)
hbt=$(sed -n 's/.*heartbeat time 0x1017 *image (node [0-9]*): *\([0-9]*\).*/\1/p' "$TMP/od.log")
grep " $hb#" "$TMP/bus.log" | sed -n 's/^(\([0-9.]*\)).*/\1/p' | tail -n 100 >"$TMP/hb.t"
awk -v want="${hbt:-0}" 'NR == 1 { a = $1 } { b = $1; n = NR }
	END { if (n > 1 && want > 0) printf "@@ the image'"'"'s heartbeat on the bus: %.1f ms mean over %d periods (0x1017: %d ms)\n", (b - a) * 1000 / (n - 1), n - 1, want }' "$TMP/hb.t"
# 7. lost communication: the bridge goes away while the master holds the
#    arm; the master names node N and the rest hold; the image, cut off,
#    stops on its own (its 0x1016 watch of the host) and holds, powered;
#    read back through a new bridge
#    (the master holds the rest until stopped: once it has said so, it is
#    stopped as a user would, SIGTERM, and exits 2, a node lost)
MASTER up --hold 60 >"$TMP/cut.log" 2>&1 &
mpid=$!
wait_for 120 "$TMP/cut.log" '"bringup_ok"\|"bringup_failed"'
sleep 0.5
kill "$BRIDGE" 2>/dev/null
wait "$BRIDGE" 2>/dev/null
cut_at=$SECONDS
wait_for 60 "$TMP/cut.log" "\"event\": \"hold\", \"node\": $N, "
pkill -TERM -f "^build/bin/jaco2 up --hold 60 --bus sim:$BUS " # not its timeout
wait "$mpid"
rc=$?
if [ $rc = 2 ] && grep -q "\"event\": \"node_lost\", \"node\": $N," "$TMP/cut.log" &&
	grep -q "\"event\": \"hold\", \"node\": $N, .*hold (quick stop active, powered): node $N lost" "$TMP/cut.log"; then
	ok "bridge cut: the master lost node $N, the others hold"
else
	bad "bridge cut (master exit status $rc)" "$TMP/cut.log"
fi
sleep $((cut_at + 5 - SECONDS > 0 ? cut_at + 5 - SECONDS : 0)) # 5 s after the cut: beyond the image's watch of the host (4 s)
build/bin/jaco2-slcan-bridge -N "$N" -w 60 "unix:$TMP/serial" "sim:$BUS" >>"$TMP/bridge.log" 2>&1 &
BRIDGE=$!
PIDS+=($!)
if timeout 120 env PYTHONDONTWRITEBYTECODE=1 "$PY" tests/arm/read_held.py "$BUS" "$N" \
	"firmware/od/eds/$eds.eds" "$GOAL" >"$TMP/held.log" 2>&1; then
	cat "$TMP/held.log"
	ok "the image cut off stopped and holds at $GOAL deg, powered (quick stop active, 0x8130)"
else
	bad "the image after the cut" "$TMP/held.log"
fi

# 8. python-can's own slcan interface on a second image's UART (a pty), no
#    bridge: the image is an SLCAN adapter as python-can and slcand see one
if "$PY" -c 'import serial' 2>/dev/null; then
	qemu-system-arm -M mps2-an386 -nographic -monitor none \
		-semihosting-config "enable=on,target=native,arg=fw,arg=id=5" -kernel "$ELF" \
		-serial pty >"$TMP/qemu-pty.log" 2>&1 &
	PIDS+=($!)
	wait_for 60 "$TMP/qemu-pty.log" "node 5 up"
	pty=$(sed -n 's|.*redirected to \(/dev/pts/[0-9]*\).*|\1|p' "$TMP/qemu-pty.log")
	if [ -n "$pty" ] && timeout 120 env PYTHONDONTWRITEBYTECODE=1 "$PY" tests/arm/pycan_slcan.py \
		"$pty" 5 >"$TMP/pycan.log" 2>&1; then
		cat "$TMP/pycan.log"
		ok "python-can's slcan interface on the image's UART ($pty): V, N, an SDO upload"
	else
		bad "python-can's slcan interface on the image's UART (${pty:-no pty})" "$TMP/pycan.log"
	fi
else
	echo "skip python-can's slcan interface: no pyserial in $PY (tests/requirements.txt; make deps)"
fi

kill "$BRIDGE" 2>/dev/null && wait "$BRIDGE" 2>/dev/null
sed 's/^/     /' "$TMP/bridge.log"
grep 'control periods' "$TMP/qemu.log" | tail -n 1 | sed 's/^qemu-mps2 node: /@@ the image: /'
# Both bridges' closing counts: no line refused by the image, the second
# bridge's included (it ends the half line the first one left, then opens).
if [ "$(grep -c ' 0 refused by the device (BELL)' "$TMP/bridge.log")" = 2 ]; then
	ok "the image refused no line of either bridge"
else
	bad "the image refused lines (BELL)" "$TMP/bridge.log"
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
