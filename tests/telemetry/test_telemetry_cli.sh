#!/usr/bin/env bash
# Suite "telemetry_cli": `jaco2 telemetry` and `jaco2 monitor` refuse bad
# arguments with exit 1 and a message naming the problem, and fail with exit 2
# and a reason when they cannot start (no bus, no status). In a private
# network namespace (LCM on lo, ttl=0). Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
if [ "${1:-}" != "--inner" ]; then
	. tests/tools/netns.sh
	netns_run "$0" --inner
	exit
fi
export ASAN_OPTIONS=detect_leaks=0
J=build/bin/jaco2
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }
expect() { # NAME WANT_RC STDERR_PATTERN ARGS...
	local name=$1 want=$2 pat=$3 err rc
	shift 3
	err=$(timeout 20 "$J" "$@" 2>&1 >/dev/null); rc=$?
	if [ $rc -ne "$want" ]; then bad "$name: exit $rc, want $want ($err)"; return; fi
	grep -qE -- "$pat" <<<"$err" && ok "$name" || bad "$name: no /$pat/ in: $err"
}
out=$(timeout 20 "$J" telemetry --help 2>/dev/null); rc=$?
[ $rc = 0 ] && grep -q "^Usage: jaco2 telemetry" <<<"$out" && ok "telemetry --help on stdout" || bad "telemetry --help: exit $rc: $out"
expect "telemetry --rate 0"          1 "--rate '0': expected 1..1000 Hz"  telemetry --rate 0
expect "telemetry --rate abc"        1 "--rate 'abc'"                     telemetry --rate abc
expect "telemetry --nodes 10"        1 "--nodes '10': expected a whole number 1..9" telemetry --nodes 10
expect "telemetry --host-watch 50"   1 "--host-watch '50'"                telemetry --host-watch 50
expect "telemetry unknown option"    1 "unknown option '--fly'"           telemetry --fly
expect "telemetry missing value"     1 "--bus needs a value"              telemetry --bus
expect "telemetry operand"           1 "unexpected argument 'now'"        telemetry now
expect "telemetry bad LCM URL"       1 "LCM URL 'http://x'"               telemetry --lcm-url http://x
expect "telemetry bad bus"           2 "jaco2 telemetry: "                telemetry --bus nosuch:bus --duration 1
expect "monitor --period 0"          1 "--period must be > 0"             monitor --period 0
expect "monitor unknown option"      1 "unrecognized arguments: --fly"    monitor --fly
expect "monitor: no status"          2 "no JACO2_STATUS within 1 s"       monitor --once --timeout 1
expect "move needs six angles"       1 "move needs six angles"            move 1 2 3
expect "fingers open|close"          1 "fingers needs open or close"      fingers ajar
echo "$pass passed, $fail failed"
[ $fail = 0 ]
