#!/usr/bin/env bash
# make bench: runs every tests/bench/bench_*.sh in order. Benchmarks print
# figures (as ratios against a peer or limit measured in the same run where
# they can); they never fail because a machine is slow.
set -u
cd "$(dirname "$0")/../.."
shopt -s nullglob
status=0
for b in tests/bench/bench_*.sh; do
  echo "== $(basename "$b" .sh)"
  bash "$b" || { echo "bench: $b exited with status $?"; status=1; }
done
exit $status
