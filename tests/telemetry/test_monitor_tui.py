"""Suite "monitor_tui": `jaco2 monitor` (host/telemetry/jaco2_monitor.py) on a
pseudo-terminal of 80x24, read back through a terminal emulator (pyte).

A stand-in daemon in this process publishes jaco2.arm_status_t with the
fields each test needs (host_pid = this process) and names its command
channel in the file the real daemon writes, under a private
$XDG_RUNTIME_DIR; the view finds that channel through `jaco2 monitor
--command-channel-of PID` and what it sends is read back on LCM here.
Run by tests/telemetry/test_monitor.sh in a network namespace of its own.
"""
import fcntl
import os
import pathlib
import re
import secrets
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import threading
import time

import pyte
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
JACO2 = str(ROOT / "build" / "bin" / "jaco2")
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))
sys.path.insert(0, str(ROOT / "host" / "telemetry"))
sys.path.insert(0, str(ROOT / "tests" / "telemetry"))

import lcm  # noqa: E402
from jaco2 import arm_status_t, command_t, event_t  # noqa: E402
import jaco2_monitor as mon  # noqa: E402
from telem_support import URL  # noqa: E402  (the project's one URL, ttl=0)

RUN_ID = 0x0123456789ABCDEF
W, H = 80, 24
S = arm_status_t


def make_status(**over):
    s = arm_status_t()
    s.utime = int(time.time() * 1e6)
    s.sync_count = 1000
    s.cycle_period_us = 10000
    s.joint_position_deg = [180.0, 170.0, 160.0, 150.0, 140.0, 130.0]
    s.joint_current_cap_A = [1.4] * 6
    s.joint_speed_cap_deg_s = [36.0] * 6
    s.joint_temperature_degC = [25.0] * 6
    s.joint_drive_state = [S.DRIVE_STATE_OPERATION_ENABLED] * 6
    s.finger_position_mm = [1.0, 2.0, 3.0]
    s.finger_current_cap_A = [0.5] * 3
    s.finger_speed_cap_mm_s = [30.0] * 3
    s.finger_temperature_degC = [25.0] * 3
    s.finger_drive_state = [S.DRIVE_STATE_OPERATION_ENABLED] * 3
    s.node_nmt_state = [S.NMT_OPERATIONAL] * 9
    s.node_heartbeat_age_ms = [20] * 9
    s.node_pdo_age_us = [4000] * 9
    s.run_id = RUN_ID
    s.ee_quaternion_xyzw = [0.0, 0.0, 0.0, 1.0]
    s.ee_position_m = [0.01, 0.2595, 0.877]
    s.bus_load_percent = 31.5
    s.host_pid = os.getpid()
    s.host_bus = "sim:/tmp/bus"
    s.host_accepts_commands = True
    for k, v in over.items():
        setattr(s, k, v)
    return s


def make_event(kind, text, seq=0, node=0, utime=None):
    e = event_t()
    e.run_id = RUN_ID
    e.utime = utime or int(time.time() * 1e6)
    e.kind, e.node_id, e.text, e.command_seq = kind, node, text, seq
    e.emcy_data = bytes(5)  # the generated encoder writes what it is given: five bytes
    return e


class Daemon:
    """Publishes a status every 20 ms; records what comes on JACO2_COMMAND*."""

    def __init__(self, runtime_dir, status, channel_file=True):
        self.lc = lcm.LCM(URL)
        self.status = status
        self.commands = []
        self.lock = threading.Lock()
        self.channel = "JACO2_COMMAND_" + secrets.token_hex(16)
        if channel_file:
            d = runtime_dir / "jaco2"
            d.mkdir(mode=0o700)
            f = d / ("telemetry-%d.channel" % os.getpid())
            f.write_text(self.channel + "\n")
            f.chmod(0o600)
        self.lc.subscribe("JACO2_COMMAND.*", self._on_command)
        self.stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_command(self, ch, data):
        with self.lock:
            self.commands.append((ch, command_t.decode(data)))

    def _run(self):
        next_t = 0.0
        while not self.stop:
            if time.monotonic() >= next_t and self.status is not None:
                self.status.utime = int(time.time() * 1e6)
                self.status.sync_count += 1
                self.lc.publish("JACO2_STATUS", self.status.encode())
                next_t = time.monotonic() + 0.02
            self.lc.handle_timeout(5)

    def event(self, e):
        self.lc.publish("JACO2_EVENT", e.encode())

    def wait_command(self, timeout=10.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                if self.commands:
                    return self.commands.pop(0)
            time.sleep(0.02)
        raise AssertionError("no command_t arrived on JACO2_COMMAND* within %g s" % timeout)

    def close(self):
        self.stop = True
        self.thread.join()


class Term:
    """The monitor on a pseudo-terminal of W x H, its screen in pyte."""

    def __init__(self, args, env):
        self.master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", H, W, 0, 0))
        self.screen = pyte.Screen(W, H)
        self.stream = pyte.ByteStream(self.screen)
        self.raw = bytearray()
        self.proc = subprocess.Popen([JACO2, "monitor", "--lcm-url", URL] + args, stdin=slave,
                                     stdout=slave, stderr=slave, env=env, start_new_session=True,
                                     preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
        os.close(slave)

    def pump(self, seconds=0.05):
        r, _, _ = select.select([self.master], [], [], seconds)
        if r:
            try:
                data = os.read(self.master, 65536)
            except OSError:  # the monitor has gone: the slave side closed
                return
            self.raw += data
            self.stream.feed(data)

    def lines(self):
        return self.screen.display

    def text(self):
        return "\n".join(self.lines())

    def settle(self, quiet=0.1, most=2.0):
        """Reads until the monitor has written nothing for quiet seconds: the
        end of a frame (a read can end halfway through one)."""
        end = time.monotonic() + most
        while time.monotonic() < end:
            n = len(self.raw)
            self.pump(quiet)
            if len(self.raw) == n:
                return

    def wait(self, pred, timeout=15.0, what="the screen"):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.pump()
            if pred(self):
                self.settle()
                if pred(self):
                    return
        raise AssertionError("%s did not show up within %g s; screen:\n%s" % (what, timeout, self.text()))

    def wait_text(self, text, timeout=15.0):
        """Waits for text on the screen (a status line on two rows read as one)."""
        self.wait(lambda t: text in " ".join(line.rstrip() for line in t.lines()), timeout, repr(text))

    def keys(self, data):
        os.write(self.master, data)

    def row_of(self, name):
        for y, line in enumerate(self.lines()):
            if line[1:4].rstrip() == name:
                return y
        raise AssertionError("no row %s; screen:\n%s" % (name, self.text()))

    def colour_of(self, y, text):
        """The foreground colour of the first character of text in row y."""
        x = self.lines()[y].index(text)
        return self.screen.buffer[y][x].fg

    def close(self):
        if self.proc.poll() is None:
            self.keys(b"q")
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        os.close(self.master)


@pytest.fixture
def env():
    e = dict(os.environ)
    rt = tempfile.mkdtemp(prefix="mon", dir="/tmp")   # short: the messages that name it fit
    e.update(TERM="linux", XDG_RUNTIME_DIR=rt, LC_ALL="C.UTF-8", PYTHONDONTWRITEBYTECODE="1")
    e.pop("LCM_DEFAULT_URL", None)
    yield e
    shutil.rmtree(rt)


@pytest.fixture
def daemon(env):
    d = Daemon(pathlib.Path(env["XDG_RUNTIME_DIR"]), make_status())
    yield d
    d.close()


@pytest.fixture
def term(env):
    made = []

    def start(*args):
        t = Term(list(args), env)
        made.append(t)
        return t
    yield start
    for t in made:
        t.close()


# ---- the layout, without a terminal ------------------------------------------------------

def test_every_row_is_80_columns_even_at_extreme_values():
    s = make_status(joint_position_deg=[-359.99, 359.99, 0.0, 12345.678, 50.0, 310.0],
                    joint_torque_Nm=[-10.0] * 6, joint_gravity_torque_Nm=[-10.0] * 6,
                    joint_accel_m_s2=[[-9.9, 1, 1]] * 6, joint_accel_expected_m_s2=[[9.9, 1, 1]] * 6,
                    joint_velocity_deg_s=[-99.9, 99.9, 1e6, 0.0, 0.0, 0.0],
                    joint_temperature_degC=[-40.0, 150.0, 25.0, 25.0, 25.0, 25.0],
                    joint_active_limits=[31] * 6, joint_fault_code=[0xFFFF] * 6,
                    joint_drive_state=[S.DRIVE_STATE_FAULT_REACTION_ACTIVE] * 6,
                    node_nmt_state=[S.NMT_PRE_OPERATIONAL] * 9,
                    node_can_state=[S.CAN_STATE_BUS_OFF] * 9, node_bus_off_count=[255] * 9)
    for i in range(9):
        row = "".join(t for t, _ in mon.axis_cells(s, i, 123456.0, 99999.9, 1.0, i == 0))
        assert len(row) <= W, (i, row)
    header = "".join(mon.cell(n, c[0]) for n, c in enumerate(mon.COLUMNS))
    assert len(header) == mon.TABLE_WIDTH == W
    assert len(mon.detail_line(s, 0)) <= W and len(mon.detail_line(s, 6)) <= W
    assert len(mon.pose_line(s)) <= W


# ---- on a pseudo-terminal ----------------------------------------------------------------

def test_screen_shows_all_joints_and_fingers_at_80x24_nothing_wrapped(daemon, term):
    daemon.status.joint_active_limits = [0, 0, S.LIMIT_POSITION_MAX | S.LIMIT_SPEED | S.LIMIT_CURRENT
                                         | S.LIMIT_THERMAL, 0, 0, 0]
    t = term()
    t.wait_text("hand  x 0.0100")
    lines = t.lines()
    for k, name in enumerate(["J1", "J2", "J3", "J4", "J5", "J6"]):
        assert lines[2 + k][1:3] == name, t.text()
        assert "%.2f" % daemon.status.joint_position_deg[k] in lines[2 + k]
    for k, name in enumerate(["F1", "F2", "F3"]):
        assert lines[9 + k][1:3] == name, t.text()
    assert lines[2][0] == ">"                       # J1 selected
    assert lines[4].rstrip().endswith("max spd cur thm"), lines[4]   # the last column whole
    assert "pos deg" in lines[1] and "pos mm" in lines[8]
    assert "bus  load 31.5 %" in lines[14] and "stale: -" in lines[14]
    assert lines[H - 1].rstrip().endswith("? help"), lines[H - 1]
    assert "pid %d run 01234567" % os.getpid() in lines[0] and "STALE" not in t.text()
    assert "hb" in lines[1] and "pdo" in lines[1]
    hb, pdo = (float(x) for x in lines[2][54:64].split())           # 20 ms, 4 ms + the status's age
    assert 0.02 <= hb < 0.5 and 0 <= pdo < 0.5 and pdo < hb, lines[2]
    # curses never writes past column 80: nothing wrapped onto the next row
    assert all(len(line) == W for line in lines)
    assert t.screen.cursor.y < H


def test_a_larger_terminal_shows_history_and_ctrl_c_ends_it(daemon, term):
    t = term()
    t.wait_text("hand  x 0.0100")
    assert "history" not in t.text()
    t.screen.resize(30, 120)
    fcntl.ioctl(t.master, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 120, 0, 0))
    os.killpg(t.proc.pid, signal.SIGWINCH)
    t.wait(lambda t: "history" in t.lines()[1] and t.lines()[29].startswith("q quit"), what="120x30")
    t.keys(b"\x03")                                 # Ctrl-C: SIGINT from the terminal
    assert t.proc.wait(timeout=10) == 0


def test_a_fault_is_red_a_limit_yellow_a_stale_node_magenta(daemon, term):
    daemon.status.joint_drive_state = [4, 4, S.DRIVE_STATE_FAULT, 4, 4, 4]
    daemon.status.joint_fault_code = [0, 0, 0x2310, 0, 0, 0]
    daemon.status.joint_active_limits = [0, S.LIMIT_SPEED, 0, 0, 0, 0]
    daemon.status.node_heartbeat_age_ms = [20, 20, 20, 20, 5000, 20, 20, 20, 20]
    t = term()
    t.wait_text("stale: J5")
    y3, y2, y5 = t.row_of("J3"), t.row_of("J2"), t.row_of("J5")
    assert "FAULT" in t.lines()[y3] and "0x2310" in t.lines()[y3]
    assert t.colour_of(y3, "FAULT") == "red" and t.colour_of(y3, "0x2310") == "red"
    assert t.colour_of(y2, "spd") == "brown"        # pyte's name of ANSI yellow (33)
    assert t.colour_of(t.row_of("J1"), "enabled") == "green"
    assert "5.02" in t.lines()[y5] or "5.0" in t.lines()[y5]
    assert t.colour_of(y5, t.lines()[y5][54:59].strip()) == "magenta"
    assert t.colour_of(t.row_of("J4"), t.lines()[t.row_of("J4")][54:59].strip()) == "default"


def test_pdos_stopped_while_heartbeats_go_on_and_the_can_state(daemon, term):
    """Issue 12: a node whose PDOs stopped (heartbeat fresh) shows by its pdo
    age; a CAN controller error passive / bus-off by pasv / boff."""
    daemon.status.node_pdo_age_us = [4000, 4000, 4000, 7000000, 4000, 4000, 4000, 4000, 4000]
    daemon.status.node_can_state = [0, S.CAN_STATE_ERROR_PASSIVE, 0, 0, 0, 0, S.CAN_STATE_BUS_OFF, 0, 0]
    daemon.status.node_bus_off_count = [0] * 6 + [2, 0, 0]
    t = term()
    t.wait_text("stale: J4")
    y4 = t.row_of("J4")
    hb, pdo = t.lines()[y4][54:59].strip(), t.lines()[y4][59:64].strip()
    assert float(hb) < 1.0 and float(pdo) >= 7.0, t.lines()[y4]
    assert t.colour_of(y4, pdo) == "magenta" and t.colour_of(y4, hb) == "default"
    y2 = t.row_of("J2")
    assert t.lines()[y2].rstrip().endswith("pasv") and t.colour_of(y2, "pasv") == "brown"
    yf = t.row_of("F1")
    assert t.lines()[yf].rstrip().endswith("boff") and t.colour_of(yf, "boff") == "red"
    t.wait_text("stale: J4  bus-offs: F1:2")        # on the bus line


def test_two_runs_on_the_channel_are_named_by_run_id(env, daemon, term):
    """Two publishers are told apart by their run id (here one process, one pid)."""
    t = term()
    t.wait_text("hand  x 0.0100")
    assert "two publishers" not in t.text()
    other = Daemon(pathlib.Path(env["XDG_RUNTIME_DIR"]), make_status(run_id=0x7EDCBA9876543210),
                   channel_file=False)
    try:
        t.wait_text("two publishers on JACO2_STATUS (run 0123456789abcdef pid %d, run "
                    "7edcba9876543210 pid %d): two daemons on this LCM URL" % (os.getpid(), os.getpid()))
    finally:
        other.close()


def test_keys_send_the_commands_on_the_daemons_channel(daemon, term):
    t = term("--step", "5", "--move-speed", "0.5")
    t.wait_text("cmds on")
    t.keys(b"s")
    ch, c = daemon.wait_command()
    assert ch == daemon.channel and c.kind == command_t.KIND_STOP and c.run_id == RUN_ID
    t.wait_text("stop: sent to daemon pid %d (command %d)" % (os.getpid(), c.seq))
    daemon.event(make_event(event_t.KIND_DONE, "command %d (stop) done: every drive quick-stopped" % c.seq,
                            seq=c.seq))
    t.wait_text("stop: command %d (stop) done" % c.seq)

    t.keys(b"r")
    ch, c = daemon.wait_command()
    assert c.kind == command_t.KIND_FAULT_RESET

    t.keys(b"jj")                                   # J3
    t.wait(lambda t: t.lines()[4][0] == ">", what="J3 selected")
    t.keys(b"\x1b[C")                               # right: jog +5
    ch, c = daemon.wait_command()
    assert c.kind == command_t.KIND_MOVE_JOINTS and list(c.joint_mask) == [0, 0, 1, 0, 0, 0]
    assert c.joint_target_deg[2] == pytest.approx(165.0) and c.speed_fraction == 0.5
    t.keys(b"\x1b[C")                               # again, before the first arrived: adds up
    ch, c2 = daemon.wait_command()
    assert c2.joint_target_deg[2] == pytest.approx(170.0) and c2.seq > c.seq
    daemon.event(make_event(event_t.KIND_FAILED, "failed: replaced by command %d" % c2.seq, seq=c.seq))
    daemon.event(make_event(event_t.KIND_DONE, "done", seq=c2.seq))
    t.wait_text("jog J3 to 170.00 deg: done")
    t.keys(b"\x1b[D")                               # left: from where it is (160)
    ch, c = daemon.wait_command()
    assert c.joint_target_deg[2] == pytest.approx(155.0)

    t.keys(b"\x1b[C")                               # a jog, then a stop that ends it:
    ch, c = daemon.wait_command()
    t.keys(b"s")
    ch, c2 = daemon.wait_command()
    assert c.kind == command_t.KIND_MOVE_JOINTS and c2.kind == command_t.KIND_STOP
    daemon.event(make_event(event_t.KIND_DONE, "stop done here", seq=c2.seq))
    daemon.event(make_event(event_t.KIND_FAILED, "jog failed: the arm stopped", seq=c.seq))
    daemon.event(make_event(event_t.KIND_INFO, "a later event"))
    t.wait_text("a later event")
    assert "stop: stop done here" in t.text() and "jog failed" not in t.lines()[H - 2]

    t.keys(b"m")
    t.wait_text("move J3 to (deg; Enter sends, Esc cancels):")
    t.keys(b"150.5\r")
    ch, c = daemon.wait_command()
    assert c.kind == command_t.KIND_MOVE_JOINTS and c.joint_target_deg[2] == 150.5
    assert list(c.joint_mask) == [0, 0, 1, 0, 0, 0]

    t.keys(b"kkkk")                                 # J3 -> J2 -> J1 -> F3 -> F2
    t.wait(lambda t: t.lines()[10][0] == ">", what="F2 selected")
    t.keys(b"\x1b[C")
    ch, c = daemon.wait_command()
    assert c.kind == command_t.KIND_MOVE_FINGERS and list(c.finger_mask) == [0, 1, 0]
    assert c.finger_target_mm[1] == pytest.approx(3.0)

    t.keys(b"mabc\r")
    t.wait_text("move F2: 'abc' is not a number; nothing sent")
    t.keys(b"?")
    t.wait_text("keys (commands go to the daemon")
    t.keys(b"x")
    t.wait(lambda t: "keys (commands go" not in t.text(), what="help closed")
    time.sleep(0.3)
    with daemon.lock:
        assert daemon.commands == []
    t.keys(b"q")
    assert t.proc.wait(timeout=10) == 0


def test_without_a_daemon_that_takes_commands_a_key_says_so_and_sends_nothing(daemon, term):
    daemon.status.host_accepts_commands = False
    t = term()
    t.wait_text("cmds off")
    for k in (b"s", b"r", b"\x1b[C"):
        t.keys(k)
        t.wait_text("daemon pid %d takes no commands (start it with --accept-commands); nothing sent"
                    % os.getpid())
    daemon.status = None                            # the daemon goes quiet
    t.wait_text("STALE", timeout=10)
    t.keys(b"s")
    t.wait_text("the daemon is silent (last status")
    time.sleep(0.3)
    with daemon.lock:
        assert daemon.commands == []


def test_a_channel_file_others_can_read_is_refused_by_name(env, daemon, term):
    f = pathlib.Path(env["XDG_RUNTIME_DIR"]) / "jaco2" / ("telemetry-%d.channel" % os.getpid())
    f.chmod(0o644)
    t = term()
    t.wait_text("cmds on")
    t.keys(b"s")
    t.wait_text("command channel: %s: not this user's, or readable by others (it must be mode 0600); "
                "nothing sent" % f)
    time.sleep(0.3)
    with daemon.lock:
        assert daemon.commands == []


def test_no_status_at_all(env, term):
    t = term()
    t.wait_text("waiting for JACO2_STATUS")
    t.keys(b"s")
    t.wait_text("no daemon heard on udpm://")


def write_log(path, t0_us, seconds=2.0, hz=50):
    log = lcm.EventLog(str(path), "w", overwrite=True)
    n = int(seconds * hz)
    for k in range(n):
        ts = t0_us + int(k * 1e6 / hz)
        s = make_status(utime=ts, sync_count=k, host_pid=1,
                        joint_position_deg=[100.0 + k * 0.1] + [180.0] * 5)
        log.write_event(ts, "JACO2_STATUS", s.encode())
        if k == n // 2:
            e = make_event(event_t.KIND_EMCY, "node 4 EMCY in the log", node=4, utime=ts)
            e.emcy_error_code = 0x4210
            log.write_event(ts, "JACO2_EVENT", e.encode())
    log.write_event(t0_us + int(n * 1e6 / hz), "OTHER_CHANNEL", b"ignored")
    log.close()
    return n


def test_replay_of_a_recorded_log_is_not_stale(env, term, tmp_path):
    path = tmp_path / "run.lcm"
    n = write_log(path, int((time.time() - 3600) * 1e6))   # recorded an hour ago
    t = term("--replay", str(path), "--speed", "4")
    t.wait_text("REPLAY x4 (ended)", timeout=20)
    assert t.lines()[0].rstrip().endswith(" run.lcm"), t.lines()[0]
    t.wait_text("sync %d" % (n - 1))
    txt = t.text()
    assert "STALE" not in txt and "stale: -" in txt, txt
    assert "%.2f" % (100.0 + (n - 1) * 0.1) in t.lines()[2]
    assert "EMCY        node 4 0x4210: node 4 EMCY in the log" in txt
    assert re.search(r"\b50 Hz\b", t.lines()[0]), t.lines()[0]   # the log's own rate
    t.keys(b"s")
    t.wait_text("replay: no daemon to command; nothing sent")


def test_replay_plain_lines(env, tmp_path):
    """A line per 0.5 s of the log's time, the same at any speed (and load)."""
    path = tmp_path / "run.lcm"
    n = write_log(path, int((time.time() - 3600) * 1e6))
    out = []
    for speed in ("10", "100"):
        r = subprocess.run([JACO2, "monitor", "--replay", str(path), "--speed", speed, "--period", "0.5"],
                           capture_output=True, text=True, env=env, timeout=60)
        assert r.returncode == 0, r.stderr
        out.append(r.stdout)
    assert out[0] == out[1]
    lines = out[0].splitlines()
    status = [ln for ln in lines if ln.startswith("status ")]
    assert len(status) == 4 and "STALE" not in out[0], out[0]
    syncs = [int(re.match(r"status sync=(\d+)", ln).group(1)) for ln in status]
    assert [round(x / 25) for x in syncs[:3]] == [1, 2, 3] and syncs[3] == n - 1, syncs   # 50 Hz
    assert status[-1].startswith("status sync=%d rate=50Hz joints_deg=[%.2f 180.00"
                                 % (n - 1, 100 + (n - 1) * 0.1))
    assert sum(ln.startswith("event ") and "EMCY" in ln and "0x4210" in ln for ln in lines) == 1
    assert lines[-1] == "jaco2 monitor: stopped after %d status messages, 1 events" % n


def test_replay_of_no_log_or_not_a_log(env, tmp_path):
    r = subprocess.run([JACO2, "monitor", "--replay", str(tmp_path / "none.lcm")],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 1 and "no such readable file" in r.stderr, r.stderr
    bad = tmp_path / "bad.lcm"
    bad.write_bytes(b"this is not an LCM log\n" * 10)
    r = subprocess.run([JACO2, "monitor", "--replay", str(bad), "--plain"],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 1 and "not an LCM log (no LCM event could be read from it)" in r.stderr, r
    other = tmp_path / "other.lcm"                  # a log without a status
    log = lcm.EventLog(str(other), "w", overwrite=True)
    log.write_event(int(time.time() * 1e6), "OTHER", b"x")
    log.close()
    r = subprocess.run([JACO2, "monitor", "--replay", str(other), "--plain"],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 2 and "no JACO2_STATUS in %s" % other in r.stderr, r


def test_command_channel_of_names_the_problem(env, daemon):
    r = subprocess.run([JACO2, "monitor", "--command-channel-of", "99999999"],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 2 and "telemetry-99999999.channel: No such file" in r.stderr, r.stderr
    r = subprocess.run([JACO2, "monitor", "--command-channel-of", "x1"],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 1 and "takes a daemon's pid" in r.stderr, r.stderr


def test_plain_lines_live_as_other_suites_read_them(env, daemon):
    """--plain (and no terminal): what make run's tests grep for."""
    daemon.status.joint_fault_code = [0, 0x2310, 0, 0, 0, 0]
    daemon.status.node_nmt_state = [5, 5, 5, 5, 5, 5, 5, 5, S.NMT_LOST]
    p = subprocess.Popen([JACO2, "monitor", "--lcm-url", URL, "--plain", "--period", "0.3",
                          "--duration", "2.5"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    head = [p.stdout.readline(), p.stdout.readline()]   # listening, then a status: it hears
    daemon.event(make_event(event_t.KIND_NODE_LOST, "node 9 (finger 3) lost", node=9))
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    out = "".join(head) + out
    lines = out.splitlines()
    assert lines[0].startswith("jaco2 monitor: listening on %s" % URL)
    status = [ln for ln in lines if ln.startswith("status ")]
    assert len(status) >= 3, out
    assert re.match(r"status sync=\d+ rate=\d+Hz joints_deg=\[180.00 170.00 160.00 150.00 140.00 130.00\] "
                    r"fingers_mm=\[1.00 2.00 3.00\] temp_max_C=25.0 current_cap_min_A=0.50 enabled=9/9 "
                    r"limits=- faults=J2:0x2310 lost=9 can=- ee_m=\[0.0100 0.2595 0.8770\] bus_load=31.5%"
                    r" run=0123456789abcdef$",
                    status[-1]), status[-1]
    assert any(re.match(r"event \d\d:\d\d:\d\d\.\d{3} NODE_LOST   node 9: node 9 \(finger 3\) lost$", ln)
               for ln in lines), out
    assert re.match(r"jaco2 monitor: stopped after \d+ status messages, 1 events$", lines[-1])
    r = subprocess.run([JACO2, "monitor", "--lcm-url", URL, "--once", "--timeout", "10"],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 0 and r.stdout.startswith("status sync=") and r.stdout.count("\n") == 1, r
