"""The fault campaign (docs/safety.md): each scenario of tests/faults/scenarios.py
driven through the real binaries -- build/bin/jaco2-sim (the nine nodes with
the arm's physics: in lockstep in one process with the bus, a process per node
where a scenario kills one or brings its own bus) on the simulated bus, the host daemon
`jaco2 telemetry --accept-commands` (--clock lockstep where the scenario is
lockstep), LCM in a network namespace of its own (ttl=0), the jaco2 command
line -- and judged from the bus's candump log (TPDO1 positions: the
encoders' truth, decoded with the master's PDO map, docs/host.md) and from
the LCM events.

  campaign.py --seeds N [--bringup N] [--load N [--burners B]] [--jobs J]
              [--only NAME] [--table FILE] [--out DIR]

runs every scenario at seeds 1..N (each run in `unshare -n`, J at a time),
then the bring-ups at 5 % frame loss and the fault-free real-time runs under
CPU load (scenarios.py, BRINGUP and LOAD), prints one line per run (what
failed: joint, deviation, time), the table (event, runs, held, worst
deviation) and a line for each of the two measurements; exit 1 if a run
failed (the bring-ups: if fewer than BRINGUP_NEED_PCT % held).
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
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"
sys.path.insert(0, str(ROOT / "firmware" / "od"))
sys.path.insert(0, str(ROOT / "tests" / "faults"))
sys.path.insert(0, str(ROOT / "tests" / "telemetry"))

import scenarios as S  # noqa: E402
# the LCM recorder, the command builder and the status predicates the
# telemetry suites use (LCM on lo, ttl=0: each run in its own namespace)
from telem_support import (URL, Recorder, arm_status_t, command_t, drive_states,  # noqa: E402
                           enabled, event_t)
from telem_support import command as lcm_command  # noqa: E402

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
    raw client of its wire protocol (firmware/can/simbus_proto.h): the bus carries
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
        self.t_reset = None
        self.fixed_time = any("{T}" in a for a in sc.get("sim_args", []))
        self.t_move = None
        self.mono_event = None
        self.bus_event = None     # bus time the LCM events are taken from (fixed-time events)
        self.rec = Recorder()
        self.ctl_sk = None        # bus_ctl()'s control connection to the bus

    # -- time
    def now(self):
        """Bus time in seconds (lockstep: virtual; real time: CLOCK_REALTIME)."""
        if not self.lockstep:
            return time.time()
        reply = self.bus_ctl("time")
        m = re.search(r"time_ns (\d+)", reply)
        if not m:
            raise Failed("jaco2-bus ctl time: %s" % reply)
        return int(m.group(1)) / 1e9

    def bus_ctl(self, command):
        """`jaco2-bus ctl PATH COMMAND` on one control connection kept open
        (firmware/can/simbus_proto.h): its reply's text. A poll every 20 ms
        that started a program each time took a good part of a core from the
        simulation it waits for, and in lockstep the bus ran on meanwhile."""
        import socket
        import struct
        hdr = struct.Struct("=BBHIQII")  # type flags len epoch time_ns from pad
        try:
            if self.ctl_sk is None:
                sk = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
                sk.settimeout(10)
                sk.connect(str(self.bus))
                hello = struct.pack("=IIII32s", 1, 1, 0, 0, b"faults-ctl")  # role: control
                sk.send(hdr.pack(1, 0, len(hello), 0, 0, 0, 0) + hello)
                sk.recv(9000)  # the welcome
                self.ctl_sk = sk
            text = command.encode()
            self.ctl_sk.send(hdr.pack(6, 0, len(text), 0, 0, 0, 0) + text)  # SBP_CTL
            while True:
                msg = self.ctl_sk.recv(9000)
                if not msg:
                    raise OSError("the bus closed the control connection")
                if msg[0] in (7, 8):  # SBP_REPLY, SBP_ERROR
                    return ("" if msg[0] == 7 else "error: ") + \
                        msg[hdr.size:].decode(errors="replace")
        except OSError as e:
            if self.ctl_sk is not None:
                self.ctl_sk.close()
                self.ctl_sk = None
            return "error: %s" % e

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
    def sim_nice(self):
        """In jaco2-sim's process before it starts (its nodes inherit it)."""

    def start(self):
        sim_bin = BIN / "jaco2-sim"
        if not self.lockstep and (ROOT / "build/opt/bin/jaco2-sim").exists():
            sim_bin = ROOT / "build/opt/bin/jaco2-sim"
        t_ev = "%g" % (S.EVENT_S + self.sc.get("event_after_s", 0.0))
        extra = [a.replace("{T}", t_ev) for a in self.sc.get("sim_args", [])]
        # The arm starts at its reset pose, where gravity has no moment on any
        # joint: its drives boot unpowered, and at a loaded pose it would fall
        # until the bring-up enables them. The daemon then moves it to POSE.
        args = [str(sim_bin), "-b", "sim:%s" % self.bus, "-s", str(self.seed)]
        if self.lockstep:
            args += ["-c", "lockstep", "-H", "1", "-u", "60"]
        # In lockstep the nine nodes and the bus run in one process (the same
        # frames as a process per node, byte for byte: the suites sim_scenarios
        # and faults check it; about four times less CPU) unless the scenario
        # needs a process per node (node_processes: it kills one) or brings a
        # bus of its own. (The event times are read before each action: a
        # one-process bus runs on fast while the campaign waits for a reply.)
        self.one_process = (self.lockstep and self.sc.get("bus_args") is None
                            and not self.sc.get("node_processes"))
        if self.one_process:
            args += ["--one-process"]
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
                                    stderr=subprocess.STDOUT, env=ENV, preexec_fn=self.sim_nice)
        self.procs.append(self.sim)
        for _ in range(200):
            if self.bus.exists():
                break
            self.check_alive()
            time.sleep(0.05)
        self.pids = None
        want = 1 if self.one_process else 9
        for _ in range(200):
            for line in self.tail("sim.log", 100000).split("\n")[:-1]:  # whole lines only
                if "nine nodes" in line and ", pids " in line:
                    self.pids = [int(x) for x in line.split(", pids ", 1)[1].split()]
                elif "nine nodes" in line and "in one process with the bus, pid " in line:
                    self.pids = [int(line.rsplit("pid ", 1)[1])]
            if self.pids and len(self.pids) == want:
                break
            self.check_alive()
            time.sleep(0.05)
        if not self.pids or len(self.pids) != want:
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
            return s is not None and enabled(s, nodes)
        self.wait(up, bus_s, what)

    def close(self):
        self.rec.stop = True
        if self.ctl_sk is not None:
            self.ctl_sk.close()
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
        # the time before the cut: in lockstep the bus runs on while the
        # campaign asks (a loaded machine took 0.66 s of bus time)
        self.t_event = self.now()
        self.ctl("cut", "host")
        self.wait_bus(self.t_event + 1.0)
        self.ctl("uncut", "host")

    def act_freeze_host(self):
        self.daemon.send_signal(signal.SIGSTOP)
        self.t_event = self.now()
        time.sleep(1.0)
        self.daemon.send_signal(signal.SIGCONT)

    def act_kill_host(self, sig=signal.SIGKILL):
        # the bus time before the signal: once the host has gone, lockstep no
        # longer waits on it and the bus (its nodes in one process) runs
        # seconds ahead before a reply to "time" comes back
        self.t_event = self.now()
        self.daemon.send_signal(sig)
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
        if self.one_process:
            raise Failed("the scenario kills a node's process: it needs node_processes=True")
        os.kill(self.pids[0], signal.SIGKILL)
        self.t_event = self.now()

    def act_move_then_wait(self):
        # the move, then the fault jaco2-sim injects event_after_s later
        s = self.rec.latest()
        self.send(SEQ_OTHER, "KIND_MOVE_JOINTS",
                  joints={j: s.joint_position_deg[j - 1] + d for j, d in S.MID_MOVE.items()})
        self.t_event = S.EVENT_S + self.sc["event_after_s"]
        self.wait_bus(self.t_event)

    def act_txerr(self):
        # a node's transmitter fails from the event to the recovery: every
        # attempt of it a bit error, so it goes bus-off again and again
        self.t_event = self.now()
        self.ctl("txerr", "node%d" % S.TXERR_NODE, str(self.sc.get("txerr_pct", 100)))

    def act_stuck(self):
        # a node's transceiver stuck dominant from the event to the recovery
        self.t_event = self.now()
        self.ctl("stuck", "node%d" % S.STUCK_NODE)

    def act_babble(self):
        # a node's controller floods the bus back to back from the event to the recovery
        self.t_event = self.now()
        self.ctl("babble", "node%d" % S.BABBLE_NODE, "100000", "0x%03X" % S.BABBLE_ID)

    def act_lower_current_cap(self):
        # 0x6073 (per mille of 0x6075) of joint 2 lowered below what its load needs
        self.t_event = self.now()
        sdo_write(self.bus, 2, 0x6073, 0, S.LOWERED_CAP_PERMILLE, 2)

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
        reply = self.bus_ctl(" ".join(cmd))
        if reply.startswith("error"):
            raise Failed("jaco2-bus ctl %s: %s" % (" ".join(cmd), reply))

    def send(self, seq, kind, **kw):
        self.rec.publish(lcm_command(seq, getattr(command_t, kind), **kw))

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
            if sc.get("err_behaviour") is not None:
                # the failing node's NMT state on a communication error
                sdo_write(self.bus, S.TXERR_NODE, 0x1029, 1, sc["err_behaviour"], 1)
            t_up = self.now()
            if self.fixed_time:
                if t_up >= S.EVENT_S - 0.4:
                    raise Failed("bring-up and the move to the pose ended at %.2f s, too late "
                                 "for the event at %.2f s" % (t_up, S.EVENT_S))
                # LCM events are taken from a little before the event on, by
                # the master's clock (the bus's time): the campaign, not a
                # lockstep participant, may see the bus there late (a loaded
                # machine), after the event's first LCM events came in
                self.bus_event = S.EVENT_S - 0.3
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
            op = arm_status_t.NMT_OPERATIONAL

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
        et = event_t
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
        if self.sc["action"] == "txerr":
            self.ctl("txerr", "node%d" % S.TXERR_NODE, "0")
            if self.sc.get("nmt_after") is not None:
                # the node recovers from bus-off by itself and tells its state
                self.wait_bus(self.t_recover + S.NMT_AFTER_S)
        self.t_reset = self.now()
        if self.sc["action"] == "stuck":
            self.ctl("unstuck", "node%d" % S.STUCK_NODE)
        if self.sc["action"] == "babble":
            self.ctl("babble", "node%d" % S.BABBLE_NODE, "0")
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
                states = drive_states(st)
                qsa = arm_status_t.DRIVE_STATE_QUICK_STOP_ACTIVE
                return all(states[n - 1] == qsa for n in NODES if n not in gone)
            try:
                self.wait(holding, 5.0, "every other drive holding after the failed recovery")
            except Failed as e:
                st = self.rec.latest()
                states = drive_states(st) if st else []
                self.fail("%s (drive states %s)" % (e, states), 0, 0, self.now())
            return
        if not ok:
            self.fail("recovery refused or failed: " + text, 0, 0, self.t_recover)
        try:
            self.wait_up("every drive back after the recovery", bus_s=5.0)
        except Failed as e:
            s = self.rec.latest()
            states = drive_states(s) if s else []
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
            if sc["action"] in ("kill_node_mid_move", "move_then_wait"):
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
        if sc["action"] == "move_then_wait":
            # the fault came during the move: each joint of it was moving then
            for j in S.MID_MOVE:
                near = [q for t, q in pos.get(j, []) if tev - 0.2 <= t <= tev]
                moved = abs(near[-1] - near[0]) if len(near) > 1 else 0.0
                if moved < S.MOVING_DEG:
                    self.fail("not moving at the event: %.2f deg in the 0.2 s before it (the move "
                              "came late?)" % moved, "joint %d" % j, moved, tev)
                # ... and a joint held stopped there, short of the move's end
                goal = S.POSE[j - 1] + S.MID_MOVE[j]
                stop = [q for t, q in pos.get(j, []) if t >= t_stop][:1]
                if j not in sc["let_go"] and stop and abs(stop[0] - goal) < 5.0:
                    self.fail("went on to the move's end (%.2f deg, goal %.2f) instead of stopping"
                              % (stop[0], goal), "joint %d" % j, stop[0], t_stop)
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
        if sc.get("err_behaviour") is not None or sc.get("nmt_after") is not None:
            self.judge_comm_error(frames, tev, t0)
        # LCM events
        evs = (self.rec.events_from_clock(self.bus_event) if self.bus_event is not None and
               self.lockstep else self.rec.events_since(self.mono_event))
        for want in sc["lcm"]:
            kind, node = want[0], want[1]
            code = emcy_code(want[2]) if len(want) > 2 else None
            if len(want) > 2 and code is None:
                self.fail("EMCY %s is not in firmware/od/jaco2_od.py's EMCY list" % want[2],
                          node or 0, 0, tev)
                continue
            k = getattr(event_t, kind)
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
                if not enabled(s, NODES):
                    st = drive_states(s)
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

    def judge_comm_error(self, frames, tev, t0):
        """txerr with 0x1029: the write accepted before the event; once the fault
        is gone, the failing node's heartbeat tells the state 0x1029 sub 1 asks
        for, and where it still sends TPDOs (operational) its drive is powered."""
        sc, n = self.sc, S.TXERR_NODE
        v = sc.get("err_behaviour")
        if v is not None:
            want = bytes([0x60, 0x29, 0x10, 0x01])
            answers = [d for t, cid, d in frames if cid == 0x580 + n and t < tev and len(d) == 8
                       and d[1:4] == want[1:4]]
            if not any(d[0] == 0x60 for d in answers):
                self.fail("0x1029 sub 1 = %d not accepted before the event (answers %s)"
                          % (v, [d.hex() for d in answers]), "node %d" % n, v, tev)
        want_state = sc.get("nmt_after")
        if want_state is None or self.t_recover is None or self.t_reset is None:
            return
        t1, t2 = self.t_recover - t0, self.t_reset - t0
        states = [(t, d[0]) for t, cid, d in frames if cid == 0x700 + n and len(d) == 1 and t1 <= t < t2]
        if not states or any(st != want_state for t, st in states):
            self.fail("heartbeat after the bus-off: NMT state 0x%02X wanted, got %s"
                      % (want_state, sorted({"0x%02X" % st for t, st in states}) or "none"),
                      "node %d" % n, want_state, t1)
        if want_state == 0x05:
            sws = [(t, int.from_bytes(d[0:2], "little")) for t, cid, d in frames
                   if cid == 0x180 + n and len(d) == 7 and t1 <= t < t2]
            # operation enabled (0x0027) or quick stop active (0x0007) under mask 0x006F
            limp = [(t, sw) for t, sw in sws if (sw & 0x6F) not in (0x27, 0x07)]
            if not sws or limp:
                self.fail("not powered after the bus-off (statuswords %s)"
                          % ([("%.2f" % t, "0x%04X" % sw) for t, sw in (limp or sws)[:4]] or "none"),
                          "node %d" % n, 0, t1)


def enabled_from(frames, t0):
    """The bus time from which every node's TPDO1 statusword (bytes 0-1) reads
    "operation enabled" (0x0027 under mask 0x006F), after t0; None if never."""
    state = {}
    for t, cid, d in frames:
        n = cid - 0x180
        if 1 <= n <= 9 and len(d) == 7:
            state[n] = (int.from_bytes(d[0:2], "little") & 0x6F) == 0x27
            if t >= t0 and len(state) == 9 and all(state.values()):
                return t
    return None


def gaps(times):
    """The longest interval between consecutive times, 0 if fewer than two."""
    return max((b - a for a, b in zip(times, times[1:])), default=0.0)


class BringupRun(Run):
    """S.BRINGUP: the daemon's bring-up at 5 % frame loss, timed."""

    def run(self):
        self.start()
        self.t_daemon = self.now()
        self.mono_event = time.monotonic()
        self.start_daemon("")

        def done():
            return any(e.kind == event_t.KIND_INFO and "bring-up done" in e.text
                       for e in self.rec.events_since(self.mono_event))
        self.wait(done, S.BRINGUP_S, "the daemon's 'bring-up done' event")
        self.wait_up("all nine drives operation enabled", bus_s=2.0)

    def judge(self):
        frames = read_log(self.log)
        t_up = enabled_from(frames, getattr(self, "t_daemon", 0.0))
        evs = self.rec.events_since(self.mono_event) if self.mono_event else []
        failed = [e.text for e in evs if e.kind == event_t.KIND_INFO and
                  e.text.startswith("bring-up failed")]
        self.figures = dict(bringup_s=None if t_up is None or self.fails else
                            t_up - self.t_daemon, tries=len(failed) + 1, why=failed[:3])
        return 0.0


def emcy_class(code):
    """The class ("fault", "limit", "comm") of an EMCY code in the OD source's
    EMCY list, None if it is not there."""
    import jaco2_od as od
    return next((e[3] for e in od.EMCY if e[1] == code), None)


class LoadRun(Run):
    """S.LOAD: fault-free runs in real time on a loaded machine. What a late
    host causes by design is counted, not failed: the nodes' comm-class EMCY
    (command timeout 0x8A00 after 5 SYNC periods without a target, ...), the
    limit-class ones (a late target held at the speed cap, 0x8400) and the
    master's hold when it stalled during a move (docs/safety.md, "host
    frozen"), after which the run recovers and goes on. A false "node lost",
    a fault, a fault-class EMCY, a drive without power or a joint moving
    while it holds fails the run."""

    recoveries = 0

    def sim_nice(self):
        # The simulated hardware (the bus and the nine nodes) does not share
        # the host's CPU on a real arm: it runs at S.LOAD_SIM_NICE where that
        # is allowed, the host daemon beside the busy loops at normal priority.
        try:
            os.nice(S.LOAD_SIM_NICE)
        except OSError:
            pass

    def run(self):
        self.start()
        self.mono_event = time.monotonic()
        self.start_daemon("")
        self.wait_up("bring-up (every drive operation enabled)", bus_s=30.0)
        self.mono_up = time.monotonic()
        self.retried(self.to_pose)
        self.t_event = self.now()   # the hold starts
        self.wait_bus(self.t_event + S.LOAD_HOLD_S)
        self.t_hold_end = self.now()  # (a move retried after a hold does not count)
        self.retried(self.next_move)

    def retried(self, move):
        """move(); once more after the recovery if the master held the arm
        meanwhile (it stalled during the move)."""
        m0, n = time.monotonic(), len(self.fails)
        try:
            move()
        except Failed:
            if not self.recover_if_held(m0):
                raise
            move()
            return
        if len(self.fails) > n and self.recover_if_held(m0):
            del self.fails[n:]
            move()

    def recover_if_held(self, since):
        if not any(e.kind == event_t.KIND_QUICK_STOP for e in self.rec.events_since(since)):
            return False
        self.recoveries += 1
        t0 = time.monotonic()
        self.send(SEQ_RECOVER, "KIND_FAULT_RESET")
        ok, text = self.answer(SEQ_RECOVER, t0, final=True, what="the recovery after a hold")
        if not ok:
            raise Failed("the recovery after the master's hold failed: " + text)
        self.wait_up("every drive back after the recovery", bus_s=5.0)
        return True

    def close(self):
        # what the daemon says once it is told to end (its quick stop on the
        # way out) is not part of the run
        self.mono_end = time.monotonic()
        super().close()

    def judge(self):
        frames = read_log(self.log)
        evs = self.rec.events_between(self.mono_event, self.mono_end) if self.mono_event else []

        def count(kind):
            return [e for e in evs if e.kind == kind]
        lost, holds = count(event_t.KIND_NODE_LOST), count(event_t.KIND_QUICK_STOP)
        faults, em = count(event_t.KIND_FAULT), count(event_t.KIND_EMCY)
        stalls = [e for e in evs if e.kind == event_t.KIND_INFO and "stalled" in e.text]
        codes = collections.Counter("0x%04X" % (e.emcy_error_code & 0xFFFF) for e in em)
        bad_em = [e for e in em if emcy_class(e.emcy_error_code & 0xFFFF) in ("fault", None)]
        for what, es in (("false node lost", lost), ("fault", faults), ("EMCY of a fault", bad_em)):
            for e in es[:3]:
                self.fail("%s: %s" % (what, e.text), e.node_id, 0, None)
        # every drive powered (operation enabled, or holding in quick stop
        # active) from the bring-up to the end of the move
        powered = (arm_status_t.DRIVE_STATE_OPERATION_ENABLED,
                   arm_status_t.DRIVE_STATE_QUICK_STOP_ACTIVE)
        mono_up = getattr(self, "mono_up", None)
        if mono_up is not None:
            for st in self.rec.statuses_between(mono_up, self.mono_end):
                if any(x not in powered for x in drive_states(st)):
                    self.fail("a drive without power (states %s)" % drive_states(st), 0, 0, None)
                    break
        # the SYNC gaps: on the bus, and as the host stamped its statuses
        bus_gap = gaps([t for t, cid, _d in frames if cid == 0x080])
        ss = self.rec.statuses_between(0.0, self.mono_end)
        host_gap, missed = 0.0, 0
        for a, b in zip(ss, ss[1:]):
            if b.sync_count == a.sync_count + 1:
                host_gap = max(host_gap, (b.utime - a.utime) / 1e6)
            elif b.sync_count > a.sync_count + 1:
                missed += int(b.sync_count - a.sync_count - 1)
        # the hold: no joint more than HOLD_DEG from where it stood when it began
        worst = 0.0
        if self.t_event is not None:
            t_end = getattr(self, "t_hold_end", float("inf"))
            for j, samples in positions(frames).items():
                if j not in JOINTS:
                    continue
                before = [q for t, q in samples if t <= self.t_event]
                if not before:
                    continue
                dev = max((abs(q - before[-1]) for t, q in samples
                           if self.t_event <= t < t_end), default=0.0)
                worst = max(worst, dev)
                if dev > S.HOLD_DEG:
                    self.fail("moved %.2f deg while holding" % dev, "joint %d" % j, dev, None)
        self.figures = dict(node_lost=len(lost), holds=len(holds), recoveries=self.recoveries,
                            faults=len(faults), emcy=dict(codes), stalls=len(stalls),
                            bus_sync_gap_s=bus_gap, host_sync_gap_s=host_gap,
                            statuses_missed=missed, stall_texts=[e.text for e in stalls[:3]],
                            hold_texts=[e.text for e in holds[:3]])
        return worst


MODES = {"bringup": (S.BRINGUP, BringupRun), "load": (S.LOAD, LoadRun)}


def child(name, seed, d):
    kind = Run
    sc = next((s for s in S.SCENARIOS if s["name"] == name), None)
    for msc, mkind in MODES.values():
        if msc["name"] == name:
            sc, kind = msc, mkind
    os.makedirs(d, exist_ok=True)
    r = kind(sc, seed, d)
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
               bus_s=bus_s, t_event=r.t_event, figures=getattr(r, "figures", {}))
    (pathlib.Path(d) / "result.json").write_text(json.dumps(res))


def fmt_fail(f):
    who = (" (%s)" % f["who"] if isinstance(f["who"], str) else
           " (node %d)" % f["who"] if f["who"] else "")
    at = " at %.3f s" % f["t"] if isinstance(f["t"], (int, float)) else ""
    return "%s%s%s" % (f["what"], who, at)


def pct(values, q):
    """The q-quantile (0..1) of values, nearest rank; None if empty."""
    v = sorted(values)
    return v[min(len(v) - 1, int(q * len(v)))] if v else None


def bringup_line(rs):
    ok = [r for r in rs if not r["fails"]]
    first = [r for r in ok if r["figures"].get("tries") == 1]
    ts = [r["figures"]["bringup_s"] for r in ok if r["figures"].get("bringup_s") is not None]
    need = -(-S.BRINGUP_NEED_PCT * len(rs) // 100)
    return ("bring-up at 5 %% loss: %d of %d (%d at the first attempt; %d needed), time to "
            "bring-up p50 %.2f s, max %.2f s (bus time, lockstep)"
            % (len(ok), len(rs), len(first), need, pct(ts, 0.5) or 0.0, max(ts, default=0.0)))


def load_line(rs, burners, jobs, nice):
    f = [r["figures"] for r in rs]

    def total(k):
        return sum(x.get(k, 0) for x in f)

    def worst(k):
        return max((x.get(k, 0.0) for x in f), default=0.0) * 1000
    codes = collections.Counter()
    for x in f:
        codes.update({c: 1 for c in x.get("emcy", {})})
    em = ", ".join("%s in %d" % (c, n) for c, n in sorted(codes.items())) or "none"
    return ("fault-free under load (real time, %d busy loops, %d runs at a time, the simulated "
            "hardware at nice %d): %d runs, %d held, %d false node-lost (%d events); worst SYNC gap %.0f ms on the bus (%.0f ms in the "
            "host's status, %d statuses not received); %d host stalls, %d holds of the arm "
            "(a stall during a move); runs with EMCY: %s; worst deviation %.2f deg"
            % (burners, jobs, nice, len(rs), sum(1 for r in rs if not r["fails"]),
               sum(1 for x in f if x.get("node_lost")), total("node_lost"),
               worst("bus_sync_gap_s"), worst("host_sync_gap_s"), total("statuses_missed"),
               total("stalls"), total("holds"), em,
               max((r["worst"] for r in rs), default=0.0)))


def write_table(path, parts):
    """The table file: the parts of this run (campaign, bringup, load) are
    kept in PATH.parts/ and the file is all of them, in that order, so that
    a run of one part leaves the others' last figures in place."""
    path = pathlib.Path(path)
    pdir = path.parent / (path.name + ".parts")
    pdir.mkdir(parents=True, exist_ok=True)
    for k, text in parts.items():
        (pdir / (k + ".md")).write_text(text + "\n")
    text = [(pdir / (k + ".md")).read_text() for k in ("campaign", "bringup", "load")
            if (pdir / (k + ".md")).exists()]
    path.write_text("\n".join(text))


def burn():
    """One busy loop at normal priority (ended by the caller, by its pid)."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3, help="seeds 1..N of every scenario (0: none)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", action="append")
    ap.add_argument("--table")
    ap.add_argument("--all", action="store_true", help="also the scenarios kept out of make test")
    ap.add_argument("--bringup", type=int, default=0, metavar="N",
                    help="N bring-ups at 5 %% frame loss (seeds 1..N)")
    ap.add_argument("--load", type=int, default=0, metavar="N",
                    help="N fault-free real-time runs under CPU load")
    ap.add_argument("--burners", type=int, default=S.LOAD_BURNERS,
                    help="busy loops beside the --load runs")
    ap.add_argument("--out", default=str(ROOT / "build" / "faults"))
    ap.add_argument("--child", nargs=3)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], int(a.child[1]), a.child[2])
        return 0
    names = [s["name"] for s in S.SCENARIOS
             if (a.all or s.get("suite", True)) and (not a.only or any(o in s["name"] for o in a.only))]
    if a.seeds > 0 and not names:
        print("campaign.py: no scenario matches %s (scenarios: %s)"
              % (a.only, ", ".join(s["name"] for s in S.SCENARIOS)))
        return 2
    runs = [(n, seed) for n in names for seed in range(1, a.seeds + 1)]
    runs += [(S.BRINGUP["name"], seed) for seed in range(1, a.bringup + 1)]
    runs += [(S.LOAD["name"], seed) for seed in range(1, a.load + 1)]
    if not runs:
        print("campaign.py: nothing to run (--seeds 0 and no --bringup or --load)")
        return 2
    out = pathlib.Path(a.out)
    queued, active, results, burners = list(runs), [], [], []
    t0 = time.monotonic()
    try:
        while queued or active:
            while queued and len(active) < a.jobs:
                n, seed = queued.pop(0)
                if n == S.LOAD["name"] and not burners:
                    burners = [burn() for _ in range(a.burners)]
                d = out / ("%s.s%d" % (re.sub(r"[^a-z0-9]+", "_", n.lower()).strip("_"), seed))
                subprocess.run(["rm", "-rf", str(d)])
                d.mkdir(parents=True)
                # its own network namespace (tests/tools/netns.sh)
                netns = pathlib.Path(__file__).resolve().parents[1] / "tools" / "netns.sh"
                script = '. "$0" && netns_run "$@"'
                p = subprocess.Popen(["bash", "-c", script, str(netns),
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
                    res = dict(name=n, seed=seed, worst=0.0, wall=0.0, bus_s=0.0, figures={},
                               fails=[dict(what="the run crashed: " +
                                           (d / "child.log").read_text()[-400:],
                                           who=0, value=0, t=None)])
                results.append(res)
                verdict = "held" if not res["fails"] else "FAILED"
                fig = res.get("figures") or {}
                extra = ""
                if fig.get("bringup_s") is not None:
                    extra = ", up in %.2f s, %d tries" % (fig["bringup_s"], fig["tries"])
                elif "bus_sync_gap_s" in fig:
                    extra = ", longest SYNC gap %.0f ms, %d stalls, %d holds, EMCY %s" % (
                        fig["bus_sync_gap_s"] * 1000, fig["stalls"], fig["holds"],
                        fig["emcy"] or "none")
                print("%-40s seed %d: %s (worst deviation %.2f deg, %.1f s of bus time in %.1f s%s)%s"
                      % (n, seed, verdict, res["worst"], res["bus_s"], res["wall"], extra,
                         "".join("\n    - " + fmt_fail(f) for f in res["fails"])), flush=True)
    finally:
        for b in burners:
            b.kill()
            b.wait()
    wall = time.monotonic() - t0
    parts = {}
    if names and a.seeds > 0:
        lines = ["| event | runs | held | worst deviation (deg) |", "|---|---|---|---|"]
        for n in names:
            rs = [r for r in results if r["name"] == n]
            held = sum(1 for r in rs if not r["fails"])
            lines.append("| %s | %d | %d | %.2f |" % (n, len(rs), held, max((r["worst"] for r in rs),
                                                                              default=0.0)))
        parts["campaign"] = ("Fault campaign (tests/faults/), seeds 1..%d: a run is held when "
                             "every check passed.\n\n%s\n" % (a.seeds, "\n".join(lines)))
    if a.bringup:
        parts["bringup"] = bringup_line([r for r in results if r["name"] == S.BRINGUP["name"]])
    if a.load:
        parts["load"] = load_line([r for r in results if r["name"] == S.LOAD["name"]],
                                  a.burners, a.jobs, S.LOAD_SIM_NICE)
    for text in parts.values():
        print(text)
    print("%d runs, %d held, in %.0f s of wall time (%d at a time)"
          % (len(results), sum(1 for r in results if not r["fails"]), wall, a.jobs))
    if a.table:
        write_table(a.table, parts)
    ok = all(not r["fails"] for r in results if r["name"] != S.BRINGUP["name"])
    brs = [r for r in results if r["name"] == S.BRINGUP["name"]]
    # the bring-ups: the Done when's share, not every one (a run that fails is listed above)
    if brs and 100 * sum(1 for r in brs if not r["fails"]) < S.BRINGUP_NEED_PCT * len(brs):
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
