#!/usr/bin/env bash
# Suite "plot": `jaco2 plot` on a short `make run` (host/scripts/run.sh, its
# own LCM port so that no other run's messages mix in): the arm moves joint 2,
# joint 3 and the fingers, the run stops, then `jaco2 plot RUN --out DIR`
# writes the seven PNGs; each must exist and not be blank (pixel variance),
# and those that show limits and caps must show them (pixels of the limit
# colour, drawn without antialiasing). Then what a user gets wrong: --help on
# stdout, a folder that is not a run, a missing folder, a run with no status.
# Prints "N passed, N failed". With --doc it also refreshes the plot the
# docs show, docs/img/plot_velocities.png, from this run.
set -u
cd "$(dirname "$0")/../.."
pass=0
fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && tail -n 20 "$2" | sed 's/^/     | /'; }
. tests/telemetry/session.sh
TMP=$(mktemp -d /tmp/plot_test.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
J=build/bin/jaco2
PY=build/venv/bin/python
echo "@@ plot: a short make run (joints 2, 3 and the fingers move), jaco2 plot, seven PNGs checked"

if ! ip link show vcan0 >/dev/null 2>&1 && [ ! -x build/opt/bin/jaco2-sim ]; then
	echo "FAIL no route for a short run here: no vcan0 and no build/opt/bin/jaco2-sim (make opt)"
	echo "0 passed, 1 failed"
	exit 1
fi

# A private LCM port: this run's daemon, logger, view and commands only.
export LCM_DEFAULT_URL="udpm://239.255.76.67:$((20000 + $$ % 20000))?ttl=0"
run=$TMP/run
RUN_DIR=$run in_session "$TMP/run.log" host/scripts/run.sh --plain
sid=$!
t=0
while [ $t -lt 120 ] && kill -0 "$sid" 2>/dev/null && ! grep -q '^status sync=.* enabled=9/9 ' "$TMP/run.log"; do
	sleep 1
	t=$((t + 1))
done
moved=""
if grep -q '^status sync=.* enabled=9/9 ' "$TMP/run.log"; then
	do_moves() {
		moves=0
		$J joint 2 160 --timeout 60 >>"$TMP/moves.log" 2>&1 && moves=$((moves + 1))
		$J fingers close --timeout 60 >>"$TMP/moves.log" 2>&1 && moves=$((moves + 1))
		$J joint 3 200 --timeout 60 >>"$TMP/moves.log" 2>&1 && moves=$((moves + 1))
		sleep 1
	}
	# a stall since line $1 of the run's events (the moves' own output, cleared before a retry)
	stalled() {
		{ cat "$TMP/moves.log"; tail -n +"$1" "$run/events.jsonl" 2>/dev/null; } | grep -q 'master stalled\|host late'
	}
	do_moves
	again=""
	if [ $moves != 3 ] && stalled 1; then
		# The safety rule at work: a host too late for its SYNC stops the arm.
		# A loaded machine: once more after `jaco2 recover`, as a user would.
		echo "note $moves of 3 moves finished: the master stalled (this machine is loaded); once more after jaco2 recover"
		grep -m 2 'stalled' "$TMP/moves.log" "$run/events.jsonl" | cut -c1-200 | sed 's/^/     | /'
		: >"$TMP/moves.log"
		since=$(($(wc -l <"$run/events.jsonl") + 1))
		if $J recover --timeout 60 >>"$TMP/moves.log" 2>&1; then
			do_moves
		else
			bad "jaco2 recover after the stall failed (status $?)" "$TMP/moves.log"
		fi
		again=" (the second time, after a stall and jaco2 recover)"
	fi
	if [ $moves = 3 ]; then
		moved=1
		ok "a run on its own LCM ($LCM_DEFAULT_URL): joint 2 to 160, fingers closed, joint 3 to 200$again"
	elif [ -n "$again" ] && stalled "$since"; then
		echo "note $moves of 3 moves finished again: this machine is too loaded (the master stalled; see below); plots without them"
		grep -m 2 'stalled' "$TMP/moves.log" "$run/events.jsonl" | cut -c1-200 | sed 's/^/     | /'
	else
		bad "the moves did not all finish ($moves of 3)" "$TMP/moves.log"
	fi
else
	bad "the run brought no nine enabled drives up within 120 s" "$TMP/run.log"
fi
kill -INT -- -"$sid" 2>/dev/null
wait "$sid"
rc=$?
[ $rc = 0 ] && [ -s "$run/telemetry.lcm" ] && ok "the run stopped (status 0) and kept $run" ||
	bad "the run ended with status $rc, telemetry.lcm: $(ls -l "$run/telemetry.lcm" 2>&1)" "$TMP/run.log"

out=$TMP/plots
if $J plot "$run" --out "$out" >"$TMP/plot.out" 2>"$TMP/plot.err"; then
	ok "jaco2 plot RUN --out DIR: $(head -n 1 "$TMP/plot.out")"
else
	bad "jaco2 plot failed (status $?)" "$TMP/plot.err"
fi
# Each PNG: present, not blank; the limit colour where limits are drawn.
"$PY" - "$out" >"$TMP/png.txt" 2>&1 <<'EOF'
import os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.image as mpimg
import numpy as np
sys.path.insert(0, "host/telemetry")
sys.path.insert(0, "build/gen/lcmtypes/python")
import jaco2_plot
limit = np.array(matplotlib.colors.to_rgb(jaco2_plot.LIMIT_COLOR))
with_limits = {"positions", "velocities", "currents", "temperatures", "fingers"}
for name, _ in jaco2_plot.PLOTS:
    path = os.path.join(sys.argv[1], name + ".png")
    if not os.path.exists(path):
        print("FAIL %s.png: not written" % name)
        continue
    img = mpimg.imread(path)[:, :, :3]
    var = float(img.var())
    red = int((np.abs(img - limit).max(axis=2) < 1.5 / 255).sum())
    what = "%s.png %dx%d, pixel variance %.4f, %d pixels of the limit colour" % (
        name, img.shape[1], img.shape[0], var, red)
    if var < 0.002:
        print("FAIL %s: blank" % what)
    elif name in with_limits and red < 50:
        print("FAIL %s: no limit line" % what)
    else:
        print("ok   " + what)
EOF
while IFS= read -r line; do
	case "$line" in ok*) ok "${line#ok   }" ;; *) bad "${line#FAIL }" ;; esac
done <"$TMP/png.txt"
[ -s "$TMP/png.txt" ] || bad "the PNG check printed nothing"

# Joint 2 went to 160: its position curve is no flat line (the data reached the plot)
if [ -z "$moved" ]; then
	echo "note no moves to look for in the plotted data"
elif "$PY" - "$run" <<'EOF'
import sys
sys.path.insert(0, "host/telemetry"); sys.path.insert(0, "build/gen/lcmtypes/python")
import jaco2_plot
r = jaco2_plot.load_run(sys.argv[1])
q = jaco2_plot.finite(jaco2_plot.series(r, "joint_position_deg", 1))
f = jaco2_plot.finite(jaco2_plot.series(r, "finger_position_mm", 0))
sys.exit(0 if min(q) < 161 and max(q) > 179 and max(f) > 10 else 1)
EOF
then ok "the plotted data holds the moves (joint 2 from 180 to 160, finger 1 closed)"
else bad "the plotted data does not show the moves"; fi

# What a user gets wrong.
$J plot --help >"$TMP/h.out" 2>"$TMP/h.err"
rc=$?
[ $rc = 0 ] && grep -q 'usage: jaco2 plot' "$TMP/h.out" && grep -q -- '--out DIR' "$TMP/h.out" && [ ! -s "$TMP/h.err" ] &&
	ok "jaco2 plot --help: on stdout, status 0" || bad "jaco2 plot --help: status $rc, stdout/stderr wrong" "$TMP/h.err"
mkdir -p "$TMP/notarun"
expect_error() { # WHAT STATUS PATTERN ARGS...
	local what=$1 want=$2 pat=$3 rc
	shift 3
	$J plot "$@" >"$TMP/e.out" 2>"$TMP/e.err"
	rc=$?
	if [ $rc = "$want" ] && grep -q "$pat" "$TMP/e.err"; then
		ok "$what: status $rc, '$(head -n 1 "$TMP/e.err" | cut -c1-110)'"
	else
		bad "$what: status $rc (want $want), message: $(head -n 1 "$TMP/e.err")"
	fi
}
expect_error "a folder that is not a run" 1 "is not a make run folder: it has no telemetry.lcm" "$TMP/notarun"
expect_error "a missing folder" 1 "no such folder" "$TMP/nothere"
: >"$TMP/notarun/telemetry.lcm"
expect_error "a run with an empty LCM log" 2 "holds no jaco2.arm_status_t" "$TMP/notarun"
expect_error "no RUN" 1 "required: RUN"
[ ! -e "$TMP/notarun/plots" ] && ok "no plots folder made for a failed run" || bad "a failed run got a plots folder"

# docs/telemetry.md's block (<!-- run: suite plot -->) as written, on this run:
# build/runs/latest is this run's folder, /tmp this test's.
block=$(awk '/<!-- run: suite plot -->/ { on = 1; next } on && /^```sh/ { inb = 1; next }
             inb && /^```/ { exit } inb { print }' docs/telemetry.md)
if [ -z "$block" ]; then
	bad "docs/telemetry.md has no block marked <!-- run: suite plot -->"
elif [ -z "$moved" ]; then
	bad "docs/telemetry.md's plot commands: no run to plot"
else
	rm -rf "$run/plots"
	(printf '%s\n' "$block" | sed -e "s#/tmp/#$TMP/#g" -e "s#build/runs/latest#$run#g" | bash -e) >"$TMP/doc.log" 2>&1
	rc=$?
	n1=$(ls "$run"/plots/*.png 2>/dev/null | wc -l)
	n2=$(ls "$TMP"/plots/*.png 2>/dev/null | wc -l)
	[ $rc = 0 ] && [ "$n1" = 7 ] && [ "$n2" = 7 ] &&
		ok "docs/telemetry.md's plot commands as written: 7 PNGs in RUN/plots/, 7 in --out" ||
		bad "docs/telemetry.md's plot commands: status $rc, $n1 and $n2 PNGs (want 7 and 7)" "$TMP/doc.log"
fi

if [ "${1:-}" = "--doc" ] && [ $fail = 0 ] && [ -n "$moved" ]; then
	mkdir -p docs/img && $J plot "$run" --out "$TMP/doc" --dpi 64 >/dev/null &&
		cp "$TMP/doc/velocities.png" docs/img/plot_velocities.png &&
		echo "docs/img/plot_velocities.png written ($(du -k docs/img/plot_velocities.png | cut -f1) kB)"
fi
echo "$pass passed, $fail failed"
[ $fail = 0 ]
