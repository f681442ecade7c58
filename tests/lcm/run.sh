#!/usr/bin/env bash
# Suite "lcm_smoke": LCM publish/receive kept on the machine. Runs the pytest
# suite in a network namespace of its own (lo up, the multicast route added),
# with ttl=0, so nothing leaves the machine and parallel runs cannot collide.
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
netns_run bash -c '
  echo "@@ LCM $(build/venv/bin/python -c "import importlib.metadata as m; print(m.version(\"lcm\"))") on lo in a private network namespace, ttl=0"
  exec build/venv/bin/python -m pytest -q -p no:cacheprovider tests/lcm/test_lcm_smoke.py
'
