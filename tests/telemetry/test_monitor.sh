#!/usr/bin/env bash
# Suite "monitor_tui": tests/telemetry/test_monitor_tui.py (pytest): `jaco2
# monitor` on a pseudo-terminal of 80x24 read through pyte, beside a
# stand-in daemon, and its --replay of LCM logs; in a network namespace of
# its own (tests/tools/netns.sh), so that no other run's LCM mixes in.
# Arguments go to pytest (e.g. -k replay).
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
echo "@@ monitor_tui: jaco2 monitor on an 80x24 pseudo-terminal (pyte), a stand-in daemon, --replay"
netns_run env PYTHONDONTWRITEBYTECODE=1 build/venv/bin/python -m pytest -q -p no:cacheprovider \
	tests/telemetry/test_monitor_tui.py "$@"
