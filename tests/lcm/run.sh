#!/usr/bin/env bash
# Suite "lcm_smoke": LCM publish/receive kept on the machine. Runs the pytest
# suite in a network namespace of its own (lo up, the multicast route added),
# with ttl=0, so nothing leaves the machine and parallel runs cannot collide.
set -u
cd "$(dirname "$0")/../.."
exec unshare -n bash -c '
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || { echo "lcm_smoke: could not set up lo in a network namespace"; exit 1; }
  echo "@@ LCM $(build/venv/bin/python -c "import importlib.metadata as m; print(m.version(\"lcm\"))") on lo in a private network namespace, ttl=0"
  exec build/venv/bin/python -m pytest -q -p no:cacheprovider tests/lcm/test_lcm_smoke.py
'
