#!/usr/bin/env bash
# Suite "monitor_tui": tests/telemetry/test_monitor_tui.py (pytest): `jaco2
# monitor` on a pseudo-terminal of 80x24 read through pyte, beside a
# stand-in daemon, and its --replay of LCM logs; in a network namespace of
# its own (lo up, the multicast route), so that no other run's LCM mixes in.
set -u
cd "$(dirname "$0")/../.."
exec unshare -n bash -c '
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || { echo "monitor_tui: could not set up lo in a network namespace"; exit 1; }
  echo "@@ monitor_tui: jaco2 monitor on an 80x24 pseudo-terminal (pyte), a stand-in daemon, --replay"
  exec env PYTHONDONTWRITEBYTECODE=1 build/venv/bin/python -m pytest -q -p no:cacheprovider tests/telemetry/test_monitor_tui.py "$@"
' monitor_tui "$@"
