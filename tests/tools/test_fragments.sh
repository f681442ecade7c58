#!/usr/bin/env bash
# The Makefile reads its fragments in the one order FRAGMENTS gives and stops
# on a fragment not in that list (docs/build.md). Checked on a copy of the
# tracked sources: the copy reads; with an unlisted fragment added, make stops
# before building anything, naming the fragment and the fix.
set -u
cd "$(dirname "$0")/../.."
tmp=$(mktemp -d /tmp/jaco2-fragments.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
git ls-files -z | xargs -0 cp --parents -t "$tmp" || { echo "FAIL copying the tracked sources"; exit 1; }
pass=0 fail=0
check() { # name, condition result
  if [ "$2" = 0 ]; then pass=$((pass + 1)); echo "ok   $1"; else fail=$((fail + 1)); echo "FAIL $1"; fi
}
out=$(make -C "$tmp" -n --no-print-directory lint 2>&1); rc=$?
check "a copy with every fragment listed reads (make -n lint: rc $rc)" "$rc"
[ $rc = 0 ] || printf '%s\n' "$out" | tail -5

printf '# an unlisted fragment\n' > "$tmp/host/unlisted_probe.mk"
out=$(make -C "$tmp" -n --no-print-directory lint 2>&1); rc=$?
[ $rc != 0 ]; check "an unlisted fragment stops make (rc $rc)" $?
printf '%s\n' "$out" | grep -q 'host/unlisted_probe.mk not in FRAGMENTS; add it there'
check "the message names the fragment and the fix" $?
[ -z "$(ls -A "$tmp/build" 2>/dev/null)" ]; check "nothing was built before the stop" $?
printf '%s\n' "$out" | sed -n '1,3p'
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
