"""End to end: nine jaco2-node processes on a bus, the host daemon
`jaco2 telemetry --accept-commands` bringing them up, and an LCM subscriber
in Python (the generated types) decoding every channel: JACO2_STATUS,
JACO2_EVENT and JACO2_COMMAND.

Run by tests/telemetry/run.sh, which gives it a bus (TELEM_BUS: socketcan:vcan0
or sim:PATH, the simulated bus then already running) and a network namespace of
its own with the multicast route LCM needs. TELEM_SLOW=1 (the qemu route:
everything emulated) gives the timeouts more room.

The tests run in file order on one arm; the last one kills a node.
"""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcmtypes" / "python"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from jaco2 import arm_status_t, command_t, event_t  # noqa: E402
from telem_support import URL, Recorder, all_enabled, command, tail_of  # noqa: E402
sys.path.insert(0, str(ROOT / "firmware" / "od"))
import jaco2_arm as spec  # noqa: E402

BUS = os.environ.get("TELEM_BUS", "socketcan:vcan0")
# TELEM_SIM=PATH: the arm is jaco2-sim at PATH (nine node processes with the
# arm's physics, which starts its own jaco2-bus for a sim: BUS); else nine
# jaco2-node processes (minimal plant).
SIM = os.environ.get("TELEM_SIM")
SLOW = os.environ.get("TELEM_SLOW") == "1"
T = 3.0 if SLOW else 1.0  # time scale of every wait

# The nodes' factory caps (firmware/od/jaco2_arm.py, docs/arm.md).
SEED_SPEED_CAP_DEG_S = [spec.SPEED_CAP_MDEG_S[spec.kind_of(n)] / 1000.0 for n in spec.JOINTS]
SEED_FINGER_CAP_MM_S = float(spec.SEED_FINGER_MAX_MM_S)
SEED_RATED_A = [spec.CURRENT_CAP_MA[spec.kind_of(n)] / 1000.0 for n in spec.NODES]


class SimNode:
    """One node process of jaco2-sim (its child, not ours): signal it by pid,
    wait until jaco2-sim has reaped it."""

    def __init__(self, pid):
        self.pid = pid

    def send_signal(self, sig):
        os.kill(self.pid, sig)

    def _gone(self):
        try:
            with open("/proc/%d/stat" % self.pid) as f:
                return f.read().split(") ", 1)[1].startswith("Z")
        except (OSError, IndexError):
            return True

    def poll(self):
        return 0 if self._gone() else None

    def wait(self, timeout=10.0):
        end = time.monotonic() + timeout
        while not self._gone():
            if time.monotonic() > end:
                raise subprocess.TimeoutExpired("node %d" % self.pid, timeout)
            time.sleep(0.02)
        return 0


class System:
    def __init__(self, rec, tmp):
        self.rec = rec
        self.tmp = tmp
        self.nodes = {}
        self.sim = None
        self.daemon = None
        self.t_start = time.monotonic()
        env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0")
        if SIM:
            sim_log = os.path.join(tmp, "sim.log")
            self.sim = subprocess.Popen([SIM, "--bus", BUS], stdout=open(sim_log, "w"),
                                        stderr=subprocess.STDOUT, env=env)
            # "jaco2-sim: nine nodes on BUS (...), pids P1 ... P9"
            end = time.monotonic() + 20 * T
            pids = None
            while pids is None and time.monotonic() < end and self.sim.poll() is None:
                for line in pathlib.Path(sim_log).read_text().splitlines():
                    if line.startswith("jaco2-sim: nine nodes") and ", pids " in line:
                        pids = [int(x) for x in line.split(", pids ", 1)[1].split()]
                time.sleep(0.05)
            assert pids and len(pids) == 9, "jaco2-sim did not start nine nodes:\n" + \
                pathlib.Path(sim_log).read_text()
            self.nodes = {nid: SimNode(pid) for nid, pid in zip(range(1, 10), pids)}
        else:
            for nid in range(1, 10):
                log = open(os.path.join(tmp, "node%d.log" % nid), "w")
                self.nodes[nid] = subprocess.Popen(
                    [str(BIN / "jaco2-node"), "--bus", BUS, "--id", str(nid)],
                    stdout=log, stderr=subprocess.STDOUT, env=env)
        time.sleep(0.3 * T)
        args = [str(BIN / "jaco2"), "telemetry", "--bus", BUS, "--accept-commands", "--lcm-url", URL]
        if SLOW:
            args += ["--sdo-timeout", "2000", "--heartbeat-timeout", "5000", "--host-watch", "10000"]
        self.daemon_log = os.path.join(tmp, "telemetry.log")
        self.daemon = subprocess.Popen(args, stdout=open(self.daemon_log, "w"),
                                       stderr=subprocess.STDOUT, env=env)

    def log(self):
        return tail_of(self.daemon_log)

    def close(self):
        # jaco2-sim stops its own nodes
        procs = ([self.sim] if self.sim else list(self.nodes.values())) + \
            ([self.daemon] if self.daemon else [])
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.monotonic() + 5
        for p in procs:
            try:
                p.wait(max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def arm():
    rec = Recorder()  # listening before anything starts: every event is seen
    # logs where they survive the run (the vcan runner's writable directory)
    tmp = tempfile.mkdtemp(prefix="telem_e2e.", dir=os.environ.get("VCAN_OUT") or None)
    sysm = System(rec, tmp)
    ok = rec.wait_for(lambda: all_enabled(rec.latest()), 60 * T)
    if not ok:
        sysm.close()
        rec.stop = True
        pytest.fail("the arm did not come up (nine drives operation enabled) on %s:\n%s"
                    % (BUS, sysm.log()))
    # the daemon reads the rated values after the bring-up
    rec.wait_for(lambda: any("rated current" in e.text for e in rec.events_since(0)), 10 * T)
    yield sysm
    sysm.close()
    rec.stop = True


def test_status_every_cycle_all_fields(arm):
    rec = arm.rec
    t0 = time.monotonic()
    if SLOW:
        # the emulated guest keeps far less than real time, and how much less depends on the
        # machine's load: wait for 20 statuses (up to 30 s) instead of judging a rate
        span = 30.0
        rec.wait_for(lambda: len(rec.statuses_since(t0)) >= 20, span)
    else:
        span = 1.0
        time.sleep(span)  # 100 Hz: at least 60 in one second
    got = rec.statuses_since(t0)
    assert len(got) >= (20 if SLOW else 60), "only %d JACO2_STATUS in %.1f s" % (len(got), span)
    counts = [s.sync_count for s in got]
    assert all(b > a for a, b in zip(counts, counts[1:])), "sync_count not increasing"
    times = [s.utime for s in got]
    assert all(b > a for a, b in zip(times, times[1:]))
    assert abs(times[-1] / 1e6 - time.time()) < 5.0, "utime is not wall-clock microseconds"
    s = got[-1]
    assert s.cycle_period_us == 10000
    assert list(s.node_nmt_state) == [arm_status_t.NMT_OPERATIONAL] * 9
    assert all(0 <= a < 1000 for a in s.node_heartbeat_age_ms), list(s.node_heartbeat_age_ms)
    # every node's PDOs come every cycle here; its CAN controller error active, no bus-off
    assert all(0 <= a < 1000000 for a in s.node_pdo_age_us), list(s.node_pdo_age_us)
    assert list(s.node_can_state) == [arm_status_t.CAN_STATE_ERROR_ACTIVE] * 9
    assert list(s.node_bus_off_count) == [0] * 9
    # one run id, not 0, in every status of the run
    assert s.run_id != 0 and {x.run_id for x in got} == {s.run_id}
    for j in range(6):
        assert s.joint_speed_cap_deg_s[j] == pytest.approx(SEED_SPEED_CAP_DEG_S[j], abs=1e-9)
        assert s.joint_current_cap_A[j] == pytest.approx(SEED_RATED_A[j], abs=1e-9)  # cold: no derating
        assert 0.0 < s.joint_temperature_degC[j] < 80.0
        assert abs(s.joint_position_deg[j] - 180.0) < 20.0
        assert abs(s.joint_current_A[j]) <= s.joint_current_cap_A[j] + 1e-9
        assert s.joint_fault_code[j] == 0
        assert s.joint_active_limits[j] & arm_status_t.LIMIT_THERMAL == 0
        assert all(math.isfinite(v) for v in s.joint_accel_m_s2[j])
        g = math.sqrt(sum(v * v for v in s.joint_accel_expected_m_s2[j]))
        assert g == pytest.approx(9.80665, abs=1e-6), "expected accelerometer reading is not g at rest"
        assert math.isfinite(s.joint_gravity_torque_Nm[j])
        assert (s.joint_statusword[j] & 0xFFFF) & 0x6F == 0x27  # CiA 402: operation enabled
    for f in range(3):
        # 0x6080 is whole rpm of the finger motor: within 0.1 % of the seed's 30 mm/s
        assert s.finger_speed_cap_mm_s[f] == pytest.approx(SEED_FINGER_CAP_MM_S, rel=1e-3)
        assert s.finger_current_cap_A[f] == pytest.approx(SEED_RATED_A[6 + f], abs=1e-9)
        assert -0.5 < s.finger_position_mm[f] < 19.0
        assert s.finger_fault_code[f] == 0
    assert 0.0 < s.bus_load_percent < 100.0
    assert got[-1].bus_frames_rx > got[0].bus_frames_rx
    assert got[-1].bus_frames_tx > got[0].bus_frames_tx
    q = s.ee_quaternion_xyzw
    assert math.sqrt(sum(v * v for v in q)) == pytest.approx(1.0, abs=1e-12)
    assert q[3] >= 0.0


def test_events_from_the_bring_up(arm):
    evs = arm.rec.events_since(0)
    booted = {e.node_id for e in evs if e.kind == event_t.KIND_NODE_RESET}
    assert booted == set(range(1, 10)), "boot-up events of nodes %s" % sorted(booted)
    assert any(e.kind == event_t.KIND_INFO and e.node_id == 0 and "bring-up done" in e.text for e in evs)
    run = arm.rec.latest().run_id
    for e in evs:
        assert e.run_id == run, (e.run_id, run, e.text)   # the events carry the run's id
        assert e.text and all(32 <= ord(ch) < 127 for ch in e.text), repr(e.text)
        assert 0 <= e.node_id <= 9
        assert len(e.emcy_data) == 5


def fk(q_deg):
    out = subprocess.run([str(BIN / "jaco2"), "fk", "--deg"] + ["%.17g" % v for v in q_deg],
                         capture_output=True, text=True, check=True,
                         env=dict(os.environ, ASAN_OPTIONS="detect_leaks=0"))
    return json.loads(out.stdout)


def test_pose_matches_jaco2_fk_of_the_published_joints(arm):
    checked = 0
    seen = set()
    for s in reversed(arm.rec.statuses_since(0)):
        key = tuple(round(v, 6) for v in s.joint_position_deg)
        if key in seen:
            continue
        seen.add(key)
        d = fk(list(s.joint_position_deg))
        for a, b in zip(s.ee_position_m, d["position_m"]):
            assert a == pytest.approx(b, abs=1e-9)
        for a, b in zip(s.ee_quaternion_xyzw, d["quaternion_xyzw"]):
            assert a == pytest.approx(b, abs=1e-9)
        checked += 1
        if checked == 3:
            break
    assert checked >= 1


def test_move_command_over_lcm_within_caps(arm):
    rec = arm.rec
    start = rec.latest()
    # 4 deg on joint 1 and 30 deg on joint 4: alone, joint 1 would arrive about
    # 0.7 s before joint 4; planned together, they arrive together
    goal = {1: start.joint_position_deg[0] - 4.0, 4: start.joint_position_deg[3] + 30.0}
    t0 = time.monotonic()
    rec.publish(command(101, command_t.KIND_MOVE_JOINTS, joints=goal, fingers=None))
    acc = rec.wait_for(lambda: [e for e in rec.events_since(t0)
                                if e.command_seq == 101 and e.kind == event_t.KIND_ACCEPTED], 5 * T)
    assert acc, "no acceptance of command 101: %s" % [e.text for e in rec.events_since(t0)]
    assert any(c.seq == 101 for c in rec.commands), "JACO2_COMMAND not decoded"

    def arrived():
        s = rec.latest()
        return all(abs(s.joint_position_deg[j - 1] - g) < 0.5 for j, g in goal.items()) and \
            all(abs(v) < 0.5 for v in s.joint_velocity_deg_s)
    assert rec.wait_for(arrived, 20 * T), "joints at %s, goal %s" % (list(rec.latest().joint_position_deg), goal)
    during = rec.statuses_since(t0)
    # Within the caps: the speed of the published positions over windows of
    # 0.5 s (the nodes' own velocity estimate, joint_velocity_deg_s, is a
    # difference over one control tick and jitters on a loaded machine).
    for j in range(6):
        cap = during[-1].joint_speed_cap_deg_s[j]
        k = 0
        for i, a in enumerate(during):
            while k < len(during) and during[k].utime - a.utime < 500000:
                k += 1
            if k >= len(during):
                break
            b = during[k]
            v = abs(b.joint_position_deg[j] - a.joint_position_deg[j]) / ((b.utime - a.utime) * 1e-6)
            assert v <= cap * 1.1 + 0.5, "joint %d at %.1f deg/s over 0.5 s, cap %.1f" % (j + 1, v, cap)
        assert all(math.isfinite(s.joint_velocity_deg_s[j]) for s in during)
    # the move ends together: each joint's first arrival within 0.3 deg of its goal
    arrival = {}
    for s_ in during:
        for j, g in goal.items():
            if j not in arrival and abs(s_.joint_position_deg[j - 1] - g) < 0.3:
                arrival[j] = s_.utime
    assert set(arrival) == set(goal), arrival
    print("arrival difference %.3f s" % ((arrival[1] - arrival[4]) * 1e-6))
    if not SLOW:  # under qemu the minimal nodes lag by more than the margin
        assert abs(arrival[1] - arrival[4]) < 250000, \
            "joint 1 arrived %.2f s after joint 4" % ((arrival[1] - arrival[4]) * 1e-6)
    # the other joints held
    end = rec.latest()
    for j in (2, 3, 5, 6):
        assert abs(end.joint_position_deg[j - 1] - start.joint_position_deg[j - 1]) < 0.5


def test_out_of_range_command_refused_with_reason(arm):
    rec = arm.rec
    before = rec.latest().joint_position_deg[1]
    t0 = time.monotonic()
    rec.publish(command(202, command_t.KIND_MOVE_JOINTS, joints={2: 20.0}))
    ref = rec.wait_for(lambda: [e for e in rec.events_since(t0) if e.kind == event_t.KIND_REFUSED], 5 * T)
    assert ref, "no refusal"
    e = ref[0]
    assert e.command_seq == 202
    assert "joint 2" in e.text and "20" in e.text and "[50, 310]" in e.text, e.text
    time.sleep(0.3 * T)
    assert abs(rec.latest().joint_position_deg[1] - before) < 0.2
    # a bad speed fraction and an unknown kind too
    t1 = time.monotonic()
    rec.publish(command(203, command_t.KIND_MOVE_JOINTS, joints={1: 180.0}, speed=1.5))
    rec.publish(command(204, 99))
    got = rec.wait_for(lambda: {e.command_seq for e in rec.events_since(t1)
                                if e.kind == event_t.KIND_REFUSED} >= {203, 204}, 5 * T)
    assert got, [e.text for e in rec.events_since(t1)]
    texts = {e.command_seq: e.text for e in rec.events_since(t1) if e.kind == event_t.KIND_REFUSED}
    assert "speed_fraction" in texts[203]
    assert "unknown kind" in texts[204]


def test_killed_node_quick_stops_the_rest_and_is_named(arm):
    rec = arm.rec
    victim = 3
    t0 = time.monotonic()
    arm.nodes[victim].send_signal(signal.SIGKILL)
    arm.nodes[victim].wait()
    lost = rec.wait_for(lambda: [e for e in rec.events_since(t0)
                                 if e.kind == event_t.KIND_NODE_LOST and e.node_id == victim], 5 * T)
    assert lost, "no NODE_LOST event for node %d: %s" % (victim, [e.text for e in rec.events_since(t0)])
    assert "node 3" in lost[0].text and "joint 3" in lost[0].text
    qs = rec.wait_for(lambda: [e for e in rec.events_since(t0) if e.kind == event_t.KIND_QUICK_STOP], 2 * T)
    assert qs and qs[0].node_id == victim and "node 3" in qs[0].text, [e.text for e in rec.events_since(t0)]
    others_stopped = rec.wait_for(lambda: all(
        d != arm_status_t.DRIVE_STATE_OPERATION_ENABLED
        for i, d in enumerate(list(rec.latest().joint_drive_state) + list(rec.latest().finger_drive_state))
        if i != victim - 1), 3 * T)
    s = rec.latest()
    assert others_stopped, "drives still enabled: %s %s" % (list(s.joint_drive_state), list(s.finger_drive_state))
    assert s.node_nmt_state[victim - 1] == arm_status_t.NMT_LOST
    assert s.joint_drive_state[victim - 1] == arm_status_t.DRIVE_STATE_UNKNOWN
