#!/usr/bin/env bash
# Forward kinematics (and FK + Jacobian) of host/kin against orocos KDL built
# from the same DH chain, timed in the same run: prints ns/call and the ratio
# KDL/ours (> 1: ours is faster): the median of RUNS runs and their range,
# each run PASSES passes over 1024 poses per loop, the loops alternating pass
# by pass. A figure, never pass/fail.
#   tests/bench/bench_fk.sh [PASSES [RUNS]]   (defaults 100 and 9)
set -u
cd "$(dirname "$0")/../.."
make -s --no-print-directory build/bench/bench_fk || exit 1
build/bench/bench_fk "${1:-100}" "${2:-9}"
