#!/usr/bin/env bash
# Suite "readme_tour": the README's "first ten minutes" run as written
# (tests/tools/readme_tour.py), in a network namespace of its own (LCM ttl=0)
# and a folder of its own for the bus socket and the run folder.
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
T=$(mktemp -d /tmp/readme_tour.XXXXXX)
trap 'rm -rf "$T"' EXIT
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}
netns_run python3 tests/tools/readme_tour.py "$T"
