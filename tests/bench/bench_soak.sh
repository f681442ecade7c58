#!/usr/bin/env bash
# The soak's short run in make bench: tests/bench/soak.sh for 30 s (make soak
# runs it for an hour). Figures only, never pass/fail.
cd "$(dirname "$0")/../.."
exec tests/bench/soak.sh "${1:-30}"
