"""The fault campaign (docs/safety.md): each scenario of tests/faults/scenarios.py
driven through the real binaries -- build/bin/jaco2-sim (nine node processes
with the arm's physics) on the simulated bus, the host daemon
`jaco2 telemetry --accept-commands` (--clock lockstep where the scenario is
lockstep), LCM in a network namespace of its own (ttl=0), the jaco2 command
line -- and judged from the bus's candump log (TPDO1 positions: the
encoders' truth, decoded with the master's PDO map, docs/host.md) and from
the LCM events.

  campaign.py --seeds N [--jobs J] [--only NAME] [--table FILE] [--out DIR]

runs every scenario at seeds 1..N (each run in `unshare -n`, J at a time),
prints one line per run (what failed: joint, deviation, time) and the table
(event, runs, held, worst deviation); exit 1 if a run failed.
  campaign.py --child NAME SEED DIR   one run (inside its namespace).
"""
import argparse
import collections
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))
sys.path.insert(0, str(ROOT / "firmware" / "od"))
sys.path.insert(0, str(ROOT / "tests" / "faults"))

import scenarios as S  # noqa: E402

URL = "udpm://239.255.76.67:7667?ttl=0"
ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=0")
NODES = range(1, 10)
JOINTS = range(1, 7)
SEQ_POSE, SEQ_OTHER, SEQ_RECOVER, SEQ_MOVE = 700, 800, 900, 901


def software_limits():
    """Joint software limits (deg) from the OD source, firmware/od/jaco2_od.py."""
    import jaco2_od as od
    lim = {}
    for j in JOINTS:
        kind = next(k for k, ns in od.KIND_NODES.items() if j in ns)
        lo = od.NODE_DEFAULTS.get((j, 0x607D, 1), od.POS_MIN[kind])
        hi = od.NODE_DEFAULTS.get((j, 0x607D, 2), od.POS_MAX[kind])
        lim[j] = (lo / 1000.0, hi / 1000.0)
    return lim


def emcy_code(name):
    """An EMCY code by its name in the OD source's EMCY list, or None."""
    import jaco2_od as od
    return next((e[1] for e in od.EMCY if e[0] == name), None)


def rated_ma(node):
    import jaco2_od as od
    kind = next(k for k, ns in od.KIND_NODES.items() if node in ns)
    return od.RATED_CURRENT_MA[kind]


# ---- the bus's log ------------------------------------------------------------

LINE = re.compile(r"^\((\d+\.\d+)\) \S+ ([0-9A-F]{3})#([0-9A-F]*)$")


def read_log(path):
    """(time s, id, bytes) of every classic data frame of a candump log."""
    out = []
    try:
        text = pathlib.Path(path).read_text()
    except OSError:
        return out
    for line in text.splitlines():
        m = LINE.match(line.strip())
        if m:
            out.append((float(m.group(1)), int(m.group(2), 16), bytes.fromhex(m.group(3))))
    return out


JUMP_DEG = 2.0  # more than any joint moves in one SYNC period (48 deg/s x 10 ms)


def positions(frames):
    """node -> [(t, deg)] from TPDO1 (0x180+id: statusword 16, mode 8, position 32).
    A sample far from both its neighbours, which agree, is a frame the bus
    corrupted (`corrupt PCT` logs them as received): left out."""
    pos = collections.defaultdict(list)
    for t, cid, d in frames:
        n = cid - 0x180
        if 1 <= n <= 9 and len(d) == 7:
            pos[n].append((t, int.from_bytes(d[3:7], "little", signed=True) / 1000.0))
    for n, s in pos.items():
        keep = [s[i] for i in range(len(s))
                if not (0 < i < len(s) - 1 and abs(s[i][1] - s[i - 1][1]) > JUMP_DEG and
                        abs(s[i][1] - s[i + 1][1]) > JUMP_DEG and
                        abs(s[i - 1][1] - s[i + 1][1]) <= JUMP_DEG)]
        pos[n] = keep
    return pos


def emcys(frames):
    """[(t, node, code)] of the EMCY frames (0x80+id, code little-endian)."""
    return [(t, cid - 0x80, int.from_bytes(d[0:2], "little"))
            for t, cid, d in frames if 0x81 <= cid <= 0x89 and len(d) == 8]


def currents(frames, node):
    """[(t, per mille of rated)] from TPDO2 (velocity 32, current 16, torque 16)."""
    return [(t, int.from_bytes(d[4:6], "little", signed=True))
            for t, cid, d in frames if cid == 0x280 + node and len(d) == 8]


def sdo_write(bus_path, node, index, sub, value, size):
    """One expedited SDO download (0x600+node) put on the simulated bus by a
    raw client of its wire protocol (sim/bus/simbus_proto.h): the bus carries
    it like any frame; the node's answer goes to everyone."""
    import socket
    import struct
    hdr = struct.Struct("=BBHIQII")  # type flags len epoch time_ns from pad
    hello = struct.pack("=IIII32s", 1, 0, 0, 0, b"faults-sdo")
    cmd = {1: 0x2F, 2: 0x2B, 4: 0x23}[size]
    data = struct.pack("<BHB", cmd, index, sub) + int(value).to_bytes(4, "little")
    frame = struct.pack("=IBBBB8s", 0x600 + node, 8, 0, 0, 0, data)
    sk = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sk.settimeout(5)
    sk.connect(str(bus_path))
    sk.send(hdr.pack(1, 0, len(hello), 0, 0, 0, 0) + hello)
    sk.recv(9000)  # the welcome
    sk.send(hdr.pack(3, 0, len(frame), 0, 0, 0, 0) + frame)
    time.sleep(0.05)
    sk.close()


# ---- LCM ------------------------------------------------------------------------

class Recorder:
    def __init__(self):
        import lcm
        from jaco2 import arm_status_t, event_t
        self.arm_status_t, self.event_t = arm_status_t, event_t
        self.lc = lcm.LCM(URL)
        self.lock = threading.Lock()
        self.status = collections.deque(maxlen=3000)
        self.events = []
        self.stop = False
        self.lc.subscribe("JACO2_STATUS", self._on_status)
        self.lc.subscribe("JACO2_EVENT", self._on_event)
        self.th = threading.Thread(target=self._run, daemon=True)
        self.th.start()

    def _on_status(self, _ch, data):
        s = self.arm_status_t.decode(data)
        with self.lock:
            self.status.append((time.monotonic(), s))

    def _on_event(self, _ch, data):
        e = self.event_t.decode(data)
        with self.lock:
            self.events.append((time.monotonic(), e))

    def _run(self):
        while not self.stop:
            self.lc.handle_timeout(50)

    def latest(self):
        with self.lock:
            return self.status[-1][1] if self.status else None

    def events_since(self, t0):
        with self.lock:
            return [e for t, e in self.events if t >= t0]

    def statuses_between(self, t0, t1):
        with self.lock:
            return [s for t, s in self.status if t0 <= t < t1]

    def publish(self, c):
        self.lc.publish("JACO2_COMMAND", c.encode())

    def enabled(self, s, nodes):
        en = self.arm_status_t.DRIVE_STATE_OPERATION_ENABLED
        drives = list(s.joint_drive_state) + list(s.finger_drive_state)
        return all(drives[n - 1] == en for n in nodes)


def command(seq, kind, joints=None, fingers=None):
    from jaco2 import command_t
    c = command_t()
    c.utime = int(time.time() * 1e6)
    c.seq = seq
    c.kind = getattr(command_t, kind)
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
    c.speed_fraction = 1.0
    return c


# ---- one run ----------------------------------------------------------------------

class Failed(Exception):
    pass


class Run:
    def __init__(self, sc, seed, d):
        self.sc, self.seed, self.d = sc, seed, pathlib.Path(d)
        self.lockstep = sc["clock"] == "lockstep"
        self.bus = self.d / "bus"
        self.log = self.d / "bus.log"
        self.fails = []           # (what, joint or node, value, time)
        self.notes = []
        self.procs = []
        self.daemon = None
        self.sim = None
        self.t_event = None
        self.t_recover = None
        self.fixed_time = any("{T}" in a for a in sc.get("sim_args", []))
        self.t_move = None
        self.mono_event = None
        self.rec = Recorder()

    # -- time
    def now(self):
        """Bus time in seconds (lockstep: virtual; real time: CLOCK_REALTIME)."""
        if not self.lockstep:
            return time.time()
        r = subprocess.run([str(BIN / "jaco2-bus"), "ctl", str(self.bus), "time"],
                           capture_output=True, text=True, env=ENV)
        m = re.search(r"time_ns (\d+)", r.stdout)
        if not m:
            raise Failed("jaco2-bus ctl time: %s%s" % (r.stdout, r.stderr))
        return int(m.group(1)) / 1e9

    def wait_bus(self, t, real_timeout=120.0):
        end = time.monotonic() + real_timeout
        while self.now() < t:
            if time.monotonic() > end:
                raise Failed("bus time did not reach %.2f s in %.0f s" % (t, real_timeout))
            self.check_alive()
            time.sleep(0.02)

    def wait(self, pred, bus_s, what):
        """Until pred() or bus_s seconds of bus time have passed."""
        t_end = self.now() + bus_s
        deadline = time.monotonic() + 60.0 + bus_s * 10
        while True:
            r = pred()
            if r:
                return r
            if self.now() >= t_end or time.monotonic() > deadline:
                raise Failed("%s: not within %.1f s of bus time" % (what, bus_s))
            self.check_alive()
            time.sleep(0.02)

    def check_alive(self):
        if self.sim and self.sim.poll() is not None:
            raise Failed("jaco2-sim exited (%s): %s" % (self.sim.returncode, self.tail("sim.log")))

    def tail(self, name, n=600):
        try:
            return (self.d / name).read_text()[-n:]
        except OSError:
            return ""

    # -- processes
    def start(self):
        sim_bin = BIN / "jaco2-sim"
        if not self.lockstep and (ROOT / "build/opt/bin/jaco2-sim").exists():
            sim_bin = ROOT / "build/opt/bin/jaco2-sim"
        t_ev = "%g" % S.EVENT_S
        extra = [a.replace("{T}", t_ev) for a in self.sc.get("sim_args", [])]
        # The arm starts at its reset pose, where gravity has no moment on any
        # joint: its drives boot unpowered, and at a loaded pose it would fall
        # until the bring-up enables them. The daemon then moves it to POSE.
        args = [str(sim_bin), "-b", "sim:%s" % self.bus, "-s", str(self.seed)]
        if self.lockstep:
            args += ["-c", "lockstep", "-H", "1", "-u", "60"]
        if self.sc.get("bus_args") is not None:
            bus_args = [str(sim_bin.parent / "jaco2-bus"), "-s", str(self.seed), "-L", str(self.log)]
            if self.lockstep:
                bus_args += ["--lockstep", "--clients", "10", "--until", "60"]
            bus_args += self.sc["bus_args"] + [str(self.bus)]
            self.busp = subprocess.Popen(bus_args, stdout=open(self.d / "bus.out", "w"),
                                         stderr=subprocess.STDOUT, env=ENV)
            self.procs.append(self.busp)
            for _ in range(100):
                if self.bus.exists():
                    break
                time.sleep(0.05)
        else:
            args += ["-L", str(self.log)]
        args += extra
        self.sim = subprocess.Popen(args, stdout=open(self.d / "sim.log", "w"),
                                    stderr=subprocess.STDOUT, env=ENV)
        self.procs.append(self.sim)
        for _ in range(200):
            if self.bus.exists():
                break
            self.check_alive()
            time.sleep(0.05)
        self.pids = None
        for _ in range(200):
            for line in self.tail("sim.log", 100000).splitlines():
                if "nine nodes" in line and ", pids " in line:
                    self.pids = [int(x) for x in line.split(", pids ", 1)[1].split()]
            if self.pids:
                break
            self.check_alive()
            time.sleep(0.05)
        if not self.pids or len(self.pids) != 9:
            raise Failed("jaco2-sim did not start nine nodes: " + self.tail("sim.log"))

    def start_daemon(self, tag):
        args = [str(BIN / "jaco2"), "telemetry", "-b", "sim:%s" % self.bus, "--accept-commands",
                "--lcm-url", URL]
        if self.lockstep:
            args += ["--clock", "lockstep"]
        self.daemon = subprocess.Popen(args, stdout=open(self.d / ("daemon%s.log" % tag), "w"),
                                       stderr=subprocess.STDOUT, env=ENV)
        self.procs.append(self.daemon)

    def wait_up(self, what, nodes=NODES, bus_s=20.0):
        def up():
            s = self.rec.latest()
            return s is not None and self.rec.enabled(s, nodes)
        self.wait(up, bus_s, what)

    def close(self):
        self.rec.stop = True
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.monotonic() + 10
        for p in self.procs:
            try:
                p.wait(max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()

    # -- actions at the event (each sets self.t_event)
    def act_wait(self):
        # a fault jaco2-sim injects at EVENT_S, or one there from the start
        self.t_event = S.EVENT_S if self.fixed_time else self.now()

    def act_cut_host(self):
        self.ctl("cut", "host")
        self.t_event = self.now()
        self.wait_bus(self.t_event + 1.0)
        self.ctl("uncut", "host")

    def act_freeze_host(self):
        self.daemon.send_signal(signal.SIGSTOP)
        self.t_event = self.now()
        time.sleep(1.0)
        self.daemon.send_signal(signal.SIGCONT)

    def act_kill_host(self, sig=signal.SIGKILL):
        self.daemon.send_signal(sig)
        self.t_event = self.now()
        try:
            self.daemon.wait(30)
        except subprocess.TimeoutExpired:
            self.fail("the daemon did not end after signal %d" % sig, 0, 0, self.t_event)
        self.daemon = None

    def act_term_host(self):
        self.act_kill_host(signal.SIGTERM)

    def act_close_fingers(self):
        self.t_event = self.now()
        self.send(SEQ_OTHER, "KIND_MOVE_FINGERS", fingers={1: 18.0, 2: 18.0, 3: 18.0})

    def act_move_past_limit(self):
        _lo, hi = software_limits()[2]
        self.t_event = self.now()
        self.send(SEQ_OTHER, "KIND_MOVE_JOINTS", joints={2: hi + 10.0})

    def act_kill_node_mid_move(self):
        s = self.rec.latest()
        self.send(SEQ_OTHER, "KIND_MOVE_JOINTS",
                  joints={1: s.joint_position_deg[0] + 30.0, 4: s.joint_position_deg[3] + 30.0})
        t0 = self.now()
        self.wait_bus(t0 + 0.4)
        os.kill(self.pids[0], signal.SIGKILL)
        self.t_event = self.now()

    def act_corrupt(self):
        # from the event to the recovery (the bus's generator, seeded)
        self.ctl("corrupt", "%g" % S.CORRUPT_PCT, str(self.seed))
        self.t_event = self.now()

    def act_lower_current_cap(self):
        # 0x6073 (per mille of 0x6075) of joint 2 lowered below what its load needs
        sdo_write(self.bus, 2, 0x6073, 0, S.LOWERED_CAP_PERMILLE, 2)
        self.t_event = self.now()

    def act_one_shot(self):
        # the command line is its own master; it exits when the move is done
        args = [str(BIN / "jaco2"), "joint", "2", "150", "-b", "sim:%s" % self.bus]
        if self.lockstep:
            args += ["--clock", "lockstep"]
        r = subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=180)
        (self.d / "one_shot.log").write_text(r.stdout + r.stderr)
        self.t_event = self.now()
        if r.returncode != 0:
            self.fail("jaco2 joint 2 150 failed (exit %d): %s" % (r.returncode, r.stderr[-300:]),
                      0, 0, self.t_event)

    def ctl(self, *cmd):
        r = subprocess.run([str(BIN / "jaco2-bus"), "ctl", str(self.bus)] + list(cmd),
                           capture_output=True, text=True, env=ENV)
        if r.returncode != 0:
            raise Failed("jaco2-bus ctl %s: %s%s" % (" ".join(cmd), r.stdout, r.stderr))

    def send(self, seq, kind, **kw):
        self.rec.publish(command(seq, kind, **kw))

    def fail(self, what, who, value, t):
        self.fails.append(dict(what=what, who=who, value=value, t=t))

    # -- the scenario
    def run(self):
        sc = self.sc
        self.start()
        if sc["action"] != "one_shot":
            self.start_daemon("")
            self.wait_up("bring-up (every drive operation enabled)", bus_s=S.EVENT_S + 10)
            if self.lockstep:  # (real time: moves of the loaded sim can trip sensor checks)
                self.to_pose()
            t_up = self.now()
            if self.fixed_time:
                if t_up >= S.EVENT_S - 0.4:
                    raise Failed("bring-up and the move to the pose ended at %.2f s, too late "
                                 "for the event at %.2f s" % (t_up, S.EVENT_S))
                # LCM events are taken from a little before the event on
                self.wait_bus(S.EVENT_S - 0.3)
                self.mono_event = time.monotonic()
                self.wait_bus(S.EVENT_S)
            else:
                self.wait_bus(max(t_up + 0.5, S.EVENT_S) if self.lockstep else t_up + 1.0)
        if self.mono_event is None:
            self.mono_event = time.monotonic()
        getattr(self, "act_" + sc["action"])()
        self.wait_bus(self.t_event + S.OBSERVE_S)
        if self.daemon is None:
            # a new master takes over: its bring-up is done when it publishes
            # the SYNC cycle's status with the nodes operational; the drives
            # may still wait for the recovery command (quick stop active)
            mono_new = time.monotonic()
            self.start_daemon("2")
            alive = [n for n in NODES if n not in sc["gone"]]
            op = self.rec.arm_status_t.NMT_OPERATIONAL

            def cycling():
                ss = self.rec.statuses_between(mono_new, float("inf"))
                return ss and all(ss[-1].node_nmt_state[n - 1] == op for n in alive)
            self.wait(cycling, 20.0, "a new daemon's bring-up (status with nodes %s operational)"
                      % alive)
        self.recover()
        self.next_move()

    def answer(self, seq, t0, final, what, bus_s=10.0):
        """The daemon's answer to command seq: (True, text) once it is accepted
        (final: done), (False, text) if refused or failed. Both answer styles:
        INFO "command N accepted" (carried out at once), or KIND_ACCEPTED then
        KIND_DONE / KIND_FAILED (docs/telemetry.md, "Commands")."""
        et = self.rec.event_t
        accepted = getattr(et, "KIND_ACCEPTED", None)
        done = getattr(et, "KIND_DONE", None)
        failed = getattr(et, "KIND_FAILED", None)

        def verdict():
            for e in self.rec.events_since(t0):
                if e.command_seq != seq:
                    continue
                if e.kind in (et.KIND_REFUSED, failed):
                    return (False, e.text)
                if (e.kind == et.KIND_INFO and "accepted" in e.text) or e.kind == done or \
                        (not final and e.kind == accepted):
                    return (True, e.text)
            return None
        return self.wait(verdict, bus_s, "an answer to " + what)

    def to_pose(self):
        """From the reset pose to POSE (gravity then loads joints 2, 3 and 5), then at rest."""
        self.send(SEQ_POSE, "KIND_MOVE_JOINTS", joints=dict(zip(JOINTS, S.POSE)))

        def there():
            s = self.rec.latest()
            return all(abs(q - p) < 0.2 for q, p in zip(s.joint_position_deg, S.POSE)) and \
                all(abs(v) < 0.5 for v in s.joint_velocity_deg_s)
        self.wait(there, 5.0, "the move to the pose %s (joints at %s)" % (
            S.POSE, [round(q, 1) for q in self.rec.latest().joint_position_deg]))

    def recover(self):
        self.t_recover = self.now()
        if self.sc["action"] == "corrupt":
            self.ctl("corrupt", "0")
        if self.sc["action"] == "lower_current_cap":
            sdo_write(self.bus, 2, 0x6073, 0, 1000, 2)  # the cap back to the rated current
        self.mono_recover = time.monotonic()
        self.send(SEQ_RECOVER, "KIND_FAULT_RESET")
        ok, text = self.answer(SEQ_RECOVER, self.mono_recover, final=True,
                               what="the recovery command (KIND_FAULT_RESET)")
        gone = self.sc["gone"]
        if gone:
            # A node that cannot come back (killed, a permanent sensor fault):
            # the recovery fails naming it and every other drive holds again
            # (docs/safety.md: the arm waits for the repair).
            named = "node %d" % gone[0] in text or "node(s) %d" % gone[0] in text
            if ok or not named:
                self.fail("the recovery must fail naming node %d: %s" % (gone[0], text),
                          0, 0, self.t_recover)

            def holding():
                st = self.rec.latest()
                states = list(st.joint_drive_state) + list(st.finger_drive_state)
                qsa = self.rec.arm_status_t.DRIVE_STATE_QUICK_STOP_ACTIVE
                return all(states[n - 1] == qsa for n in NODES if n not in gone)
            try:
                self.wait(holding, 5.0, "every other drive holding after the failed recovery")
            except Failed as e:
                st = self.rec.latest()
                states = list(st.joint_drive_state) + list(st.finger_drive_state) if st else []
                self.fail("%s (drive states %s)" % (e, states), 0, 0, self.now())
            return
        if not ok:
            self.fail("recovery refused or failed: " + text, 0, 0, self.t_recover)
        try:
            self.wait_up("every drive back after the recovery", bus_s=5.0)
        except Failed as e:
            s = self.rec.latest()
            states = list(s.joint_drive_state) + list(s.finger_drive_state) if s else []
            self.fail("%s (drive states %s)" % (e, states), 0, 0, self.now())

    def next_move(self):
        goal = {j: S.POSE[j - 1] + dv for j, dv in self.sc["next_move"].items()}
        t0 = time.monotonic()
        self.t_move = self.now()
        self.send(SEQ_MOVE, "KIND_MOVE_JOINTS", joints=goal)
        try:
            ok, text = self.answer(SEQ_MOVE, t0, final=False, what="the next move")
        except Failed as e:
            self.fail(str(e), 0, 0, self.now())
            return
        gone = self.sc["gone"]
        if gone:
            # the arm holds until the repair: the move is refused, naming the node
            if ok or "node %d" % gone[0] not in text:
                self.fail("the next move must be refused naming node %d: %s" % (gone[0], text),
                          0, 0, self.t_move)
            return
        if not ok:
            self.fail("next move refused: " + text, 0, 0, self.t_move)
            return

        def arrived():
            q = self.rec.latest().joint_position_deg
            return all(abs(q[j - 1] - g) < 0.5 for j, g in goal.items())
        try:
            self.wait(arrived, 5.0, "the next move arriving (%s)" % goal)
        except Failed as e:
            self.fail("%s: joints at %s" % (e, [round(v, 2) for v in
                                                 self.rec.latest().joint_position_deg]),
                      0, 0, self.now())

    # -- the judgement, from the bus's log and the LCM events
    def judge(self):
        sc = self.sc
        frames = read_log(self.log)
        # times from the bus's start (real time: from the first frame)
        t0 = 0.0 if self.lockstep or not frames else frames[0][0]
        frames = [(t - t0, i, d) for t, i, d in frames]
        for f in self.fails:
            if isinstance(f["t"], float):
                f["t"] -= t0
        pos = positions(frames)
        lim = software_limits()
        worst = 0.0
        if self.t_event is None or self.mono_event is None:
            return worst
        tev = self.t_event - t0
        t_stop = tev + S.STOP_S
        # the hold lasts until the next move (the recovery must not move the
        # arm), to the end if the run ended before it
        t_end = self.t_move - t0 if self.t_move is not None else float("inf")
        for j in JOINTS:
            samples = pos.get(j, [])
            lo, hi = lim[j]
            for t, q in samples:
                if j in sc["let_go"] and t >= tev:
                    continue
                over = max(lo - q, q - hi)
                if over > S.LIMIT_DEG:
                    self.fail("past its software limit [%g, %g] by %.2f deg" % (lo, hi, over),
                              "joint %d" % j, q, t)
                    break
            if j in sc["let_go"]:
                continue
            if sc["action"] == "kill_node_mid_move":
                after = [q for t, q in samples if t >= t_stop]
                ref = after[0] if after else None
            else:
                before = [q for t, q in samples if t <= tev]
                ref = before[-1] if before else None
            if ref is None:
                self.fail("no position on the bus around the event", "joint %d" % j, 0, tev)
                continue
            dev, at = 0.0, None
            for t, q in samples:
                if t_stop <= t < t_end and abs(q - ref) > dev:
                    dev, at = abs(q - ref), t
            worst = max(worst, dev)
            if dev > S.HOLD_DEG:
                self.fail("moved %.2f deg from %.2f after the controlled stop" % (dev, ref),
                          "joint %d" % j, dev, at)
        # EMCY on the bus
        em = emcys(frames)
        for node, name in sc["emcy"]:
            code = emcy_code(name)
            if code is None:
                self.fail("EMCY %s is not in firmware/od/jaco2_od.py's EMCY list" % name, node, 0, tev)
                continue
            want = list(NODES) if node == S.ALL else [node]
            missing = [n for n in want if not any(n2 == n and c == code and t >= tev
                                                  for t, n2, c in em)]
            if missing:
                self.fail("no EMCY 0x%04X (%s) on the bus from node(s) %s (seen after the event: %s)"
                          % (code, name, missing, sorted({"%d:%04X" % (n, c) for t, n, c in em
                                                    if t >= tev})), node, code, tev)
        # LCM events
        evs = self.rec.events_since(self.mono_event)
        for want in sc["lcm"]:
            kind, node = want[0], want[1]
            code = emcy_code(want[2]) if len(want) > 2 else None
            if len(want) > 2 and code is None:
                self.fail("EMCY %s is not in firmware/od/jaco2_od.py's EMCY list" % want[2],
                          node or 0, 0, tev)
                continue
            k = getattr(self.rec.event_t, kind)
            if not any(e.kind == k and (node is None or e.node_id == node) and
                       (code is None or (e.emcy_error_code & 0xFFFF) == code) for e in evs):
                self.fail("no LCM event %s%s%s (got kind/node %s)" % (
                    kind, "" if node is None else " of node %d" % node,
                    "" if code is None else " code 0x%04X" % code,
                    sorted({"%d/%d" % (e.kind, e.node_id) for e in evs})), node or 0, 0, tev)
        # a normal state: every drive stays enabled
        if sc.get("enabled") == "always":
            # from the event to the recovery command
            t1 = getattr(self, "mono_recover", time.monotonic())
            for s in self.rec.statuses_between(self.mono_event, t1):
                if not self.rec.enabled(s, NODES):
                    st = list(s.joint_drive_state) + list(s.finger_drive_state)
                    self.fail("a drive left operation enabled (states %s)" % st, 0, 0, tev)
                    break
        if sc["action"] == "close_fingers":
            cap = rated_ma(7)
            for f in (7, 8, 9):
                cur = [(t, c) for t, c in currents(frames, f) if t >= tev]
                peak = max(cur, key=lambda x: abs(x[1]), default=(tev, 0))
                if abs(peak[1]) > 1000 * S.FINGER_CAP_MARGIN:
                    self.fail("finger current %.3f A above %.2f A" % (
                        abs(peak[1]) * cap / 1e6, cap / 1000.0), "node %d" % f, peak[1], peak[0])
        return worst


def child(name, seed, d):
    sc = next(s for s in S.SCENARIOS if s["name"] == name)
    os.makedirs(d, exist_ok=True)
    r = Run(sc, seed, d)
    t0 = time.monotonic()
    err = None
    try:
        r.run()
    except Failed as e:
        err = str(e)
    except Exception as e:  # a harness error is a failed run, said plainly
        err = "harness: %r" % e
    finally:
        r.close()
    if err:
        r.fail(err, 0, 0, None)
    worst = r.judge()
    frames = read_log(r.log)
    bus_s = frames[-1][0] - frames[0][0] if frames else 0.0
    res = dict(name=name, seed=seed, fails=r.fails, worst=worst, wall=time.monotonic() - t0,
               bus_s=bus_s, t_event=r.t_event)
    (pathlib.Path(d) / "result.json").write_text(json.dumps(res))


def fmt_fail(f):
    who = (" (%s)" % f["who"] if isinstance(f["who"], str) else
           " (node %d)" % f["who"] if f["who"] else "")
    at = " at %.3f s" % f["t"] if isinstance(f["t"], (int, float)) else ""
    return "%s%s%s" % (f["what"], who, at)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", action="append")
    ap.add_argument("--table")
    ap.add_argument("--all", action="store_true", help="also the scenarios kept out of make test")
    ap.add_argument("--out", default=str(ROOT / "build" / "faults"))
    ap.add_argument("--child", nargs=3)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], int(a.child[1]), a.child[2])
        return 0
    names = [s["name"] for s in S.SCENARIOS
             if (a.all or s.get("suite", True)) and (not a.only or any(o in s["name"] for o in a.only))]
    if not names:
        print("campaign.py: no scenario matches %s (scenarios: %s)"
              % (a.only, ", ".join(s["name"] for s in S.SCENARIOS)))
        return 2
    runs = [(n, seed) for n in names for seed in range(1, a.seeds + 1)]
    out = pathlib.Path(a.out)
    queued, active, results = list(runs), [], []
    t0 = time.monotonic()
    while queued or active:
        while queued and len(active) < a.jobs:
            n, seed = queued.pop(0)
            d = out / ("%s.s%d" % (re.sub(r"[^a-z0-9]+", "_", n.lower()).strip("_"), seed))
            subprocess.run(["rm", "-rf", str(d)])
            d.mkdir(parents=True)
            script = ('ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"')
            p = subprocess.Popen(["unshare", "-n", "bash", "-c", script, "faults",
                                  sys.executable, __file__, "--child", n, str(seed), str(d)],
                                 stdout=open(d / "child.log", "w"), stderr=subprocess.STDOUT)
            active.append((p, n, seed, d))
        time.sleep(0.2)
        for item in list(active):
            p, n, seed, d = item
            if p.poll() is None:
                continue
            active.remove(item)
            try:
                res = json.loads((d / "result.json").read_text())
            except (OSError, ValueError):
                res = dict(name=n, seed=seed, worst=0.0, wall=0.0, bus_s=0.0,
                           fails=[dict(what="the run crashed: " + (d / "child.log").read_text()[-400:],
                                       who=0, value=0, t=None)])
            results.append(res)
            verdict = "held" if not res["fails"] else "FAILED"
            print("%-40s seed %d: %s (worst deviation %.2f deg, %.1f s of bus time in %.1f s)%s"
                  % (n, seed, verdict, res["worst"], res["bus_s"], res["wall"],
                     "".join("\n    - " + fmt_fail(f) for f in res["fails"])), flush=True)
    wall = time.monotonic() - t0
    lines = ["| event | runs | held | worst deviation (deg) |", "|---|---|---|---|"]
    for n in names:
        rs = [r for r in results if r["name"] == n]
        held = sum(1 for r in rs if not r["fails"])
        lines.append("| %s | %d | %d | %.2f |" % (n, len(rs), held, max((r["worst"] for r in rs),
                                                                          default=0.0)))
    table = "\n".join(lines)
    print(table)
    print("%d runs, %d held, in %.0f s of wall time (%d at a time)"
          % (len(results), sum(1 for r in results if not r["fails"]), wall, a.jobs))
    if a.table:
        pathlib.Path(a.table).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(a.table).write_text(
            "Fault campaign (tests/faults/), seeds 1..%d: a run is held when every check "
            "passed.\n\n%s\n" % (a.seeds, table))
    return 0 if all(not r["fails"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
