"""What the telemetry suites share: an LCM recorder of the three channels
(the generated Python types), the command builder and predicates on the
status. Imported by test_telemetry_e2e.py, test_cli_daemon.py and the fault
campaign (tests/faults/campaign.py)."""
import collections
import os
import pathlib
import subprocess
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))

import lcm  # noqa: E402
from jaco2 import arm_status_t, command_t, event_t  # noqa: E402
from lcm_listen import subscribe, with_recv_buf  # noqa: E402



def project_lcm_url():
    """The project's LCM URL from its one source (telemetry.hpp, printed by
    `jaco2 monitor --default-lcm-url`), whatever $LCM_DEFAULT_URL says here:
    the suites run in a network namespace of their own (tests/tools/netns.sh),
    LCM on lo, ttl=0."""
    env = dict(os.environ)
    env.pop("LCM_DEFAULT_URL", None)
    url = subprocess.run([str(BIN / "jaco2"), "monitor", "--default-lcm-url"], env=env,
                         capture_output=True, text=True, check=True, timeout=30).stdout.strip()
    assert url.startswith("udpm://") and "ttl=0" in url, url
    return url


URL = project_lcm_url()


class Recorder:
    """Every message of the three channels, decoded, with its arrival time
    (queue and receive buffer of lcm_listen.py: a status the recorder lacks
    is one the daemon did not publish)."""

    def __init__(self, keep=5000):
        """keep: how many statuses are kept (the newest)."""
        self.lc = lcm.LCM(with_recv_buf(URL))
        self.status = collections.deque(maxlen=keep)
        self.events = []
        self.commands = []
        self.lock = threading.Lock()
        self.stop = False
        subscribe(self.lc, "JACO2_STATUS", self._on_status)
        subscribe(self.lc, "JACO2_EVENT", self._on_event)
        subscribe(self.lc, "JACO2_COMMAND.*", self._on_command)
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_status(self, _ch, data):
        s = arm_status_t.decode(data)
        with self.lock:
            self.status.append((time.monotonic(), s))

    def _on_event(self, _ch, data):
        e = event_t.decode(data)
        with self.lock:
            self.events.append((time.monotonic(), e))

    def _on_command(self, _ch, data):
        try:
            c = command_t.decode(data)
        except ValueError:  # a suite's deliberately malformed message
            return
        with self.lock:
            self.commands.append(c)

    def _run(self):
        while not self.stop:
            self.lc.handle_timeout(50)

    def latest(self):
        with self.lock:
            return self.status[-1][1] if self.status else None

    def statuses_since(self, t0):
        with self.lock:
            return [s for (t, s) in self.status if t >= t0]

    def statuses_between(self, t0, t1):
        with self.lock:
            return [s for (t, s) in self.status if t0 <= t < t1]

    def events_since(self, t0):
        with self.lock:
            return [e for (t, e) in self.events if t >= t0]

    def events_from_clock(self, t_s):
        """Events the master saw at or after t_s seconds of its clock
        (event_t.clock_us: the bus's time in lockstep), whenever they came."""
        with self.lock:
            return [e for (_, e) in self.events if e.clock_us >= t_s * 1e6]

    def events_between(self, t0, t1):
        with self.lock:
            return [e for (t, e) in self.events if t0 <= t < t1]

    def wait_for(self, pred, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            r = pred()
            if r:
                return r
            time.sleep(0.02)
        return pred()

    def command_channel(self):
        """The command channel of the daemon heard last (its run's own, named
        in a file of its pid: host/telemetry/command_channel.hpp)."""
        s = self.wait_for(self.latest, 30)
        assert s is not None, "no daemon heard: its command channel is unknown"
        return command_channel(s.host_pid)

    def publish(self, c, stamp=True):
        """Sends c to the daemon heard last, on its command channel; stamp:
        with that daemon's run id (as `jaco2 joint ...` sends), else with the
        run id c has."""
        channel = self.command_channel()
        if stamp:
            c.run_id = self.latest().run_id
        self.lc.publish(channel, c.encode())


def command_channel_file(pid):
    """Where the daemon of pid names its command channel (as
    host/telemetry/command_channel.cpp puts it)."""
    xdg = os.environ.get("XDG_RUNTIME_DIR", "")
    d = xdg + "/jaco2" if xdg.startswith("/") else "/tmp/jaco2-%d" % os.geteuid()
    return "%s/telemetry-%d.channel" % (d, pid)


def command_channel(pid):
    return pathlib.Path(command_channel_file(pid)).read_text().strip()


def tail_of(path, n=3000):
    """The last n characters of a log, or "" when it is not there."""
    try:
        return pathlib.Path(path).read_text()[-n:]
    except OSError:
        return ""


def drive_states(s):
    """Nodes 1..9's DRIVE_STATE_* (joints, then fingers)."""
    return list(s.joint_drive_state) + list(s.finger_drive_state)


def enabled(s, nodes):
    """Every one of nodes (1..9) operation enabled in status s."""
    states = drive_states(s)
    return all(states[n - 1] == arm_status_t.DRIVE_STATE_OPERATION_ENABLED for n in nodes)


def all_enabled(s):
    return s is not None and enabled(s, range(1, 10))


def command(seq, kind, joints=None, fingers=None, speed=1.0):
    c = command_t()
    c.utime = int(time.time() * 1e6)
    c.seq = seq
    c.kind = kind
    c.joint_target_deg = [0.0] * 6
    c.joint_mask = [False] * 6
    c.finger_target_mm = [0.0] * 3
    c.finger_mask = [False] * 3
    for j, v in (joints or {}).items():
        c.joint_target_deg[j - 1] = float(v)
        c.joint_mask[j - 1] = True
    for f, v in (fingers or {}).items():
        c.finger_target_mm[f - 1] = float(v)
        c.finger_mask[f - 1] = True
    c.speed_fraction = speed
    return c
