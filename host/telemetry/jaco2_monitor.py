#!/usr/bin/env python3
"""jaco2 monitor: the live terminal view of the arm's LCM telemetry.

Subscribes to JACO2_STATUS (jaco2.arm_status_t) and JACO2_EVENT (jaco2.event_t),
or plays them from an LCM log (--replay FILE), and shows the six joints, the
three fingers, caps, drive and NMT states, active limits, faults, how old each
node's data is, the end-effector pose, the bus load and the recent events.

On a terminal it is a curses screen made for 80x24 (a larger one shows more
events and each joint's recent history) that takes keys: q quit, s stop,
r fault reset, up/down (j/k) select a joint or finger, left/right jog it by a
step, m move it to a typed value, ? help. The commands go to the running
daemon (`jaco2 telemetry --accept-commands`) on its own command channel, as
`jaco2 joint ...` sends them; the channel comes from `jaco2 monitor
--command-channel-of PID` (host/telemetry/cli_monitor.cpp), so that the rule
of its file lives in command_channel.cpp alone.

Without a terminal (a pipe, a log, a test) or with --plain it prints one
summary line per --period seconds and every event as it arrives, so the
output can be read back. Run as `jaco2 monitor` (build/bin/jaco2 sets the
paths) or with build/venv/bin/python and PYTHONPATH=build/gen/lcmtypes/python.

Ages (of the status, of each node's heartbeat) are measured on the clock of
what is shown: this machine's for live telemetry, the log's own time for a
replay, so that a replayed log is as fresh as it was when it was recorded.

Exit status: 0 (q, Ctrl-C, --duration reached, --once printed, a replay played
out in plain mode), 1 bad arguments or an unreadable --replay file, 2 no status
arrived within --timeout (with --once or --timeout) or in the whole log.
"""
import argparse
import collections
import math
import os
import select
import signal
import subprocess
import sys
import textwrap
import time

try:
    import lcm
    from jaco2 import arm_status_t, command_t, event_t
except ImportError as e:  # pragma: no cover - depends on the environment
    sys.stderr.write("jaco2 monitor: %s (run through build/bin/jaco2 monitor, after make all)\n" % e)
    sys.exit(2)

CH_STATUS, CH_EVENT = "JACO2_STATUS", "JACO2_EVENT"

DRIVE = {-1: "unknown", 0: "not ready", 1: "sw-on dis", 2: "ready", 3: "switched on",
         4: "enabled", 5: "quick stop", 6: "fault react", 7: "FAULT"}
NMT = {-1: "lost", 0: "boot-up", 4: "stopped", 5: "oper", 127: "pre-op"}
# the CAN controller's state (node_can_state); error active shows as nothing
CAN = {arm_status_t.CAN_STATE_ERROR_PASSIVE: "pasv", arm_status_t.CAN_STATE_BUS_OFF: "boff"}
# KIND_EMCY = 1 -> "EMCY": from the generated type, so that a new kind shows by name
EVENT_KIND = {getattr(event_t, n): n[len("KIND_"):] for n in dir(event_t) if n.startswith("KIND_")}
S = arm_status_t
LIMITS = [(S.LIMIT_POSITION_MIN, "min"), (S.LIMIT_POSITION_MAX, "max"), (S.LIMIT_SPEED, "speed"),
          (S.LIMIT_CURRENT, "current"), (S.LIMIT_THERMAL, "thermal")]
# the screen's short names of the same bits
LIMITS_SHORT = {"min": "min", "max": "max", "speed": "spd", "current": "cur", "thermal": "thm"}
FAULTED = (S.DRIVE_STATE_FAULT, S.DRIVE_STATE_FAULT_REACTION_ACTIVE)
JOINTS, FINGERS = 6, 3


def limits_text(bits, short=False):
    names = [LIMITS_SHORT[n] if short else n for b, n in LIMITS if bits & b]
    return (" " if short else ",").join(names) if names else "-"


def run_text(run_id):
    """A run id as every tool prints it: 16 hex digits."""
    return "%016x" % (run_id & 0xFFFFFFFFFFFFFFFF)


def publishers_text(pubs):
    """(run id, pid) pairs as "run 0123456789abcdef pid 42, ..."."""
    return ", ".join("run %s pid %d" % (run_text(r), p) for r, p in pubs)


def fault_text(code):
    return "0x%04X" % (code & 0xFFFF) if code else "-"


def quat_to_rpy_deg(q):
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2 * (w * y - z * x)))
    pitch = math.asin(s)
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [math.degrees(a) for a in (roll, pitch, yaw)]


def event_line(e):
    t = time.strftime("%H:%M:%S", time.localtime(e.utime / 1e6)) + ".%03d" % ((e.utime // 1000) % 1000)
    code = " 0x%04X" % (e.emcy_error_code & 0xFFFF) if e.kind == event_t.KIND_EMCY else ""
    return "%s %-11s node %d%s: %s" % (t, EVENT_KIND.get(e.kind, "kind %d" % e.kind), e.node_id,
                                       code, e.text)


def summary_line(s, rate_hz, age_s, stale_s, publishers=()):
    j = " ".join("%.2f" % v for v in s.joint_position_deg)
    f = " ".join("%.2f" % v for v in s.finger_position_mm)
    temps = list(s.joint_temperature_degC) + list(s.finger_temperature_degC)
    drives = list(s.joint_drive_state) + list(s.finger_drive_state)
    enabled = sum(1 for d in drives if d == S.DRIVE_STATE_OPERATION_ENABLED)
    faults = [("J%d" % (i + 1), c) for i, c in enumerate(s.joint_fault_code) if c] + \
             [("F%d" % (i + 1), c) for i, c in enumerate(s.finger_fault_code) if c]
    lims = [("J%d" % (i + 1), b) for i, b in enumerate(s.joint_active_limits) if b] + \
           [("F%d" % (i + 1), b) for i, b in enumerate(s.finger_active_limits) if b]
    lost = [str(i + 1) for i, n in enumerate(s.node_nmt_state) if n == S.NMT_LOST]
    can = ["%d:%s" % (i + 1, CAN[c]) for i, c in enumerate(s.node_can_state) if c in CAN]
    p = s.ee_position_m
    stale = " STALE(last status %.1f s ago)" % age_s if age_s > stale_s else ""
    if len(publishers) > 1:
        stale += " PUBLISHERS(%s)" % ",".join("%s/%d" % (run_text(r), p) for r, p in publishers)
    return ("status sync=%d rate=%.0fHz joints_deg=[%s] fingers_mm=[%s] temp_max_C=%.1f "
            "current_cap_min_A=%.2f enabled=%d/9 limits=%s faults=%s lost=%s can=%s "
            "ee_m=[%.4f %.4f %.4f] bus_load=%.1f%% run=%s%s" % (
                s.sync_count, rate_hz, j, f, max(temps),
                min(list(s.joint_current_cap_A) + list(s.finger_current_cap_A)), enabled,
                ",".join("%s:%s" % (n, limits_text(b)) for n, b in lims) or "-",
                ",".join("%s:%s" % (n, fault_text(c)) for n, c in faults) or "-",
                ",".join(lost) or "-", ",".join(can) or "-", p[0], p[1], p[2], s.bus_load_percent,
                run_text(s.run_id), stale))


# ---- where the messages come from ---------------------------------------------------

class LiveSource:
    """LCM on a URL; the clock is this machine's monotonic one."""
    replay = False
    ended = False

    def __init__(self, url, on_message):
        # no URL: LCM's own ($LCM_DEFAULT_URL, else its default, which stays on
        # this machine); `jaco2 monitor` always passes the one it uses
        self.lc = lcm.LCM(url) if url else lcm.LCM()
        self.url = url or "LCM's default URL"
        for ch in (CH_STATUS, CH_EVENT):
            self.lc.subscribe(ch, lambda c, d: on_message(c, d, self.now()))

    def now(self):
        return time.monotonic()

    def fileno(self):
        return self.lc.fileno()

    def wall_until_due(self):
        return None

    def pump(self, readable, _before=None):
        """Handles every message waiting (none blocks)."""
        while readable:
            self.lc.handle()
            readable = bool(select.select([self.lc.fileno()], [], [], 0)[0])

    def describe(self):
        return self.url


class ReplaySource:
    """An LCM log (lcm-logger, lcm.EventLog) played at its recorded pace times
    speed; the clock is the log's own time (its event timestamps, seconds)."""
    replay = True

    def __init__(self, path, speed, on_message):
        self.log = lcm.EventLog(path, "r")
        self.path, self.speed, self.on_message = path, speed, on_message
        self.next = self._read()
        self.ended = self.next is None
        self.t0 = self.next.timestamp / 1e6 if self.next else 0.0
        self.last = self.t0
        self.start = time.monotonic()

    def _read(self):
        try:
            return self.log.read_next_event()
        except (IOError, OSError, ValueError):
            return None

    def now(self):
        if self.ended:
            return self.last
        return self.t0 + (time.monotonic() - self.start) * self.speed

    def fileno(self):
        return None

    def wall_until_due(self):
        if self.next is None:
            return None
        return max(0.0, (self.next.timestamp / 1e6 - self.now()) / self.speed)

    def pump(self, _readable, before=None):
        """Takes every message due; before(t) is called with each one's log
        time t before it is taken."""
        now = self.now()
        while self.next is not None and self.next.timestamp / 1e6 <= now:
            ev, self.next = self.next, self._read()
            self.last = ev.timestamp / 1e6
            if before is not None:
                before(self.last)
            if ev.channel in (CH_STATUS, CH_EVENT):
                self.on_message(ev.channel, ev.data, self.last)
        if self.next is None:
            self.ended = True

    def describe(self):
        return "replay %s x%g%s" % (os.path.basename(self.path), self.speed,
                                    " (ended)" if self.ended else "")


# ---- what has arrived ------------------------------------------------------------------

class State:
    """The latest status, when it came (on the source's clock), the rate, the
    events, the publishers heard (by run id), and each axis's recent positions."""

    def __init__(self, history=200):
        self.status = None
        self.recv = 0.0
        self.count = 0
        self.times = collections.deque(maxlen=200)
        self.events = collections.deque(maxlen=100)
        self.new_events = []
        self.event_count = 0
        self.runs = {}   # run id -> (when last heard, its pid)
        self.history = [collections.deque(maxlen=history) for _ in range(JOINTS + FINGERS)]

    def on_message(self, channel, data, t):
        try:
            if channel == CH_STATUS:
                s = arm_status_t.decode(data)
            else:
                e = event_t.decode(data)
        except ValueError:
            return  # not the type: what lcm-spy would show as undecodable
        if channel == CH_STATUS:
            self.status, self.recv = s, t
            self.count += 1
            self.times.append(t)
            self.runs[s.run_id] = (t, s.host_pid)
        else:
            self.events.append(e)
            self.new_events.append(e)
            self.event_count += 1

    def rate(self):
        t = self.times
        return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0

    def age(self, now):
        return now - self.recv

    def node_age(self, i, now):
        """Seconds since node i+1's last heartbeat, as of now; None if never heard."""
        hb = self.status.node_heartbeat_age_ms[i]
        return None if hb < 0 else hb / 1000.0 + self.age(now)

    def pdo_age(self, i, now):
        """Seconds since node i+1's last TPDO, as of now; None if none yet."""
        us = self.status.node_pdo_age_us[i]
        return None if us < 0 else us / 1e6 + self.age(now)

    def publishers(self, now, window=2.0):
        """(run id, pid) of every run that published a status within the last
        window seconds: more than one is two daemons on one LCM URL."""
        return sorted((r, p) for r, (t, p) in self.runs.items() if now - t <= window)

    def sample_history(self):
        s = self.status
        if s is None:
            return
        for i in range(JOINTS):
            self.history[i].append(s.joint_position_deg[i])
        for i in range(FINGERS):
            self.history[JOINTS + i].append(s.finger_position_mm[i])


# ---- commands to the daemon --------------------------------------------------------------

def jaco2_program():
    """The jaco2 program that started this view ($JACO2_BIN), else the build's."""
    exe = os.environ.get("JACO2_BIN")
    if exe:
        return exe
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return os.path.join(root, "build", "bin", "jaco2")


class Commander:
    """Sends jaco2.command_t to the daemon whose status is shown, on its own
    command channel; says what it did (or why it did not) in one line, and
    follows the daemon's answers (events carrying the command's seq)."""

    def __init__(self, source, stale_s, speed_fraction):
        self.source, self.stale_s, self.speed = source, stale_s, speed_fraction
        self.channels = {}   # daemon pid -> its channel
        self.pending = {}    # seq -> (label, axis or None, target or None)
        self.sent_to = {}    # seq -> the run id it was sent to (its answers carry it)
        self.last_seq = 0
        self.last_answered = False

    def refuse_reason(self, state):
        if self.source.replay:
            return "replay: no daemon to command; nothing sent"
        s = state.status
        if s is None:
            return "no daemon heard on %s; nothing sent" % self.source.describe()
        age = state.age(self.source.now())
        if age > self.stale_s:
            return "the daemon is silent (last status %.1f s ago); nothing sent" % age
        if not s.host_accepts_commands:
            return ("daemon pid %d takes no commands (start it with --accept-commands); "
                    "nothing sent" % s.host_pid)
        return None

    def channel(self, pid):
        if pid in self.channels:
            return self.channels[pid], None
        exe = jaco2_program()
        try:
            r = subprocess.run([exe, "monitor", "--command-channel-of", str(pid)],
                               capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError) as e:
            return None, "cannot run %s to find the command channel: %s" % (exe, e)
        if r.returncode != 0:
            why = (r.stderr.strip().splitlines() or ["exit %d" % r.returncode])[-1]
            return None, why.replace("jaco2 monitor: ", "command channel: ")
        self.channels[pid] = r.stdout.strip()
        return self.channels[pid], None

    def send(self, state, kind, label, axis=None, target=None):
        """Returns (text, ok): what the status line says."""
        why = self.refuse_reason(state)
        if why:
            return why, False
        pid = state.status.host_pid
        ch, why = self.channel(pid)
        if ch is None:
            return why + "; nothing sent", False
        c = command_t()
        c.utime = int(time.time() * 1e6)
        c.seq = self.last_seq = max(c.utime, self.last_seq + 1)
        c.kind = kind
        c.run_id = state.status.run_id   # the run shown: the daemon refuses any other
        c.speed_fraction = self.speed
        if axis is not None and axis < JOINTS:
            c.joint_target_deg[axis], c.joint_mask[axis] = target, True
        elif axis is not None:
            c.finger_target_mm[axis - JOINTS], c.finger_mask[axis - JOINTS] = target, True
        self.source.lc.publish(ch, c.encode())
        self.pending[c.seq] = (label, axis, target)
        self.sent_to[c.seq] = c.run_id
        self.last_answered = False
        return "%s: sent to daemon pid %d (command %d)" % (label, pid, c.seq), True

    def answer(self, e):
        """The status line for an event that answers one of ours, else None:
        the newest command's answers, an older one's only while the newest
        has none yet (a stop's "done" stays, not the move it ended)."""
        if e.command_seq not in self.pending or e.run_id != self.sent_to.get(e.command_seq):
            return None
        label = self.pending[e.command_seq][0]
        if e.kind in (event_t.KIND_DONE, event_t.KIND_FAILED, event_t.KIND_REFUSED):
            del self.pending[e.command_seq]
        if e.command_seq == self.last_seq:
            self.last_answered = True
        elif self.last_answered:
            return None
        return "%s: %s" % (label, e.text)

    def jog_base(self, axis, position):
        """Where a jog of axis starts: the target of a move of it still under
        way (so that repeated presses add up), else where it is."""
        for _label, a, target in reversed(list(self.pending.values())):
            if a == axis:
                return target
        return position


def axis_name(i):
    return "J%d" % (i + 1) if i < JOINTS else "F%d" % (i - JOINTS + 1)


def axis_position(s, i):
    return s.joint_position_deg[i] if i < JOINTS else s.finger_position_mm[i - JOINTS]


def axis_unit(i):
    return "deg" if i < JOINTS else "mm"


# ---- the screen ----------------------------------------------------------------------------

NMT_SHORT = {-1: "lost", 0: "boot", 4: "stop", 5: "oper", 127: "pre"}
DRIVE_SHORT = {**DRIVE, 3: "switch on", 6: "fault rct"}  # 10 characters at most
# (joint title, finger title, width): numbers right-aligned, words left; 80 columns in all
COLUMNS = [("", "", 3), ("pos deg", "pos mm", 8), ("deg/s", "mm/s", 6), ("cur A", "cur A", 6),
           ("cap", "cap", 5), ("T C", "T C", 5), ("vcap", "vcap", 5), ("drive", "drive", 11),
           ("nmt", "nmt", 5), ("hb", "hb", 5), ("pdo", "pdo", 5), ("limit/fault", "limit/fault", 16)]
TABLE_WIDTH = sum(c[2] for c in COLUMNS)
WORD_COLUMNS = {7, 8, 11}
MIN_W, MIN_H = 80, 24
EVENT_ATTR = {event_t.KIND_EMCY: "fault", event_t.KIND_FAULT: "fault", event_t.KIND_NODE_LOST: "fault",
              event_t.KIND_FAILED: "fault", event_t.KIND_REFUSED: "fault",
              event_t.KIND_QUICK_STOP: "limit", event_t.KIND_NODE_BACK: "ok",
              event_t.KIND_FAULT_RESET: "ok", event_t.KIND_DONE: "ok"}
HELP = [
    "keys (commands go to the daemon, as jaco2 joint/recover send them)",
    "  q             quit",
    "  s             stop: quick stop of every drive (command_t KIND_STOP)",
    "  r             fault reset: clear faults, re-enable (as jaco2 recover)",
    "  up/down, k/j  select a joint (J1-J6) or a finger (F1-F3)",
    "  left/right    jog the selected one by -/+ a step (--step, --finger-step)",
    "  m             move it to a typed angle (deg) or opening (mm)",
    "  ?             this help; any key closes it",
    "colours: red a fault or a lost node; yellow a limit in force (position",
    "  min/max, speed cap, current cap, thermal derating) or a quick stop;",
    "  magenta data older than --stale; green an enabled drive",
    "hb / pdo: seconds since the node's last heartbeat / PDO (the log's clock",
    "  in a replay); pasv / boff in limit/fault: its CAN controller is error",
    "  passive / bus-off (its EMCY 0x8120 / 0x8140 as the host saw them);",
    "  bus-offs: the nodes that reported some (EMCY 0x8140), how many",
]


def cell(i, text):
    """Column i's text in its width: a word cut with "+" when longer, a number
    too wide for it shown as #### (never a wrong one)."""
    w = COLUMNS[i][2]
    if i == 0:
        return text.ljust(w)[:w]
    if len(text) > w - 1:
        text = text[:w - 2] + "+" if i in WORD_COLUMNS else "#" * (w - 1)
    return (" " + text.ljust(w - 1)) if i in WORD_COLUMNS else text.rjust(w)


def temp_text(t):
    """A temperature in 4 characters: 0.1 degC resolution between -10 and 100."""
    return "%.1f" % t if -10 < t < 100 else "%.0f" % t


def age_text(age):
    return "-" if age is None else ("%.2f" % age if age < 10 else "%.0f" % min(age, 99999))


def axis_cells(s, i, age, pdo_age, stale_s, selected):
    """One table row: (text, attribute name) per column."""
    j = i < JOINTS
    k = i if j else i - JOINTS
    pick = (lambda a, b: a[k] if j else b[k])
    bits = pick(s.joint_active_limits, s.finger_active_limits)
    drive = pick(s.joint_drive_state, s.finger_drive_state)
    code = pick(s.joint_fault_code, s.finger_fault_code)
    nmt = s.node_nmt_state[i]
    faulted = drive in FAULTED or code != 0
    lim = (lambda mask: "limit" if bits & mask else None)
    thermal = S.LIMIT_THERMAL
    drive_attr = ("fault" if faulted else "limit" if drive == S.DRIVE_STATE_QUICK_STOP_ACTIVE
                  else "ok" if drive == S.DRIVE_STATE_OPERATION_ENABLED else None)
    can = CAN.get(s.node_can_state[i], "")
    tail = " ".join(x for x in (fault_text(code) if code else "",
                                limits_text(bits, short=True) if bits else "", can) if x) or "-"
    stale = (lambda a: "stale" if a is not None and a > stale_s else None)
    vals = [
        ((">" if selected else " ") + axis_name(i), "fault" if faulted else ("sel" if selected else None)),
        ("%.2f" % axis_position(s, i), lim(S.LIMIT_POSITION_MIN | S.LIMIT_POSITION_MAX)),
        ("%.1f" % pick(s.joint_velocity_deg_s, s.finger_velocity_mm_s), lim(S.LIMIT_SPEED)),
        ("%.2f" % pick(s.joint_current_A, s.finger_current_A), lim(S.LIMIT_CURRENT)),
        ("%.2f" % pick(s.joint_current_cap_A, s.finger_current_cap_A), lim(S.LIMIT_CURRENT | thermal)),
        (temp_text(pick(s.joint_temperature_degC, s.finger_temperature_degC)), lim(thermal)),
        ("%.1f" % pick(s.joint_speed_cap_deg_s, s.finger_speed_cap_mm_s), lim(S.LIMIT_SPEED | thermal)),
        (DRIVE_SHORT.get(drive, "?"), drive_attr),
        (NMT_SHORT.get(nmt, "?"), "fault" if nmt == S.NMT_LOST else None),
        (age_text(age), stale(age)),
        (age_text(pdo_age), stale(pdo_age)),
        (tail, "fault" if code or s.node_can_state[i] == S.CAN_STATE_BUS_OFF
         else ("limit" if bits or can else None)),
    ]
    return [(cell(c, t), a) for c, (t, a) in enumerate(vals)]


def sparkline(values, width, blocks):
    v = list(values)[-width:]
    if not v:
        return ""
    lo, hi = min(v), max(v)
    n = len(blocks) - 1
    if hi - lo < 1e-6:
        return blocks[n // 2] * len(v)
    return "".join(blocks[int(round((x - lo) / (hi - lo) * n))] for x in v)


def detail_line(s, i):
    if i < JOINTS:
        acc = math.sqrt(sum(a * a for a in s.joint_accel_m_s2[i]))
        exp = math.sqrt(sum(a * a for a in s.joint_accel_expected_m_s2[i]))
        return ("%s  torque %.2f Nm (gravity %.2f)  sw 0x%04X  accel %.2f m/s2 (rest %.2f)"
                % (axis_name(i), s.joint_torque_Nm[i], s.joint_gravity_torque_Nm[i],
                   s.joint_statusword[i] & 0xFFFF, acc, exp))
    k = i - JOINTS
    return ("%s  statusword 0x%04X  current %.2f of %.2f A  speed cap %.1f mm/s  limits %s"
            % (axis_name(i), s.finger_statusword[k] & 0xFFFF, s.finger_current_A[k],
               s.finger_current_cap_A[k], s.finger_speed_cap_mm_s[k],
               limits_text(s.finger_active_limits[k])))


def bus_offs_text(s):
    """The nodes that have reported bus-offs, with how many: "F1:2,J3:1"
    (their state now is in the table: pasv / boff)."""
    return ",".join("%s:%d" % (axis_name(i), n) for i, n in enumerate(s.node_bus_off_count) if n)


def pose_line(s):
    p = s.ee_position_m
    r = quat_to_rpy_deg(s.ee_quaternion_xyzw)
    return ("hand  x %.4f  y %.4f  z %.4f m   roll %.1f  pitch %.1f  yaw %.1f deg"
            % (p[0], p[1], p[2], r[0], r[1], r[2]))


class Ui:
    """The curses screen and its keys."""

    def __init__(self, scr, curses_mod, args, source, state, commander):
        self.c, self.scr, self.args = curses_mod, scr, args
        self.source, self.state, self.cmd = source, state, commander
        self.sel = 0
        self.help = False
        self.prompt = None          # the typed text while m asks for a value
        self.message, self.message_attr = "", None
        self.quit = False
        utf8 = (sys.stdout.encoding or "").lower().replace("-", "") == "utf8"
        self.blocks = "\u2581\u2582\u2583\u2584\u2585\u2586\u2587\u2588" if utf8 else " .:-=+*#"
        self.attrs = self._attrs()
        scr.nodelay(True)
        scr.keypad(True)
        self._cursor(0)

    def _attrs(self):
        c = self.c
        a = {None: c.A_NORMAL, "sel": c.A_REVERSE, "dim": c.A_DIM, "head": c.A_BOLD}
        mono = {"fault": c.A_BOLD | c.A_REVERSE, "limit": c.A_BOLD, "stale": c.A_UNDERLINE,
                "ok": c.A_NORMAL}
        if not c.has_colors():
            a.update(mono)
            return a
        c.start_color()
        try:
            c.use_default_colors()
            bg = -1
        except c.error:
            bg = c.COLOR_BLACK
        for n, (name, fg, extra) in enumerate([("fault", c.COLOR_RED, c.A_BOLD),
                                               ("limit", c.COLOR_YELLOW, c.A_BOLD),
                                               ("stale", c.COLOR_MAGENTA, c.A_BOLD),
                                               ("ok", c.COLOR_GREEN, 0)], start=1):
            c.init_pair(n, fg, bg)
            a[name] = c.color_pair(n) | extra
        return a

    def _cursor(self, on):
        try:
            self.c.curs_set(on)
        except self.c.error:
            pass

    def put(self, y, x, text, attr=None):
        h, w = self.scr.getmaxyx()
        if y >= h or x >= w:
            return x
        text = text[:max(0, w - x - (1 if y == h - 1 else 0))]  # the last cell of the screen: never
        try:
            self.scr.addstr(y, x, text, self.attrs.get(attr, self.c.A_NORMAL))
        except self.c.error:
            pass
        return x + len(text)

    def put_segments(self, y, segments):
        x = 0
        for text, attr in segments:
            x = self.put(y, x, text, attr)
        return x

    def say(self, text, attr=None):
        self.message, self.message_attr = text, attr

    # -- drawing

    def draw(self):
        self.scr.erase()
        h, w = self.scr.getmaxyx()
        now = self.source.now()
        s = self.state.status
        if s is None:
            self.put(0, 0, "JACO2 monitor: waiting for JACO2_STATUS (%s) ..." % self.source.describe(),
                     "head")
        else:
            self.draw_status(s, now, h, w)
        self.draw_bottom(h, w)
        if self.help:
            for n, line in enumerate(HELP):
                self.put(2 + n, 0, " " + line.ljust(min(w, MIN_W) - 2)[:min(w, MIN_W) - 2] + " ", "sel")
        if self.prompt is not None:
            self._cursor(1)
            self.scr.move(max(0, h - 2), min(w - 1, len(self.prompt_text())))
        else:
            self._cursor(0)
        self.scr.noutrefresh()
        self.c.doupdate()

    def header_segments(self, s, now):
        """Live: JACO2, the status, the daemon, the URL. A replay: REPLAY, its
        speed and log time first (what matters there), the file's name last."""
        src = self.source
        age = self.state.age(now)
        segs = [("REPLAY x%g%s %s " % (src.speed, " (ended)" if src.ended else "",
                                       time.strftime("%H:%M:%S", time.localtime(now))), "head")
                if src.replay else ("JACO2 ", None)]
        segs.append((" sync %d  %.0f Hz  status %.2f s " % (s.sync_count, self.state.rate(), age), None))
        if age > self.args.stale:
            segs.append(("STALE ", "stale"))
        # live, the run (its first 8 digits); a replay names its file instead
        segs.append((" pid %d " % s.host_pid if src.replay else
                     " pid %d run %s " % (s.host_pid, run_text(s.run_id)[:8]), None))
        if src.replay:
            segs.append((" " + os.path.basename(src.path), None))
        else:
            segs.append(("cmds on" if s.host_accepts_commands else "cmds off",
                         "ok" if s.host_accepts_commands else None))
            segs.append(("  " + src.url, None))
        return segs

    def draw_status(self, s, now, h, w):
        self.put_segments(0, self.header_segments(s, now))
        spark = w - TABLE_WIDTH - 1 if w >= TABLE_WIDTH + 11 else 0
        for row, title_col in ((1, 0), (2 + JOINTS, 1)):
            text = "".join(cell(n, col[title_col]) for n, col in enumerate(COLUMNS))
            self.put(row, 0, text + (" history" if spark else ""), "head")
        for i in range(JOINTS + FINGERS):
            y = 2 + i + (1 if i >= JOINTS else 0)
            x = self.put_segments(y, axis_cells(s, i, self.state.node_age(i, now),
                                                self.state.pdo_age(i, now), self.args.stale,
                                                i == self.sel))
            if spark:
                self.put(y, x + 1, sparkline(self.state.history[i], spark, self.blocks), "dim")
        self.put(12, 0, detail_line(s, self.sel))
        self.put(13, 0, pose_line(s))
        lost = [axis_name(i) for i in range(JOINTS + FINGERS) if s.node_nmt_state[i] == S.NMT_LOST]
        stale = [axis_name(i) for i in range(JOINTS + FINGERS)
                 if max(self.state.node_age(i, now) or 0, self.state.pdo_age(i, now) or 0)
                 > self.args.stale]
        x = self.put(14, 0, "bus  load %.1f %%  rx %d  tx %d  errors %d   " % (
            s.bus_load_percent, s.bus_frames_rx, s.bus_frames_tx, s.bus_errors))
        x = self.put(14, x, "lost: %s  " % (",".join(lost) or "-"), "fault" if lost else None)
        x = self.put(14, x, "stale: %s  " % (",".join(stale) or "-"), "stale" if stale else None)
        offs = bus_offs_text(s)
        if offs:
            self.put(14, x, "bus-offs: %s" % offs, "limit")
        rows = max(0, h - 1 - len(self.bottom_lines(w)) - 15)
        for n, e in enumerate(list(self.state.events)[-rows:] if rows else []):
            self.put(15 + n, 0, event_line(e), EVENT_ATTR.get(e.kind))

    def prompt_text(self):
        return "move %s to (%s; Enter sends, Esc cancels): %s" % (
            axis_name(self.sel), axis_unit(self.sel), self.prompt)

    def bottom_lines(self, w):
        """The status line: the prompt, else the last message (on up to three
        rows when it is longer than the screen is wide), else a warning."""
        now = self.source.now()
        if self.prompt is not None:
            return [(self.prompt_text(), "head")]
        if self.message:
            return [(line, self.message_attr)
                    for line in textwrap.wrap(self.message, max(w, 10), break_on_hyphens=False)[:3]]
        pubs = self.state.publishers(now)
        if len(pubs) > 1:
            text = ("two publishers on JACO2_STATUS (%s): two daemons on this LCM URL"
                    % publishers_text(pubs))
            return [(line, "fault") for line in textwrap.wrap(text, max(w, 10))[:3]]
        h = self.scr.getmaxyx()[0]
        if w < MIN_W or h < MIN_H:
            return [("terminal %dx%d: the view is made for %dx%d" % (w, h, MIN_W, MIN_H), "limit")]
        return [("", None)]

    def draw_bottom(self, h, w):
        lines = self.bottom_lines(w)
        for n, (text, attr) in enumerate(lines):
            self.put(h - 1 - len(lines) + n, 0, text, attr)
        step = ("%g deg" % self.args.step) if self.sel < JOINTS else ("%g mm" % self.args.finger_step)
        self.put(h - 1, 0, "q quit  s stop  r fault reset  j/k select  left/right jog %s  m move  ? help"
                 % step, "dim")

    # -- keys

    def take_events(self):
        for e in self.state.new_events:
            text = self.cmd.answer(e)
            if text is not None:
                self.say(text, EVENT_ATTR.get(e.kind))
        self.state.new_events.clear()

    def command(self, kind, label, axis=None, target=None):
        text, ok = self.cmd.send(self.state, kind, label, axis, target)
        self.say(text, None if ok else "limit")

    def key(self, k):
        c = self.c
        if self.prompt is not None:
            return self.prompt_key(k)
        if self.help and k not in (ord("q"), ord("Q")):
            self.help = False
            return
        if k in (ord("q"), ord("Q")):
            self.quit = True
        elif k == ord("?"):
            self.help = True
        elif k in (c.KEY_UP, ord("k")):
            self.sel = (self.sel - 1) % (JOINTS + FINGERS)
        elif k in (c.KEY_DOWN, ord("j")):
            self.sel = (self.sel + 1) % (JOINTS + FINGERS)
        elif k == ord("s"):
            self.command(command_t.KIND_STOP, "stop")
        elif k == ord("r"):
            self.command(command_t.KIND_FAULT_RESET, "fault reset")
        elif k in (c.KEY_LEFT, c.KEY_RIGHT):
            self.jog(-1 if k == c.KEY_LEFT else 1)
        elif k == ord("m"):
            self.prompt = ""
        elif k == c.KEY_RESIZE:
            c.update_lines_cols()

    def jog(self, sign):
        s = self.state.status
        if s is None:
            return self.say(self.cmd.refuse_reason(self.state), "limit")
        i = self.sel
        step = self.args.step if i < JOINTS else self.args.finger_step
        target = self.cmd.jog_base(i, axis_position(s, i)) + sign * step
        kind = command_t.KIND_MOVE_JOINTS if i < JOINTS else command_t.KIND_MOVE_FINGERS
        self.command(kind, "jog %s to %.2f %s" % (axis_name(i), target, axis_unit(i)), i, target)

    def prompt_key(self, k):
        c = self.c
        if k == 27:
            self.prompt = None
            self.say("move cancelled")
        elif k in (c.KEY_BACKSPACE, 127, 8):
            self.prompt = self.prompt[:-1]
        elif k in (c.KEY_ENTER, 10, 13):
            text, self.prompt = self.prompt.strip(), None
            try:
                target = float(text)
                if not math.isfinite(target):
                    raise ValueError
            except ValueError:
                return self.say("move %s: '%s' is not a number; nothing sent" % (axis_name(self.sel), text),
                                "limit")
            i = self.sel
            kind = command_t.KIND_MOVE_JOINTS if i < JOINTS else command_t.KIND_MOVE_FINGERS
            self.command(kind, "move %s to %g %s" % (axis_name(i), target, axis_unit(i)), i, target)
        elif 32 <= k < 127 and len(self.prompt) < 20:
            self.prompt += chr(k)


# ---- the loops -------------------------------------------------------------------------------

class Stop:
    """Set by SIGINT / SIGTERM."""
    now = False


def on_signal(_sig, _frm):
    Stop.now = True


def wait(source, fds, seconds):
    """Waits up to seconds (less when the replay has a message due); the fds readable."""
    due = source.wall_until_due()
    if due is not None:
        seconds = min(seconds, due)
    seconds = max(0.0, seconds)
    if not fds:
        time.sleep(seconds)
        return []
    try:
        return select.select(fds, [], [], seconds)[0]
    except InterruptedError:
        return []


def run_curses(scr, curses_mod, args, source, state):
    ui = Ui(scr, curses_mod, args, source, state, Commander(source, args.stale, args.move_speed))
    start = time.monotonic()
    next_draw = 0.0
    src_fd = source.fileno()
    fds = [sys.stdin.fileno()] + ([src_fd] if src_fd is not None else [])
    while not Stop.now and not ui.quit:
        now = time.monotonic()
        if args.duration and now - start >= args.duration:
            break
        r = wait(source, fds, min(0.2, next_draw - now))
        source.pump(src_fd in r)
        ui.take_events()
        keyed = False
        while True:
            k = scr.getch()
            if k == -1:
                break
            ui.key(k)
            keyed = True
        if keyed or time.monotonic() >= next_draw:
            if not keyed:
                state.sample_history()
                next_draw = time.monotonic() + args.period
            ui.draw()
    return 0


class PlainPrinter:
    """The plain lines: every event as it comes, a summary once per period of
    the source's clock. A replay calls it with each message's log time before
    the message is taken, so that it prints the same lines however fast or
    loaded the machine is."""

    def __init__(self, args, source, state):
        self.args, self.source, self.state = args, source, state
        self.next_line = (source.t0 if source.replay else source.now()) + args.period
        self.printed = 0   # the status count at the last summary

    def __call__(self, now, force=False):
        st = self.state
        for e in st.new_events:
            print("event " + event_line(e), flush=True)
        st.new_events.clear()
        if now < self.next_line and not (force and st.count != self.printed):
            return
        self.next_line = now + self.args.period
        self.printed = st.count
        if st.status is not None:
            print(summary_line(st.status, st.rate(), st.age(now), self.args.stale, st.publishers(now)),
                  flush=True)


def run_plain(args, source, state):
    """One summary line per period (of the source's clock), every event as it comes."""
    if not args.once:
        print("jaco2 monitor: %s (JACO2_STATUS, JACO2_EVENT), a line every %g s"
              % ("playing " + source.path if source.replay else "listening on " + source.url, args.period),
              flush=True)
    start = time.monotonic()
    printer = PlainPrinter(args, source, state)
    src_fd = source.fileno()
    rc = 0
    while not Stop.now:
        if args.duration and time.monotonic() - start >= args.duration:
            break
        if args.timeout and state.count == 0 and time.monotonic() - start >= args.timeout:
            sys.stderr.write("jaco2 monitor: no JACO2_STATUS within %g s on %s\n"
                             % (args.timeout, source.describe()))
            rc = 2
            break
        r = wait(source, [src_fd] if src_fd is not None else [],
                 min(0.05, (printer.next_line - source.now()) / getattr(source, "speed", 1.0)))
        if args.once:
            source.pump(src_fd in r)
            if state.status is not None:
                print(summary_line(state.status, 0.0, state.age(source.now()), args.stale))
                break
        else:
            source.pump(src_fd in r, printer if source.replay else None)
            if not source.replay or source.ended:
                printer(source.now(), force=source.ended)
        if source.ended:
            if state.count == 0:
                sys.stderr.write("jaco2 monitor: no JACO2_STATUS in %s\n" % source.path)
                rc = 2
            break
    if not args.once:
        print("jaco2 monitor: stopped after %d status messages, %d events"
              % (state.count, state.event_count), flush=True)
    return rc


def parse_args(argv):
    ap = argparse.ArgumentParser(
        prog="jaco2 monitor",
        description="Live view of the JACO2 arm's LCM telemetry (JACO2_STATUS, JACO2_EVENT), or of an "
                    "LCM log (--replay). On a terminal: a curses screen for 80x24 that takes keys "
                    "(q quit, s stop, r fault reset, up/down or j/k select, left/right jog, m move to, "
                    "? help); else plain lines.",
        epilog="examples:\n  jaco2 monitor\n  jaco2 monitor --plain --period 0.5\n"
               "  jaco2 monitor --once --timeout 5\n"
               "  lcm-logger -f /tmp/arm.lcm   (record, in the project: build/venv/bin/lcm-logger)\n"
               "  jaco2 monitor --replay /tmp/arm.lcm --speed 4\n"
               "  jaco2 monitor --default-lcm-url\n",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", metavar="URL", default=os.environ.get("LCM_DEFAULT_URL") or None,
                    help="LCM URL (default $LCM_DEFAULT_URL, else LCM's own default, which stays on "
                         "this machine; `jaco2 monitor --default-lcm-url` prints it)")
    ap.add_argument("--replay", metavar="FILE",
                    help="play an LCM log (lcm-logger's) at its recorded pace instead of listening")
    ap.add_argument("--speed", metavar="X", type=float, default=1.0,
                    help="with --replay: play this many times faster than recorded (default 1)")
    ap.add_argument("--plain", action="store_true",
                    help="plain lines even on a terminal (the default without one)")
    ap.add_argument("--period", metavar="SEC", type=float, default=None,
                    help="seconds between summary lines / screen refreshes (default 1; 0.2 on a terminal)")
    ap.add_argument("--once", action="store_true", help="print the first status and exit")
    ap.add_argument("--duration", metavar="SEC", type=float, default=0, help="stop after this many seconds")
    ap.add_argument("--timeout", metavar="SEC", type=float, default=0,
                    help="exit 2 when no status arrived within this many seconds")
    ap.add_argument("--stale", metavar="SEC", type=float, default=1.0,
                    help="data older than this many seconds is marked stale (default 1)")
    ap.add_argument("--step", metavar="DEG", type=float, default=5.0,
                    help="a joint's jog step, deg (default 5)")
    ap.add_argument("--finger-step", metavar="MM", type=float, default=1.0,
                    help="a finger's jog step, mm (default 1)")
    ap.add_argument("--move-speed", metavar="F", type=float, default=1.0,
                    help="the moves' fraction of every speed cap, (0, 1] (default 1, as jaco2 joint)")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return None, 0 if e.code == 0 else 1
    if ((args.period is not None and args.period <= 0) or args.duration < 0 or args.timeout < 0):
        sys.stderr.write("jaco2 monitor: --period must be > 0, --duration and --timeout >= 0\n")
        return None, 1
    bad = [n for n, v in (("--speed", args.speed), ("--stale", args.stale), ("--step", args.step),
                          ("--finger-step", args.finger_step)) if not (v > 0 and math.isfinite(v))]
    if bad or not 0 < args.move_speed <= 1:
        sys.stderr.write("jaco2 monitor: %s must be > 0 (--move-speed in (0, 1])\n"
                         % (bad[0] if bad else "--move-speed"))
        return None, 1
    return args, 0


def open_source(args, state):
    """The replay or LCM; None (the reason on stderr) when it cannot be opened."""
    if args.replay:
        if not os.path.isfile(args.replay) or not os.access(args.replay, os.R_OK):
            sys.stderr.write("jaco2 monitor: --replay %s: no such readable file (an LCM log, as lcm-logger "
                             "writes)\n" % args.replay)
            return None
        try:
            src = ReplaySource(args.replay, args.speed, state.on_message)
        except (IOError, OSError, ValueError) as e:
            src, why = None, str(e)
        else:
            why = "" if src.next is not None else "no LCM event could be read from it"
        if why:
            sys.stderr.write("jaco2 monitor: --replay %s: not an LCM log (%s); lcm-logger writes one\n"
                             % (args.replay, why))
            return None
        return src
    try:
        return LiveSource(args.lcm_url, state.on_message)
    except Exception as e:  # lcm raises RuntimeError / IOError
        sys.stderr.write("jaco2 monitor: LCM on %s: %s\n" % (args.lcm_url, e))
        return None


def main(argv):
    args, rc = parse_args(argv)
    if args is None:
        return rc
    tty = sys.stdout.isatty() and sys.stdin.isatty() and not args.plain and not args.once
    if args.period is None:
        args.period = 0.2 if tty else 1.0
    state = State()
    source = open_source(args, state)
    if source is None:
        return 1 if args.replay else 2
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    if not tty:
        return run_plain(args, source, state)
    import curses
    os.environ.setdefault("ESCDELAY", "25")
    return curses.wrapper(lambda scr: run_curses(scr, curses, args, source, state))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
