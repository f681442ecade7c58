#!/usr/bin/env bash
# Suite "dbc_decode": the shipped DBC decodes a run's candump log into the
# values the host publishes on LCM (tests/dbc/decode_vs_lcm.py): jaco2-sim in
# lockstep with its candump log, `jaco2 telemetry --clock lockstep` on LCM,
# in a network namespace of its own (lo up, the multicast route, ttl=0); once
# at the default SYNC rate (PDO map standard), once at 400 Hz (map fast).
# once on a CAN FD bus (1 Mbit/s arbitration, 5 Mbit/s data) at 500 Hz (map fd,
# every field of every node in one FD TPDO at every SYNC), once with an 8 Mbit/s
# data phase at 1 kHz (map fd_shared: the same TPDOs, one RPDO for every node).
#   tests/dbc/run.sh [--rate HZ] [--dbitrate BPS] [--map NAME] [--dbc FILE]   one run with these options
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
for b in build/bin/jaco2 build/bin/jaco2-sim build/bin/jaco2-bus build/venv/bin/cantools; do
	[ -x "$b" ] || { echo "dbc_decode: $b is missing (make all)"; exit 1; }
done
one() {
	netns_run bash -c '
	  d=$(mktemp -d /tmp/dbc_decode.XXXXXX)
	  PYTHONDONTWRITEBYTECODE=1 build/venv/bin/python tests/dbc/decode_vs_lcm.py "$d" "$@"; rc=$?
	  [ $rc -eq 0 ] && rm -rf "$d" || echo "dbc_decode: the run is kept in $d"
	  exit $rc
	' dbc "$@"
}
# The example of docs/protocol.md ("Decoding the bus: the DBC files"), as
# written but in a folder of its own: joint 2 is moved to 190 deg, the decoded
# line must say so in deg.
doc_example() {
	local block
	block=$(awk '/<!-- run: suite dbc_decode/ { on = 1; next } on && /^```sh/ { inb = 1; next }
	             inb && /^```/ { exit } inb { print }' docs/protocol.md)
	[ -n "$block" ] || { echo "FAIL docs/protocol.md has no block marked <!-- run: suite dbc_decode -->"; return 1; }
	netns_run bash -c '
	  d=$(mktemp -d /tmp/dbc_doc.XXXXXX)
	  out=$(bash -c "${1//\/tmp\/jaco2-dbc/$d/jaco2-dbc}" 2>"$d/err"); rc=$?
	  echo "$out"
	  v=$(sed -nE "s/.* :: TPDO1_node2\(Statusword: [0-9]+, Modes_of_operation_display: 8, Position_actual_value: ([0-9.]+) deg\)$/\1/p" <<<"$out")
	  if [ $rc -eq 0 ] && [ -n "$v" ] && awk -v v="$v" "BEGIN { exit !(v > 189.5 && v < 190.5) }"; then
	    echo "ok   the example of docs/protocol.md runs as written: joint 2 at 190 deg, decoded"; rm -rf "$d"; exit 0
	  fi
	  echo "FAIL the example of docs/protocol.md (exit $rc): $(tail -5 "$d/err")"; exit 1
	' doc "$block"
}
if [ $# -gt 0 ]; then one "$@"; exit; fi
rc=0 pass=0 fail=0
count() {  # adds a run's closing "N passed, N failed" to the totals
	local p f
	read -r p f < <(sed -nE 's/^([0-9]+) passed, ([0-9]+) failed$/\1 \2/p' "$1" | tail -1)
	pass=$((pass + ${p:-0})); fail=$((fail + ${f:-1}))
}
log=$(mktemp)
echo "@@ dbc_decode: the example of docs/protocol.md"
if doc_example; then pass=$((pass + 1)); else fail=$((fail + 1)); rc=1; fi
echo "@@ dbc_decode: SYNC 100 Hz (PDO map standard)"
one --rate 100 | tee "$log"; [ "${PIPESTATUS[0]}" -eq 0 ] || rc=1; count "$log"
echo "@@ dbc_decode: SYNC 400 Hz (PDO map fast)"
one --rate 400 | tee "$log"; [ "${PIPESTATUS[0]}" -eq 0 ] || rc=1; count "$log"
echo "@@ dbc_decode: CAN FD 1/5 Mbit/s, SYNC 500 Hz (PDO map fd)"
one --rate 500 --dbitrate 5000000 | tee "$log"; [ "${PIPESTATUS[0]}" -eq 0 ] || rc=1; count "$log"
echo "@@ dbc_decode: CAN FD 1/8 Mbit/s, SYNC 1000 Hz (PDO map fd_shared)"
one --rate 1000 --dbitrate 8000000 --map fd_shared | tee "$log"; [ "${PIPESTATUS[0]}" -eq 0 ] || rc=1; count "$log"
rm -f "$log"
echo "dbc_decode: $pass passed, $fail failed"
exit $rc
