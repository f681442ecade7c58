#!/usr/bin/env bash
# Suite of the `jaco2` command as an operator runs it: the JSON of
# `jaco2 fk` against the poses derived by hand in docs/kinematics.md, gravity
# at the DH-figure pose, usage on stderr, exit 1 with a named problem on every
# kind of bad argument. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
J=${JACO2:-build/bin/jaco2}
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }

# check_json NAME PYTHON-EXPR ARGS... : runs jaco2 ARGS, parses stdout as JSON
# into `d` and asserts the expression (math available); exit status must be 0.
check_json() {
  local name=$1 expr=$2; shift 2
  local out rc
  out=$("$J" "$@" 2>/tmp/jaco2_cli_err.$$); rc=$?
  if [ $rc -ne 0 ]; then bad "$name (exit $rc: $(cat /tmp/jaco2_cli_err.$$))"; return; fi
  if python3 -c '
import json, math, sys
d = json.loads(sys.argv[1])
ok = eval(sys.argv[2], {"math": math, "d": d, "near": lambda a, b, t=1e-6: all(abs(x - y) <= t for x, y in zip(a, b)) and len(a) == len(b)})
sys.exit(0 if ok else 1)' "$out" "$expr"; then ok "$name"; else bad "$name: $out"; fi
}

# check_usage NAME WANT_RC STDERR_PATTERN ARGS... : exit status and a message.
check_usage() {
  local name=$1 want=$2 pat=$3; shift 3
  local out err rc
  out=$("$J" "$@" 2>/tmp/jaco2_cli_err.$$); rc=$?
  err=$(cat /tmp/jaco2_cli_err.$$)
  if [ $rc -ne "$want" ]; then bad "$name: exit $rc, want $want ($err)"; return; fi
  if ! grep -qE -- "$pat" <<<"$err"; then bad "$name: stderr lacks /$pat/: $err"; return; fi
  if [ -n "$out" ]; then bad "$name: printed on stdout: $out"; return; fi
  ok "$name"
}

# check_help NAME STDOUT_PATTERN ARGS... : help on stdout, nothing on stderr, exit 0.
check_help() {
  local name=$1 pat=$2; shift 2
  local out err rc
  out=$("$J" "$@" 2>/tmp/jaco2_cli_err.$$); rc=$?
  err=$(cat /tmp/jaco2_cli_err.$$)
  if [ $rc -ne 0 ]; then bad "$name: exit $rc, want 0 ($err)"; return; fi
  if [ -n "$err" ]; then bad "$name: printed on stderr: $err"; return; fi
  if ! grep -qE -- "$pat" <<<"$out"; then bad "$name: stdout lacks /$pat/: $out"; return; fi
  ok "$name"
}

c=0.8660254037844386
# Reset pose [180]*6 (docs/kinematics.md, pose A).
check_json "fk reset position" 'near(d["position_m"], [0.0, 0.2595142, 0.8769725])' \
  fk --deg 180 180 180 180 180 180
check_json "fk reset rotation" "all(near(r, w, 1e-9) for r, w in zip(d['rotation'], [[0,1,0],[0.5,0,$c],[$c,0,-0.5]]))" \
  fk --deg 180 180 180 180 180 180
# Quaternion: unit, w >= 0, and the same rotation as the matrix.
check_json "fk quaternion matches rotation" '
(lambda x, y, z, w, R: abs(x*x + y*y + z*z + w*w - 1) < 1e-12 and w >= 0 and
 all(abs(a - b) < 1e-9 for a, b in zip(
   [1 - 2*(y*y + z*z), 2*(x*y - z*w), 2*(x*z + y*w),
    2*(x*y + z*w), 1 - 2*(x*x + z*z), 2*(y*z - x*w),
    2*(x*z - y*w), 2*(y*z + x*w), 1 - 2*(x*x + y*y)], sum(R, []))))(*d["quaternion_xyzw"], d["rotation"])' \
  fk --deg 275 167.5 57.5 240 82.5 75
# The DH-figure pose [180, 270, 90, 180, 180, 0] (pose B).
check_json "fk DH-figure position" 'near(d["position_m"], [0.41, 0.2595142, 0.0840275])' \
  fk --deg 180 270 90 180 180 0
check_json "fk DH-figure rotation" "all(near(r, w, 1e-9) for r, w in zip(d['rotation'], [[0,1,0],[-0.5,0,$c],[$c,0,0.5]]))" \
  fk --deg 180 270 90 180 180 0
# The torque-zero pose [*, 180, 180, 0, 0, 180] (pose C): hand straight up.
check_json "fk torque-zero pose" 'near(d["position_m"], [0.0, -0.0643, 1.1811451]) and near([r[2] for r in d["rotation"]], [0, 0, 1], 1e-9)' \
  fk --deg 180 180 180 0 0 180
check_json "fk radians = degrees" 'near(d["position_m"], [0.41, 0.2595142, 0.0840275])' \
  fk --rad 3.141592653589793 4.71238898038469 1.5707963267948966 3.141592653589793 3.141592653589793 0
check_json "fk --frames gives frames 1..6" 'len(d["frames"]) == 6 and near(d["frames"][5]["position_m"], d["position_m"], 1e-12) and near(d["frames"][1]["position_m"], [0.41, 0, 0.2755])' \
  fk --deg 180 270 90 180 180 0 --frames
check_json "gravity at DH-figure pose" 'near(d["tau_g_Nm"], [0, -9.6095, 0, 0, 0, 0], 1e-4)' \
  gravity --deg 180 270 90 180 180 0
check_json "gravity free at torque-zero pose" 'max(abs(t) for t in d["tau_g_Nm"]) < 1e-9' \
  gravity --deg 37 180 180 0 0 180
check_json "accel joint 1 reads -g (its z_A points down)" 'near(d["accel_at_rest_m_s2"][0], [0, 0, -9.80665], 1e-9) and near(d["accel_at_rest_m_s2"][3], [0, 0, 9.80665], 1e-9)' \
  accel --deg 180 270 90 180 180 0
check_json "--ignore-limits computes anyway" 'len(d["position_m"]) == 3' \
  fk --deg 180 20 180 180 180 180 --ignore-limits

check_help "--help on stdout with examples" '^Examples:' --help
check_help "help on stdout" '^Usage: jaco2 SUBCOMMAND' help
check_help "fk --help on stdout with examples" 'jaco2 fk --deg 180 270 90 180 180 0' fk --help
check_help "help fk = fk --help" 'jaco2 fk --deg 180 270 90 180 180 0' help fk
# every subcommand of the table: --help and `help CMD`, on stdout, exit 0
for cmd in $("$J" --help | sed -n 's/^  \([a-z][a-z-]*\) .*/\1/p' | sort -u); do
  check_help "$cmd --help on stdout" "[Uu]sage: .*$cmd" "$cmd" --help
  check_help "help $cmd on stdout" "[Uu]sage: .*$cmd" help "$cmd"
done
check_usage "no arguments" 1 '^jaco2: missing SUBCOMMAND \(available: fk, .*; jaco2 --help\)$'
check_usage "help of an unknown subcommand" 1 "unknown subcommand 'fly'" help fly
check_usage "unknown subcommand lists the available" 1 "unknown subcommand 'fly' \\(available: fk, gravity, accel, up, status" fly
check_usage "five angles" 1 'expected 6 joint angles after --deg, got 5' fk --deg 1 2 3 4 5
check_usage "seven angles" 1 "unexpected number '7'" fk --deg 180 180 180 180 180 180 7
check_usage "not a number" 1 "joint 4 angle 'abc' is not a finite number" fk --deg 180 180 180 abc 180 180
check_usage "nan refused" 1 "joint 1 angle 'nan' is not a finite number" fk --deg nan 180 180 180 180 180
check_usage "no angles" 1 'missing joint angles' fk
check_usage "unknown option" 1 "unknown option '--fast'" fk --fast --deg 1 2 3 4 5 6
# The arm's commands: their options are checked before LCM or a bus is touched.
check_help "--help names recover" 'recover +\[--bus SPEC\]' --help
check_help "--help shows a command through the daemon" '^  jaco2 joint 2 150$' --help
check_help "joint --help: through a daemon, then the master's options" \
  'through it and this never opens the bus' joint --help
check_help "joint --help has the master's usage too" '--host-watch MS' joint --help
check_help "recover --help says what it is without a daemon" 'recover. is then the bring-up' recover --help
check_usage "--timeout not a number" 1 "--timeout 'soon': expected seconds > 0" joint 2 150 --timeout soon
check_usage "--timeout zero" 1 "--timeout '0': expected seconds > 0" joint 2 150 --timeout=0
check_usage "--lcm-url of another scheme" 1 "LCM URL 'http://x': expected udpm://" joint 2 150 --lcm-url http://x
check_usage "--lcm-url without a value" 1 '--lcm-url needs a value' joint 2 150 --lcm-url
check_usage "--bus without a value" 1 '--bus needs a value' move 180 180 180 180 180 180 --bus
check_usage "unknown option of an arm command" 1 "jaco2 joint: unknown option '--fast'" joint 2 150 --fast
# Every option with a value takes it as the next argument or after '=' (-sVALUE
# for the short ones); a missing value or an out-of-range number is named,
# with the range, before LCM or a bus is touched (exit 1).
check_usage "--hold 1e15 is out of range, named with its range" 1 \
  "jaco2 up: --hold '1e15': expected 0\.\.1000000 s" up --hold 1e15 --bus sim:/nonexistent/bus
check_usage "--hold=-1 is out of range" 1 "--hold '-1': expected 0\.\.1000000 s" up --hold=-1
check_usage "--speed 5 names its range" 1 "--speed '5': expected \(0, 1\] of every speed cap" \
  joint 2 150 --speed 5
check_usage "-s0 names its range" 1 "--speed '0': expected \(0, 1\]" joint 2 150 -s0
check_usage "-T 100 names its range" 1 "--heartbeat-timeout '100': expected 150\.\.60000 ms" up -T 100
check_usage "-S 5 names its range" 1 "--sdo-timeout '5': expected 10\.\.60000 ms" up -S 5
check_usage "-W 1e9 names its range" 1 "--host-watch '1e9': expected 200\.\.60000 ms" up -W 1e9
check_usage "-r 0 names its range" 1 "--rate '0': expected 1\.\.1000 Hz" status -r 0
check_usage "-n 3.5 is not a whole number" 1 "--nodes '3.5': expected a whole number 1\.\.9" status -n 3.5
check_usage "-C 5 names its range" 1 "--cmd-timeout '5': expected a whole number 0 \(off\) or 10\.\.60000 ms" up -C 5
check_usage "--clock fast" 1 "--clock 'fast': expected real or lockstep" up --clock fast
check_usage "--timeout 1e300 names its range" 1 "--timeout '1e300': expected seconds > 0, at most 1000000" \
  joint 2 150 --timeout 1e300
check_usage "--hold followed by another option: a missing value, named" 1 \
  "--hold needs a value \(got '--bus', an option\): --hold VALUE or --hold=VALUE" up --hold --bus sim:/x
check_usage "-s at the end: a missing value, said how to give one" 1 "-s needs a value: -s VALUE or -sVALUE" \
  joint 2 150 -s
check_usage "--no-wait takes no value" 1 "--no-wait takes no value" joint 2 150 --no-wait=1
check_usage "--frames given a value, then again without: still refused" 1 "--frames takes no value" \
  fk --deg 0 180 180 0 0 0 --frames=1 --frames
# Accepted in both forms: the command gets as far as the (absent) bus (exit 2).
for form in "--speed 0.5 -T 300 -S 100 -W 500 -H 1 -r 50 -n 9 -C 0 --clock real --bus" \
            "--speed=0.5 --heartbeat-timeout=300 --sdo-timeout=100 --host-watch=500 --hold=1 --rate=50 --nodes=9 --cmd-timeout=0 --clock=real --bus" \
            "-s0.5 -T300 -S100 -W500 -H1 -r50 -n9 -C0 -b"; do
  # shellcheck disable=SC2086
  check_usage "options with values accepted: ${form%% *} ..." 2 "sim:/nonexistent/bus: connect: No such file" \
    joint 2 150 $form sim:/nonexistent/bus --lcm-url memq://
done
# One parser for every command (host/canopen/args.h): the same forms and the
# same words everywhere; a negative number is an operand, not an option.
check_usage "a negative angle is an operand, options after it" 2 "sim:/nonexistent/bus: connect: No such file" \
  move 180 180 180 180 -10 180 --bus sim:/nonexistent/bus --lcm-url memq://
check_usage "-- ends the options" 1 "move: '--x' is not an angle" \
  move --bus sim:/nonexistent/bus --lcm-url memq:// -- 180 180 180 180 180 --x
check_usage "telemetry flag given a value" 1 "^jaco2 telemetry: --accept-commands takes no value \(jaco2 telemetry --help\)$" \
  telemetry --accept-commands=yes
check_usage "telemetry --duration out of range" 1 "--duration '-1': expected 0\.\.10000000 s" telemetry --duration=-1
check_usage "telemetry -d without a value" 1 "-d needs a value: -d VALUE or -dVALUE" telemetry -d
check_usage "sdo --sdo-timeout names its range" 1 "^jaco2 sdo: --sdo-timeout '5': expected 10\.\.60000 ms" \
  sdo read 1 0x1008:0 -S 5
check_usage "sdo unknown option" 1 "^jaco2 sdo: unknown option '--fly' \(jaco2 sdo --help\)$" sdo read 1 0x1008:0 --fly=2
check_usage "scan --ids backwards" 1 "--ids '9-1': expected A-B with 1 <= A <= B <= 127" scan --ids=9-1
check_usage "scan --listen names its range" 1 "--listen '1e6': expected 0\.\.60000 ms" scan --listen 1e6
check_json "fk takes -.5 as a negative angle" 'len(d["position_m"]) == 3' fk --rad 3 4 1.5 -.5 3 0 --ignore-limits
check_usage "telemetry --watch-host is refused, naming --host-watch" 1 \
  "^jaco2 telemetry: --watch-host is now --host-watch \(the same value; jaco2 telemetry --help\)$" telemetry --watch-host=500
# One name for one thing in every command (docs/host.md, "Options"): the
# master's old spellings are refused, naming the new one; the daemon takes the
# master's short letters.
check_usage "--hb-timeout is refused, naming --heartbeat-timeout" 1 \
  '^jaco2 up: --hb-timeout is now --heartbeat-timeout \(the same value; jaco2 up --help\)$' up --hb-timeout 300
check_usage "--watch-host= is refused, naming --host-watch" 1 '--watch-host is now --host-watch' \
  joint 2 150 --watch-host=500
check_usage "telemetry --hb-timeout is refused, naming --heartbeat-timeout" 1 \
  '^jaco2 telemetry: --hb-timeout is now --heartbeat-timeout' telemetry --hb-timeout 300
check_usage "telemetry -T names --heartbeat-timeout" 1 "--heartbeat-timeout '100': expected 150\.\.60000 ms" telemetry -T 100
check_usage "telemetry -W names --host-watch" 1 "--host-watch '1e9'" telemetry -W1e9
check_usage "telemetry -C names --cmd-timeout" 1 "--cmd-timeout '5': expected a whole number 0 \(off\) or 10\.\.60000 ms" telemetry -C 5
check_usage "telemetry -S names --sdo-timeout" 1 "--sdo-timeout '5': expected 10\.\.60000 ms" telemetry -S 5
check_usage "arm commands take -u for --lcm-url as telemetry does" 1 "LCM URL 'http://x'" joint 2 150 -u http://x
if out=$(build/bin/jaco2-master-demo --watch-host 500 up 2>&1); [ $? = 1 ] && grep -q -- '--watch-host is now --host-watch' <<<"$out"; then
  ok "jaco2-master-demo refuses --watch-host, naming --host-watch"
else bad "jaco2-master-demo --watch-host: $out"; fi
check_usage "recover takes no arguments" 1 'jaco2 recover: recover takes no arguments' recover now
check_usage "joint 2 below its limit" 1 'joint 2 at 20 deg is outside its software limits \[50, 310\] deg' \
  fk --deg 180 20 180 180 180 180
check_usage "joint 3 above its limit" 1 'joint 3 at 342 deg is outside its software limits \[19, 341\] deg' \
  gravity --deg 180 180 342 180 180 180
# the frame budget is judged before LCM or the bus is opened: a rate no bus
# carries (classic, or CAN FD with its data phase at 5 or 8 Mbit/s) is refused,
# not the missing bus
check_usage "telemetry --rate 1000 at 500 kbit/s refused before the bus" 1 \
  '^jaco2 telemetry: --rate 1000: the cycle needs 1976 bits = 395\.2 % of 500 kbit/s at 1000 Hz; the highest rate within 90 % is 225 Hz; on a CAN FD bus \(5 Mbit/s data phase\) 151\.1 %, at most 592 Hz; with its data phase at 8 Mbit/s 126\.2 %, at most 710 Hz$' \
  telemetry --rate 1000 --bitrate 500000 --bus sim:/nonexistent/bus
# a rate only CAN FD carries, on a classic bus: refused once the bus says what it is
cb=$(mktemp -d /tmp/jaco2_cli_bus.XXXXXX)
build/bin/jaco2-bus "$cb/bus" >/dev/null 2>&1 &
cbp=$!
for _ in $(seq 100); do build/bin/jaco2-bus ctl "$cb/bus" time >/dev/null 2>&1 && break; sleep 0.1; done
check_usage "telemetry --rate 500 on a classic bus: refused, naming the bus" 1 \
  '^jaco2 telemetry: --rate 500 on this classic bus: the cycle needs 1982 bits = 99\.1 % of 1 Mbit/s at 500 Hz; the highest rate within 90 % is 453 Hz$' \
  telemetry --rate 500 --bus "sim:$cb/bus"
kill $cbp 2>/dev/null
wait $cbp 2>/dev/null
rm -rf "$cb"

rm -f /tmp/jaco2_cli_err.$$
echo "@@ jaco2 fk reset: $("$J" fk --deg 180 180 180 180 180 180 | python3 -c 'import json,sys; print([round(v, 4) + 0.0 for v in json.load(sys.stdin)["position_m"]], "m")')"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
