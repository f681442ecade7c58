"""The LCM side of the rate benches and the soak (tests/bench/bench_pdo_rate.sh,
tests/bench/soak.sh): listens to JACO2_STATUS and prints one JSON line.

    build/venv/bin/python tests/bench/lcm_statuses.py URL SECONDS
    build/venv/bin/python tests/bench/lcm_statuses.py URL --until FILE --daemon-log LOG

SECONDS: a window of the run (the soak): the SYNCs sent in it are the span of
the sync_count of the statuses received (the first to the last). --until:
the whole run, until FILE exists (the daemon has gone) and half a second
more (FILE.listening is made once it listens: the daemon starts then); the
SYNCs sent are then 1 .. N, N the daemon's count in LOG ("N SYNCs sent"). Either way: statuses received, SYNCs sent, how many of them had
their status, the missing ones (their sync_count, the first 20), late cycles
(two statuses more than 2 periods apart: a status goes out between its SYNC
and the next, as soon as the cycle's data is in or just before the next
SYNC, so on time two are at most 2 periods apart; docs/host.md, "Cycle
latency"), the worst gap, the bus load in the statuses (median after the
first quarter, max).

A status lost here rather than by the daemon is not hidden either, but made
unlikely: the subscriber listens as tests/telemetry/lcm_listen.py says (a
queue of 60 s at 1 kHz, a 4 MiB receive buffer).
"""
import json
import os
import pathlib
import re
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))
sys.path.insert(0, str(ROOT / "tests" / "telemetry"))

import lcm  # noqa: E402
from jaco2 import arm_status_t  # noqa: E402
from lcm_listen import subscribe, with_recv_buf  # noqa: E402

SHOW_MISSING = 20


class Tally:
    """What the statuses say: the sync_counts seen (a bytearray, an hour of
    1 kHz is 3.6 MB), late cycles, the loads."""

    def __init__(self):
        self.n = 0
        self.seen = bytearray()
        self.first = None
        self.last = None
        self.late = 0
        self.worst_gap_us = 0
        self.loads = []
        self.last_utime = None

    def on_status(self, _channel, data):
        s = arm_status_t.decode(data)
        self.n += 1
        k = s.sync_count
        if k >= len(self.seen):
            self.seen.extend(bytes(max(k + 1 - len(self.seen), len(self.seen))))
        self.seen[k] = 1
        self.first = k if self.first is None else min(self.first, k)
        self.last = k if self.last is None else max(self.last, k)
        if self.last_utime is not None:
            gap = s.utime - self.last_utime
            self.worst_gap_us = max(self.worst_gap_us, gap)
            if gap > 2 * s.cycle_period_us:
                self.late += 1
        self.last_utime = s.utime
        self.loads.append(s.bus_load_percent)

    def report(self, lo, hi):
        """The SYNCs lo .. hi: how many had their status, the missing ones."""
        have, missing = 0, []
        for k in range(lo, hi + 1):
            if k < len(self.seen) and self.seen[k]:
                have += 1
            elif len(missing) < SHOW_MISSING:
                missing.append(k)
        steady = sorted(self.loads[len(self.loads) // 4:])
        return {"received": self.n, "syncs": max(0, hi - lo + 1), "first_sync": lo, "last_sync": hi,
                "with_status": have, "missing": max(0, hi - lo + 1) - have, "missing_syncs": missing,
                "late": self.late, "worst_gap_ms": round(self.worst_gap_us / 1000.0, 2),
                "median_load_percent": round(steady[len(steady) // 2], 1) if steady else None,
                "max_load_percent": round(steady[-1], 1) if steady else None}


def main():
    args = sys.argv[1:]
    if len(args) == 2:
        url, seconds, until, daemon_log = args[0], float(args[1]), None, None
    elif len(args) == 5 and args[1] == "--until" and args[3] == "--daemon-log":
        url, seconds, until, daemon_log = args[0], None, args[2], args[4]
    else:
        sys.exit("usage: lcm_statuses.py URL SECONDS | URL --until FILE --daemon-log LOG")
    lc = lcm.LCM(with_recv_buf(url))
    t = Tally()
    subscribe(lc, "JACO2_STATUS", t.on_status)
    if until is not None:
        pathlib.Path(until + ".listening").touch()   # the daemon may start
    end = None if seconds is None else time.monotonic() + seconds
    while end is None or time.monotonic() < end:
        lc.handle_timeout(100)
        if end is None and os.path.exists(until):
            end = time.monotonic() + 0.5
    if daemon_log is None:
        lo, hi = (0, -1) if t.first is None else (t.first, t.last)
    else:
        with open(daemon_log, encoding="utf-8", errors="replace") as f:
            m = re.search(r"; (\d+) SYNCs sent", f.read())
        lo, hi = 1, int(m.group(1)) if m else -1
    print(json.dumps(t.report(lo, hi)))


if __name__ == "__main__":
    main()
