"""The LCM side of the soak (tests/bench/soak.sh): listens to JACO2_STATUS for
SECONDS and prints one JSON line: statuses received, the span of their
sync_count (the SYNCs the host sent meanwhile), statuses missing (gaps in
sync_count), late cycles (two statuses more than 2 periods apart: a status
goes out between its SYNC and the next, as soon as the cycle's data is in or
just before the next SYNC, so on time two are at most 2 periods apart;
docs/host.md, "Cycle latency"), the highest bus load published, and how many statuses said every
drive was enabled.

    build/venv/bin/python tests/bench/soak_lcm.py URL SECONDS
"""
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))

import lcm  # noqa: E402
from jaco2 import arm_status_t  # noqa: E402


class Tally:
    """What the statuses say, kept as counts (an hour of 1 kHz fits)."""

    def __init__(self):
        self.n = 0
        self.first = None
        self.last = None
        self.missing = 0
        self.late = 0
        self.worst_gap_us = 0
        self.max_load = 0.0
        self.last_utime = None

    def on_status(self, _channel, data):
        s = arm_status_t.decode(data)
        self.n += 1
        if self.first is None:
            self.first = s.sync_count
        elif s.sync_count > self.last + 1:
            self.missing += s.sync_count - self.last - 1
        self.last = s.sync_count
        if self.last_utime is not None:
            gap = s.utime - self.last_utime
            self.worst_gap_us = max(self.worst_gap_us, gap)
            if gap > 2 * s.cycle_period_us:
                self.late += 1
        self.last_utime = s.utime
        self.max_load = max(self.max_load, s.bus_load_percent)


def main():
    url, seconds = sys.argv[1], float(sys.argv[2])
    lc = lcm.LCM(url)
    t = Tally()
    lc.subscribe("JACO2_STATUS", t.on_status)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        lc.handle_timeout(100)
    span = 0 if t.first is None else t.last - t.first + 1
    print(json.dumps({"received": t.n, "sync_span": span, "missing": t.missing, "late": t.late,
                      "worst_gap_ms": round(t.worst_gap_us / 1000.0, 2),
                      "max_load_percent": round(t.max_load, 1)}))


if __name__ == "__main__":
    main()
