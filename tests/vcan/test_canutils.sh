#!/usr/bin/env bash
# test_canutils: the tools on a real vcan bus -- can-utils (candump, cansend)
# and the project's Python (python-can, canopen, lcm from build/venv) -- and
# what the vcan runner promises (both buses up with mtu 72, lo with the LCM
# multicast route, root, the project's root as cwd, a writable VCAN_OUT).
#
#   tests/vcan/run.sh tests/vcan/test_canutils.sh
#
# Each check prints "ok ..." or "FAIL ..."; the last line is
# "N passed, N failed" and the exit status is non-zero when a check failed.
set -u
cd "$(dirname "$0")/../.."

PY=build/venv/bin/python
pass=0
fail=0
T0=$EPOCHREALTIME
stamp() { [ -z "${CANUTILS_TIMES:-}" ] || echo "  ($(awk -v a="$T0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }') s)"; }
ok() { pass=$((pass + 1)); echo "ok   $*"; stamp; }
bad() { fail=$((fail + 1)); echo "FAIL $*"; }
# check NAME COMMAND...: the command's exit status decides.
check() {
	local name=$1
	shift
	if "$@"; then ok "$name"; else bad "$name"; fi
}
finish() {
	echo "test_canutils: $pass passed, $fail failed"
	[ "$fail" -eq 0 ]
	exit
}

work=$(mktemp -d "${VCAN_OUT:-/tmp}/canutils.XXXXXX") || { bad "a work directory"; finish; }
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT

# ---- what the runner promises ---------------------------------------------------
for t in candump cansend ip; do
	command -v "$t" >/dev/null || { bad "$t is installed (can-utils, iproute2)"; finish; }
done
check "runs as root" test "$(id -u)" -eq 0
check "cwd is the project's root" test -f tests/vcan/run.sh
for i in vcan0 vcan1; do
	check "$i is up" grep -q '[<,]UP[,>]' <<<"$(ip -br link show dev "$i" 2>&1)"
	check "$i has mtu 72 (CAN FD)" test "$(cat "/sys/class/net/$i/mtu" 2>/dev/null)" = 72
done
check "lo is up" grep -q '[<,]UP[,>]' <<<"$(ip -br link show dev lo 2>&1)"
check "the multicast route 224.0.0.0/4 is on lo" \
	grep -q '^224.0.0.0/4 dev lo' <<<"$(ip route show table all 2>&1)"
check "VCAN_OUT is writable" touch "$work/probe"
check "VCAN_ROUTE and VCAN_KERNEL are set" test -n "${VCAN_ROUTE:-}" -a -n "${VCAN_KERNEL:-}"

# ---- candump around a few sends ---------------------------------------------------
# dump_start FILE IFACE[,FILTERS] [IFACE...]: candump -L into FILE, returning
# once candump sees the marker 7EE on vcan0 (so nothing sent later is missed).
# dump_stop FILE: marker 7EF, candump stops; FILE keeps "iface frame" lines
# between the markers.
DUMP_PID=
seen() {
	local line
	[ -f "$1" ] || return 1
	while IFS= read -r line; do
		[[ $line == *"$2"* ]] && return 0
	done <"$1"
	return 1
}
dump_start() {
	local file=$1 i
	shift
	candump -L "$@" >"$file.raw" 2>"$file.err" &
	DUMP_PID=$!
	# (bash's own read, not grep: every process costs under qemu's TCG)
	for ((i = 0; i < 100; i++)); do
		cansend vcan0 7EE#
		seen "$file.raw" ' vcan0 7EE#' && return 0
		sleep 0.1
	done
	echo "  candump never saw the start marker: $(cat "$file.err")"
	return 1
}
dump_stop() {
	local file=$1 i
	cansend vcan0 7EF#
	for ((i = 0; i < 100; i++)); do
		seen "$file.raw" ' vcan0 7EF#' && break
		sleep 0.1
	done
	kill "$DUMP_PID" 2>/dev/null
	wait "$DUMP_PID" 2>/dev/null
	# CAN FD flags: the kernel may add CANFD_FDF (4), which only marks the
	# format; BRS (1) and ESI (2) are what a frame carries.
	# (the start marker may have gone out more than once)
	awk '$3 == "7EF#" { exit }
	$3 == "7EE#" { started = 1; next }
	started {
		f = $3
		if (match(f, /##[0-9A-F]/)) {
			v = index("0123456789ABCDEF", substr(f, RSTART + 2, 1)) - 1
			if (v % 8 >= 4) v -= 4
			f = substr(f, 1, RSTART + 1) substr("0123456789AB", v + 1, 1) substr(f, RSTART + 3)
		}
		print $2, f
	}
	' "$file.raw" >"$file"
}
# same FILE EXPECTED NAME: the frames candump saw are exactly EXPECTED.
same() {
	if [ "$(cat "$1")" = "$2" ]; then
		ok "$3"
	else
		bad "$3"
		echo "  expected:"
		sed 's/^/  | /' <<<"$2"
		echo "  candump saw:"
		sed 's/^/  | /' "$1"
	fi
}

fd64=$(for i in $(seq 0 63); do printf '%02X' $(((i * 7 + 3) & 255)); done)
if dump_start "$work/all" vcan0 vcan1; then
	cansend vcan0 123#DEADBEEF
	cansend vcan0 1FFFFFFF#0011223344556677
	cansend vcan0 000#
	cansend vcan0 7FF#R
	cansend vcan0 00000123#R3
	cansend vcan1 321##1"$fd64"
	cansend vcan1 05A##0112233445566778899AABBCC
	dump_stop "$work/all"
	same "$work/all" "vcan0 123#DEADBEEF
vcan0 1FFFFFFF#0011223344556677
vcan0 000#
vcan0 7FF#R
vcan0 00000123#R3
vcan1 321##1$fd64
vcan1 05A##0112233445566778899AABBCC" \
		"cansend -> candump: classic (standard, extended, empty, remote) and CAN FD (64 bytes with BRS, 12 bytes)"
else
	bad "candump starts on vcan0 and vcan1"
fi

if dump_start "$work/filter" vcan0,123:7FF,7EE:7FF,7EF:7FF; then
	cansend vcan0 124#01
	cansend vcan0 123#02
	cansend vcan0 00000123#03
	cansend vcan0 523#04
	dump_stop "$work/filter"
	# 123:7FF has no EFF bit in its mask: the extended 00000123 matches too.
	same "$work/filter" "vcan0 123#02
vcan0 00000123#03" "candump with a filter (123:7FF) receives only the matching ids"
else
	bad "candump with a filter starts"
fi

if dump_start "$work/isolation" vcan1 vcan0,7EE:7FF,7EF:7FF; then
	cansend vcan0 111#01
	cansend vcan1 222#02
	dump_stop "$work/isolation"
	same "$work/isolation" "vcan1 222#02" "candump on vcan1 does not see vcan0's frames"
else
	bad "candump on vcan1 starts"
fi

check "cansend refuses a malformed frame (1#: an id of one digit)" \
	bash -c '! cansend vcan0 1# 2>/dev/null'
# Too much data: cansend refuses it or cuts it; the bus never carries more.
if dump_start "$work/long" vcan0 vcan1; then
	cansend vcan0 124#112233445566778899 2>/dev/null
	cansend vcan1 125##0"$fd64"AA 2>/dev/null
	dump_stop "$work/long"
	long=$(awk '{ split($2, p, "#"); d = p[length(p)]; if ($2 ~ /##/) d = substr(d, 2)
		n = length(d) / 2; if (($2 ~ /##/ && n > 64) || ($2 !~ /##/ && n > 8)) print }' "$work/long")
	check "9 bytes to a classic frame, 65 to an FD frame: none goes on the bus longer than allowed" \
		test -z "$long"
	[ -z "$long" ] || echo "  candump saw: $long"
else
	bad "candump starts for the length checks"
fi

# ---- the project's Python on the bus -------------------------------------------------
if [ -x "$PY" ]; then
	if dump_start "$work/py" vcan0,5C5~7FF vcan1; then  # (not the periodic frames)
		"$PY" tests/vcan/canutils_py.py >"$work/py.out" 2>&1
		echo "py_rc=$?" >>"$work/py.out"
		dump_stop "$work/py"
		while read -r status name; do
			case $status in
			ok) ok "$name" ;;
			FAIL) bad "$name" ;;
			py_rc=0) ;;
			py_rc=*) bad "tests/vcan/canutils_py.py exits with 0 (${status#py_rc=})" ;;
			*) echo "  | $status $name" ;;
			esac
		done <"$work/py.out"
		same "$work/py" "vcan0 1A2B3C4D#0102030405060708
vcan1 0C3##1$fd64
vcan0 456#CAFE
vcan1 12345678##1${fd64:0:96}" "python-can's socketcan interface -> candump: the frames python sent"
	else
		bad "candump starts for the Python checks"
	fi
else
	bad "the project's venv ($PY) exists (make deps)"
fi

finish
