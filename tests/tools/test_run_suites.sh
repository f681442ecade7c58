#!/usr/bin/env bash
# Suite "run_suites": tests/run_suites.sh's scheduling on suites of its own
# (SUITES_FILE): each sleeps a little and records when it ran; the records must
# show at most -j suites at a time, one @heavy at a time, the cores' shares kept
# (a heavy or @cpu suite a core, any other half of one), an @alone suite with
# nothing beside it, every suite run once and its counts added up; and the
# script's answers to a wrong -j, --cores, mark or file. Prints "N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
T=$(mktemp -d /tmp/run_suites.XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
check() { # NAME CONDITION...
	local name=$1
	shift
	if "$@"; then pass=$((pass + 1)); echo "ok   $name"; else fail=$((fail + 1)); echo "FAIL $name"; fi
}

# A suite: "start NAME MARK" and "end NAME MARK" lines with the time around a sleep.
cat >"$T/suite.sh" <<'EOF'
#!/usr/bin/env bash
echo "$EPOCHREALTIME start $1 $2" >>"$3"
sleep "$4"
echo "$EPOCHREALTIME end $1 $2" >>"$3"
echo "2 passed, 0 failed"
EOF
chmod +x "$T/suite.sh"
{
	for n in h1 h2 h3; do echo "$n  @heavy $T/suite.sh $n heavy $T/rec 0.6"; done
	for n in c1 c2 c3; do echo "$n  @cpu $T/suite.sh $n cpu $T/rec 0.5"; done
	for n in l1 l2 l3 l4 l5 l6; do echo "$n  $T/suite.sh $n light $T/rec 0.3"; done
	echo "a1  @alone $T/suite.sh a1 alone $T/rec 0.2"
} >"$T/suites.txt"

# The records of one run: the most at a time, of heavy suites, the cores'
# share in halves, whether an alone suite had company, and how many ran.
replay() { # RECORDS -> "most heavy halves alone_company runs"
	sort -n "$1" | awk '
		{ w = ($4 == "heavy" || $4 == "cpu") ? 2 : 1 }
		$2 == "start" { n++; h += ($4 == "heavy"); s += w; if ($4 == "alone") al = 1
			if (n > most) most = n; if (h > mh) mh = h; if (s > ms) ms = s
			if (al && n > 1) comp = 1; runs++ }
		$2 == "end" { n--; h -= ($4 == "heavy"); s -= w; if ($4 == "alone") al = 0 }
		END { printf "%d %d %d %d %d\n", most, mh, ms, comp, runs }'
}

rm -f "$T/rec"
out=$(SUITES_FILE="$T/suites.txt" TEST_LOGS="$T/logs" tests/run_suites.sh -j 3 --cores 2 2>&1)
rc=$?
read -r most heavy halves company runs < <(replay "$T/rec")
check "-j 3 --cores 2: every suite passed, the counts added (26 passed)" \
	test $rc -eq 0 -a "$(tail -n 1 <<<"$out")" = "26 passed, 0 failed"
check "-j 3 --cores 2: each of the 13 suites ran once (ran: $runs)" test "$runs" -eq 13
check "-j 3 --cores 2: at most 3 at a time (most: $most), and more than one at some time" \
	test "$most" -le 3 -a "$most" -ge 2
check "-j 3 --cores 2: one heavy suite at a time (most: $heavy)" test "$heavy" -eq 1
check "-j 3 --cores 2: within two cores, 4 halves (most: $halves)" test "$halves" -le 4
check "-j 3 --cores 2: the alone suite with nothing beside it" test "$company" -eq 0

# run by make test: its times recorded for make bench (tests/bench/bench_make_test.sh)
rm -f "$T/rec" "$T/logs/make_test.txt"
t0=$(awk -v t="$EPOCHREALTIME" 'BEGIN { printf "%.3f", t - 5 }')
MAKE_TEST_START=$t0 MAKE_TEST_BUILT=$(awk -v t="$EPOCHREALTIME" 'BEGIN { printf "%.3f", t - 2 }') \
	SUITES_FILE="$T/suites.txt" TEST_LOGS="$T/logs" tests/run_suites.sh -j 3 --cores 2 >/dev/null 2>&1
rec_ok() {
	awk '$1 == "build_s" { b = $2 } $1 == "suites_s" { s = $2 } $1 == "total_s" { t = $2 }
	     $1 == "passed" { p = $2 } $1 == "failed" { f = $2 }
	     END { exit !(b >= 2.9 && b < 3.1 && s > 2 && t >= b + s - 0.2 && t <= b + s + 0.2 && p == 26 && f == 0) }' "$T/logs/make_test.txt"
}
check "run by make test: its times in make_test.txt (build 3 s, the suites', their sum; 26 passed)" rec_ok
row=$(BENCH_ROWS= tests/bench/bench_make_test.sh "$T/logs/make_test.txt" | sed -n 's/^row: //p')
check "bench_make_test reads the record into a row of the table (goal 600 s, ratio > 1)" \
	test "$(cut -f2 <<<"$row")" = "<= 600 s" -a "$(awk -F'\t' '{ print ($5 > 1) }' <<<"$row")" = 1
SUITES_FILE="$T/suites.txt" TEST_LOGS="$T/logs2" tests/run_suites.sh -j 3 --cores 2 >/dev/null 2>&1
check "run by itself: no make_test.txt" test ! -e "$T/logs2/make_test.txt"

rm -f "$T/rec"
SUITES_FILE="$T/suites.txt" TEST_LOGS="$T/logs" tests/run_suites.sh -j 3 --cores 1 >/dev/null 2>&1
read -r most heavy halves company runs < <(replay "$T/rec")
check "-j 3 --cores 1: within one core, 2 halves (most: $halves), all 13 ran ($runs)" \
	test "$halves" -le 2 -a "$runs" -eq 13

rm -f "$T/rec"
SUITES_FILE="$T/suites.txt" TEST_LOGS="$T/logs" tests/run_suites.sh -j 4 --cores 4 --heavy 2 >/dev/null 2>&1
read -r most heavy halves company runs < <(replay "$T/rec")
check "-j 4 --cores 4 --heavy 2: two heavy suites side by side (most: $heavy), 4 at a time ($most)" \
	test "$heavy" -eq 2 -a "$most" -eq 4

# tests/vcan/each.sh (several programs in one vcan guest): their closing lines
# summed; a program that exits non-zero with none failed, or prints no closing
# line, is a failure
printf '#!/bin/sh\necho "3 passed, 0 failed"\n' >"$T/p_ok"
printf '#!/bin/sh\necho "3 passed, 0 failed"; exit 1\n' >"$T/p_exit"
printf '#!/bin/sh\necho nothing\n' >"$T/p_none"
chmod +x "$T/p_ok" "$T/p_exit" "$T/p_none"
out=$(tests/vcan/each.sh "$T/p_ok" "$T/p_ok"); rc=$?
check "each.sh: two programs' counts summed (6 passed, 0 failed), exit 0" \
	test $rc -eq 0 -a "$(tail -n 1 <<<"$out")" = "6 passed, 0 failed"
out=$(tests/vcan/each.sh "$T/p_ok" "$T/p_exit" "$T/p_none"); rc=$?
check "each.sh: a non-zero exit with none failed and a missing closing line count as failures" \
	test $rc -ne 0 -a "$(tail -n 1 <<<"$out")" = "6 passed, 2 failed"

# Wrong options and lists: a message that names the problem, exit 2.
refuses() { # WHAT PATTERN COMMAND...
	local what=$1 pat=$2 msg rc
	shift 2
	msg=$("$@" 2>&1 >/dev/null)
	rc=$?
	check "refuses $what: exit 2 and says so" test $rc -eq 2 -a -n "$(grep -e "$pat" <<<"$msg")"
}
refuses "-j 0" "how many suites may run at a time" tests/run_suites.sh -j 0
refuses "--cores x" "how many cores" tests/run_suites.sh -j 2 --cores x
printf 'x1  @quick %s/suite.sh x1 light %s/rec 0.1\n' "$T" "$T" >"$T/bad.txt"
refuses "an unknown mark" "unknown mark @quick" env SUITES_FILE="$T/bad.txt" TEST_LOGS="$T/logs" tests/run_suites.sh
refuses "a missing SUITES_FILE" "no such file" env SUITES_FILE="$T/none.txt" tests/run_suites.sh

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
