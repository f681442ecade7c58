#!/usr/bin/env bash
# Runs several test programs one after the other (in one vcan guest: one
# boot), each with its output as it comes, and closes with the sum of their
# closing lines "N passed, N failed"; a program that exits non-zero or prints
# no such line counts as a failure.
#
#   tests/vcan/run.sh tests/vcan/each.sh build/tests/test_vcan build/tests/vcan_canbus
set -u
pass=0 fail=0 rc=0
for prog in "$@"; do
	out=$(mktemp)
	"$prog" 2>&1 | tee "$out"
	st=${PIPESTATUS[0]}
	line=$(grep -aE '[0-9]+ passed, [0-9]+ failed' "$out" | tail -n 1)
	rm -f "$out"
	if [[ $line =~ ([0-9]+)\ passed,\ ([0-9]+)\ failed ]]; then
		pass=$((pass + BASH_REMATCH[1])) fail=$((fail + BASH_REMATCH[2]))
		if [ "$st" -ne 0 ] && [ "${BASH_REMATCH[2]}" -eq 0 ]; then
			echo "FAIL $prog exited $st with none failed"
			fail=$((fail + 1))
		fi
	else
		echo "FAIL $prog printed no closing line \"N passed, N failed\""
		fail=$((fail + 1))
	fi
	[ "$st" -eq 0 ] || rc=1
done
echo "$pass passed, $fail failed"
[ "$rc" -eq 0 ] && [ "$fail" -eq 0 ]
