#!/usr/bin/env bash
# Suite "faults" (make test: --seeds 3 --bringup 5 --load 3), `make faults`
# (--seeds 20 --all --bringup 100 --table) and `make faults-load` (--seeds 0
# --load 100 --table):
#
#   1. the lockstep host: jaco2-sim -c lockstep -H 1 with `jaco2 telemetry
#      --clock lockstep` bringing the arm up, twice with seed 1 and once with
#      seed 2: the two seed-1 bus logs must be byte-identical up to the
#      shorter one's end, seed 2 must differ; the real-time factor is printed;
#   2. the fault campaign (tests/faults/campaign.py, scenarios.py): every
#      event at seeds 1..N, each run in a network namespace of its own;
#   3. --bringup N: N lockstep bring-ups at 5 % frame loss (seeds 1..N), timed;
#   4. --load N: N fault-free real-time runs beside busy loops (no node lost,
#      no hold; the SYNC gaps measured).
#
#   tests/faults/run.sh [--seeds N] [--bringup N] [--load N] [--burners B] [--jobs J]
#                       [--table FILE] [--only NAME]... [--all] [--no-lockstep-check]
#   --seeds 0: no event scenario; --all: also the scenarios marked suite=False;
#   --bringup and --load are 5 and 3 unless given, 0 when --only is
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
seeds=3 bringup="" load="" burners=() jobs=${FAULTS_JOBS:-2} table="" check=1
only=() all=()
while [ $# -gt 0 ]; do
	case "$1" in
	--seeds) seeds=$2; shift 2 ;;
	--bringup) bringup=$2; shift 2 ;;
	--load) load=$2; shift 2 ;;
	--burners) burners=(--burners "$2"); shift 2 ;;
	--jobs) jobs=$2; shift 2 ;;
	--table) table=$2; shift 2 ;;
	--only) only+=(--only "$2"); shift 2 ;;
	--no-lockstep-check) check=0; shift ;;
	--all) all=(--all); shift ;;
	*) echo "tests/faults/run.sh: unknown argument '$1' (--seeds N, --bringup N, --load N, --burners B, --jobs J, --table FILE, --only NAME, --all, --no-lockstep-check)"; exit 2 ;;
	esac
done
# the suite's bring-ups and load runs, unless --only picks scenarios
[ -n "$bringup" ] || { [ ${#only[@]} -gt 0 ] && bringup=0 || bringup=5; }
[ -n "$load" ] || { [ ${#only[@]} -gt 0 ] && load=0 || load=3; }
for b in build/bin/jaco2 build/bin/jaco2-sim build/bin/jaco2-bus build/venv/bin/python; do
	[ -x "$b" ] || { echo "faults: $b is missing (make all)"; exit 1; }
done
export ASAN_OPTIONS=detect_leaks=0
fail=0 npass=0 nfail=0
ok() { echo "ok: $*"; npass=$((npass + 1)); }
ko() { echo "FAIL: $*"; fail=1; nfail=$((nfail + 1)); }

# One lockstep bring-up: jaco2-sim until 5 s of bus time, the daemon joining.
ls_run() {  # DIR SEED [--one-process] -> DIR/bus.log, DIR/sim.log; prints the wall time
	netns_run bash -c '
	  d=$1 seed=$2 one=$3
	  build/bin/jaco2-sim -b sim:$d/bus -c lockstep -H 1 -u 5 -s $seed -L $d/bus.log \
	    -p 180,230,120,180,120,180 $one >$d/sim.log 2>&1 & sp=$!
	  for _ in $(seq 200); do [ -S $d/bus ] && break; sleep 0.05; done
	  t0=$(date +%s%N)
	  build/bin/jaco2 telemetry -b sim:$d/bus --clock lockstep -q >$d/daemon.log 2>&1 & dp=$!
	  wait $sp
	  t1=$(date +%s%N)
	  kill $dp 2>/dev/null; wait $dp 2>/dev/null
	  echo $(( (t1 - t0) / 1000000 ))
	' ls "$1" "$2" "${3:-}"
}

if [ "$check" = 1 ]; then
	T=$(mktemp -d /tmp/faults_ls.XXXXXX)
	mkdir -p "$T/a" "$T/b" "$T/c"
	# a and c: the nine nodes and the bus in one process; b: a process per node
	wa=$(ls_run "$T/a" 1 --one-process); wb=$(ls_run "$T/b" 1); ls_run "$T/c" 2 --one-process >/dev/null
	last_ts() { tail -1 "$1" | sed 's/^(\([0-9.]*\)).*/\1/'; }
	upto() { awk -v t="$2" '{ s = substr($1, 2, length($1) - 2) + 0; if (s < t) print }' "$1"; }
	te=$(printf '%s\n%s\n' "$(last_ts "$T/a/bus.log")" "$(last_ts "$T/b/bus.log")" | sort -g | head -1)
	for r in a b c; do upto "$T/$r/bus.log" "$te" >"$T/$r.cut"; done
	n=$(wc -l <"$T/a.cut")
	# the host's part: SYNC (080), and RPDO1 "enable operation" (controlword
	# 0x000F) to every node: the bring-up is in the compared logs
	nsync=$(grep -c ' 080#' "$T/a.cut")
	nen=$(grep -o ' 20[1-9]#0F00' "$T/a.cut" | sort -u | wc -l)
	if [ "$n" -gt 5000 ] && [ "$nsync" -gt 100 ] && [ "$nen" = 9 ] && cmp -s "$T/a.cut" "$T/b.cut"; then
		ok "lockstep host: two bring-ups with seed 1 (one process, a process per node) give byte-identical bus logs ($n frames, $nsync SYNC, 9 drives enabled, up to $te s)"
	else
		ko "lockstep host: two seed-1 runs differ or are short ($n frames, $nsync SYNC, $nen drives enabled, up to $te s): $(cmp "$T/a.cut" "$T/b.cut" 2>&1)"
	fi
	if ! cmp -s "$T/a.cut" "$T/c.cut"; then ok "lockstep host: seed 2 gives another log"
	else ko "lockstep host: seed 2 gave the same log as seed 1"; fi
	rtf=$(awk -v w="$wa" 'BEGIN { printf "%.2f", 5000 / w }')
	echo "@@ faults: lockstep host: 5.000 s of bus time in $wa ms (one process, ${rtf}x real time) / $wb ms (a process per node) of real time"
	rm -rf "$T"
fi

out=build/faults
mkdir -p "$out"
t0=$(date +%s)
build/venv/bin/python tests/faults/campaign.py --seeds "$seeds" --bringup "$bringup" \
	--load "$load" "${burners[@]}" --jobs "$jobs" --out "$out" \
	${table:+--table "$table"} "${only[@]}" "${all[@]}" | tee "$out/campaign.out"
[ "${PIPESTATUS[0]}" = 0 ] || fail=1
echo "@@ faults: campaign at $seeds seed(s), $bringup bring-up(s), $load run(s) under load, $jobs at a time: $(( $(date +%s) - t0 )) s of wall time"
# every run counts: held ones passed, the others failed ("N runs, M held, ...")
if read -r runs held < <(sed -n 's/^\([0-9]*\) runs, \([0-9]*\) held.*/\1 \2/p' "$out/campaign.out" | tail -1); then
	npass=$((npass + held)) nfail=$((nfail + runs - held))
else
	nfail=$((nfail + 1)); fail=1; echo "FAIL: the campaign printed no count of its runs"
fi
echo "$npass passed, $nfail failed"
exit $fail
