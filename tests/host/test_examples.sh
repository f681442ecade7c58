#!/usr/bin/env bash
# Suite "host_examples": tests/host/test_examples.py (every jaco2 command of
# the help texts, README.md and docs/*.md run on the simulated arm) in a
# network namespace of its own: lo up with the multicast route, so that the
# LCM of its daemon stays inside (ttl=0).
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
netns_run python3 tests/host/test_examples.py
