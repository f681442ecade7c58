#!/usr/bin/env bash
# Forward kinematics (and FK + Jacobian) of host/kin against orocos KDL built
# from the same DH chain, timed in the same run: prints ns/call and the ratio
# KDL/ours (> 1: ours is faster): the median of RUNS runs and their range,
# each run PASSES passes over 1024 poses per loop, the loops alternating pass
# by pass. A figure, never pass/fail.
#   tests/bench/bench_fk.sh [PASSES [RUNS]]   (defaults 100 and 9)
set -u
cd "$(dirname "$0")/../.."
. tests/bench/lib.sh # bench_row: make bench's table
make -s --no-print-directory build/bench/bench_fk || exit 1
out=$(build/bench/bench_fk "${1:-100}" "${2:-9}") || { printf '%s\n' "$out"; exit 1; }
printf '%s\n' "$out" | grep -v '^figures:'
read -r fk_x fk_ns kdl_fk_ns fkj_x fkj_ns kdl_fkj_ns < <(printf '%s\n' "$out" |
  awk '/^figures:/ { print $3, $5, $7, $9, $11, $13 }')
bench_row "FK, all 7 frames, against orocos KDL (x faster)" ">= 5x" "${fk_x}x (${fk_ns} ns)" \
  "KDL ${kdl_fk_ns} ns" "$(goal_ratio "$fk_x" 5 ge)"
bench_row "FK + tool Jacobian against orocos KDL (x faster)" ">= 10x" "${fkj_x}x (${fkj_ns} ns)" \
  "KDL ${kdl_fkj_ns} ns" "$(goal_ratio "$fkj_x" 10 ge)"
