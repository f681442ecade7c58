#!/usr/bin/env bash
# Cost of one physics step of the whole simulated arm (sim/physics), in ns
# per step and as a fraction of the 1 ms it simulates; with valgrind, also
# the instructions per step (callgrind). Figures only, never pass/fail.
set -u
cd "$(dirname "$0")/../.."
bin=build/tests/bench_simphys
make --no-print-directory -s "$bin" >/dev/null || { echo "bench_simphys: build failed"; exit 1; }
"$bin" 200000
if command -v valgrind >/dev/null 2>&1; then
  out=$(mktemp -d)
  for n in 1000 2000; do
    valgrind --tool=callgrind --callgrind-out-file="$out/cg.$n" "$bin" "$n" world >/dev/null 2>"$out/log.$n"
  done
  i1=$(grep -m1 '^summary:' "$out/cg.1000" | awk '{print $2}')
  i2=$(grep -m1 '^summary:' "$out/cg.2000" | awk '{print $2}')
  if [ -n "$i1" ] && [ -n "$i2" ]; then
    # the difference of two runs removes start-up; two loops ran per step
    echo "simphys: callgrind: $(( (i2 - i1) / 1000 )) instructions per whole-arm step (9 plants + arm eval)"
  fi
  rm -rf "$out"
fi
