#!/usr/bin/env bash
# Suite fuzz_replay of make test: every harness of tests/fuzz replayed, in
# the test build (gcc, ASan + UBSan), over its checked-in corpus
# (tests/fuzz/corpus/NAME) and every past finding (tests/fuzz/findings/NAME,
# each one a regression case of its own). A crash, a sanitizer report or a
# broken invariant fails the case and names the input. No fuzzing here:
# that is `make fuzz` (tests/fuzz/run.sh).
set -u
cd "$(dirname "$0")/../.."
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
pass=0 fail=0
ok()  { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; sed 's/^/     | /' "$2" | tail -n 20; }
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for src in tests/fuzz/fuzz_*.c tests/fuzz/fuzz_*.cpp; do
  [ -f "$src" ] || continue
  n=${src##*/fuzz_}; n=${n%.*}
  bin=build/tests/fuzz_${n}_replay
  [ -x "$bin" ] || { bad "$n: $bin not built (make all)" /dev/null; continue; }
  corpus=tests/fuzz/corpus/$n
  count=$(find "$corpus" -type f 2>/dev/null | wc -l)
  if [ "$count" -eq 0 ]; then
    bad "$n: no corpus in $corpus (seed it: tests/fuzz/README.md)" /dev/null
  elif "$bin" "$corpus" >"$log" 2>&1; then
    ok "$n: $(tail -1 "$log")"
  else
    bad "$n: the corpus fails at $(grep -a '^replay: ' "$log" | tail -1 | sed 's/^replay: //')" "$log"
  fi
  for f in tests/fuzz/findings/"$n"/*; do
    [ -f "$f" ] || continue
    if "$bin" "$f" >"$log" 2>&1; then ok "$n: past finding ${f##*/}"; else bad "$n: past finding $f" "$log"; fi
  done
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
