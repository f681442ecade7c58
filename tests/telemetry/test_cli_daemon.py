"""The `jaco2` command line beside a running daemon (docs/telemetry.md,
"Commands while a daemon runs"): jaco2-sim (nine node processes with the
arm's physics) on the simulated bus with a candump log, the daemon
`jaco2 telemetry --accept-commands`, an LCM recorder, and `jaco2 joint ...`,
`jaco2 recover`, `jaco2 status` run beside them as an operator would.

Asserted: the command goes through the daemon (its answers carry the
command's seq), the bus sees no second master (no NMT frame after the
daemon's bring-up, one bring-up), the joint arrives, a target out of range is
refused naming the range, a malformed message is refused, `jaco2 recover`
re-enables a stopped arm, a daemon without --accept-commands is named and
refused without the bus being touched, and the line `make run` prints for
commanding the arm works as printed.

Run by tests/telemetry/run.sh --cli in a network namespace of its own (lo,
the multicast route, LCM ttl=0). Every wait is on a condition, with room for
a loaded machine. The tests run in file order on one arm.
"""
import json
import os
import pathlib
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from telem_support import (BIN, ROOT, URL, Recorder, all_enabled, command,  # noqa: E402
                           command_channel_file, tail_of)
from jaco2 import arm_status_t, command_t, event_t  # noqa: E402

BUS = os.environ.get("TELEM_BUS", "")
SIM = os.environ.get("TELEM_SIM", "")
ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=0")
JACO2 = str(BIN / "jaco2")
NMT = re.compile(r" 000#")


def jaco2(*args, timeout=180):
    """Runs `jaco2 ARGS` as an operator does (the default LCM URL is the
    suite's); returns (exit status, stdout, stderr)."""
    p = subprocess.run([JACO2, *args], capture_output=True, text=True, timeout=timeout, env=ENV)
    return p.returncode, p.stdout, p.stderr


def answers(stdout):
    return [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]


class Arm:
    def __init__(self, rec, tmp):
        self.rec = rec
        self.tmp = tmp
        self.buslog = os.path.join(tmp, "bus.log")
        self.sim = subprocess.Popen([SIM, "--bus", BUS, "--log", self.buslog],
                                    stdout=open(os.path.join(tmp, "sim.log"), "w"),
                                    stderr=subprocess.STDOUT, env=ENV)
        self.daemon = None
        self.start_daemon(accept=True)

    def start_daemon(self, accept):
        # timeouts with room for a loaded machine: a false "node lost" is not this suite's subject
        args = [JACO2, "telemetry", "--bus", BUS, "--lcm-url", URL,
                "--heartbeat-timeout", "2000", "--host-watch", "3000"]
        if accept:
            args.append("--accept-commands")
        self.daemon_log = os.path.join(self.tmp, "telemetry-%s.log" % ("accept" if accept else "off"))
        t0 = time.monotonic()
        self.daemon = subprocess.Popen(args, stdout=open(self.daemon_log, "w"),
                                       stderr=subprocess.STDOUT, env=ENV)
        pid = self.daemon.pid
        up = self.rec.wait_for(lambda: (lambda s: all_enabled(s) and s.host_pid == pid)(self.rec.latest()), 90)
        if not up:
            pytest.fail("the daemon did not bring the arm up:\n" + self.log())
        # the rated values are read just after the bring-up: then it is quiet
        self.rec.wait_for(lambda: any("rated current" in e.text for e in self.rec.events_since(t0)), 20)

    def stop_daemon(self):
        if self.daemon and self.daemon.poll() is None:
            self.daemon.send_signal(signal.SIGTERM)
            self.daemon.wait(30)

    def log(self):
        return tail_of(self.daemon_log)

    def nmt_frames(self):
        with open(self.buslog) as f:
            return sum(1 for line in f if NMT.search(line))

    def bring_ups(self):
        return sum(1 for e in self.rec.events_since(0)
                   if e.kind == event_t.KIND_INFO and "bring-up done" in e.text)

    def close(self):
        self.stop_daemon()
        if self.sim.poll() is None:
            self.sim.send_signal(signal.SIGTERM)  # it stops its nodes and its bus
            try:
                self.sim.wait(20)
            except subprocess.TimeoutExpired:
                self.sim.kill()
                self.sim.wait()


@pytest.fixture(scope="module")
def arm():
    assert BUS.startswith("sim:") and SIM, "run through tests/telemetry/run.sh --cli"
    rec = Recorder()
    tmp = tempfile.mkdtemp(prefix="cli_daemon.")
    a = Arm(rec, tmp)
    yield a
    a.close()
    rec.stop = True


def joint_deg(rec, j):
    return rec.latest().joint_position_deg[j - 1]


def test_joint_goes_through_the_daemon_never_a_second_master(arm):
    rec = arm.rec
    assert arm.bring_ups() == 1
    nmt0 = arm.nmt_frames()
    assert nmt0 > 0, "the bus log shows no bring-up"
    t0 = time.monotonic()
    rc, out, err = jaco2("joint", "2", "150")
    assert rc == 0, (rc, out, err)
    assert "sent to the daemon `jaco2 telemetry` (pid %d" % arm.daemon.pid in err, err
    got = answers(out)
    assert [a["event"] for a in got][:1] == ["accepted"] and got[-1]["event"] == "done", out
    seq = got[0]["command_seq"]
    assert seq > 0 and all(a["command_seq"] == seq for a in got if a["event"] in ("accepted", "done"))
    # the daemon's own events carry the seq: accepted, then done
    kinds = [e.kind for e in rec.events_since(t0) if e.command_seq == seq]
    assert kinds == [event_t.KIND_ACCEPTED, event_t.KIND_DONE], kinds
    assert rec.wait_for(lambda: abs(joint_deg(rec, 2) - 150.0) <= 0.5, 20), joint_deg(rec, 2)
    # the same bus named explicitly: still through the daemon
    rc, out, err = jaco2("joint", "2", "160", "--bus", BUS)
    assert rc == 0 and "sent to the daemon" in err, (rc, out, err)
    assert rec.wait_for(lambda: abs(joint_deg(rec, 2) - 160.0) <= 0.5, 20), joint_deg(rec, 2)
    # --no-wait: back once accepted; the daemon finishes the move
    rc, out, err = jaco2("move", "180", "170", "180", "180", "180", "180", "--no-wait")
    assert rc == 0 and [a["event"] for a in answers(out)] == ["accepted"], (rc, out, err)
    assert rec.wait_for(lambda: abs(joint_deg(rec, 2) - 170.0) <= 0.5, 20), joint_deg(rec, 2)
    # nobody else reset the nodes: no NMT frame since the bring-up, one bring-up
    assert arm.nmt_frames() == nmt0
    assert arm.bring_ups() == 1
    assert arm.daemon.poll() is None
    assert all_enabled(rec.latest())


def test_speed_goes_through_the_daemon(arm):
    """--speed F is the move's own: the daemon moves at F of every cap (the
    joint's speed about F x 48 deg/s, well below the daemon's default)."""
    rec = arm.rec
    start = joint_deg(rec, 4)
    goal = start + 40.0 if start < 250.0 else start - 40.0
    t0 = time.monotonic()
    rc, out, err = jaco2("joint", "4", "%g" % goal, "--speed", "0.25")
    assert rc == 0 and "sent to the daemon" in err, (rc, out, err)
    assert [a["event"] for a in answers(out)][-1] == "done", out
    assert rec.wait_for(lambda: abs(joint_deg(rec, 4) - goal) <= 0.5, 20), joint_deg(rec, 4)
    cap = rec.latest().joint_speed_cap_deg_s[3]
    # The mean speed over the move, from the daemon's own time stamps (utime):
    # one sampled velocity can spike on a loaded machine (a node process late),
    # the time the move takes cannot run faster than its plan.
    moving = [s for s in rec.statuses_since(t0)
              if abs(s.joint_position_deg[3] - start) > 1.0 and abs(s.joint_position_deg[3] - goal) > 1.0]
    assert len(moving) >= 2, len(moving)
    mean = abs(moving[-1].joint_position_deg[3] - moving[0].joint_position_deg[3]) / (
        (moving[-1].utime - moving[0].utime) * 1e-6)
    # a quarter of the cap at most (its ramps make the mean less); far below 0.95 x cap
    assert 0.1 * cap < mean <= 0.3 * cap, "mean %.2f deg/s with cap %.2f" % (mean, cap)
    # a fraction past (0, 1] is refused before anything is sent
    rc, out, err = jaco2("joint", "4", "%g" % start, "--speed", "1.5")
    assert rc == 1 and "--speed '1.5': expected (0, 1]" in err, (rc, out, err)
    assert arm.daemon.poll() is None and all_enabled(rec.latest())


def test_out_of_range_and_malformed_commands_are_refused_by_name(arm):
    rec = arm.rec
    before = joint_deg(rec, 2)
    t0 = time.monotonic()
    rc, out, err = jaco2("joint", "2", "320")
    assert rc == 2, (rc, out, err)
    assert "refused" in err and "joint 2 target 320 deg is outside [50, 310] deg" in err, err
    got = answers(out)
    assert [a["event"] for a in got] == ["refused"], out
    seq = got[0]["command_seq"]
    # the recorder hears it too (its own subscriber: a moment later, maybe)
    ev = rec.wait_for(lambda: [e for e in rec.events_since(t0) if e.command_seq == seq], 10)
    assert [e.kind for e in ev] == [event_t.KIND_REFUSED] and "[50, 310]" in ev[0].text
    # a message that is no command_t: refused with a reason, the daemon carries on
    t1 = time.monotonic()
    rec.lc.publish(rec.command_channel(), b"\x01\x02not a command")
    bad = rec.wait_for(lambda: [e for e in rec.events_since(t1) if e.kind == event_t.KIND_REFUSED], 10)
    assert bad and "is not a jaco2.command_t" in bad[0].text, [e.text for e in rec.events_since(t1)]
    assert abs(joint_deg(rec, 2) - before) < 0.5
    assert arm.daemon.poll() is None and all_enabled(rec.latest())


def test_recover_through_the_daemon(arm):
    rec = arm.rec
    t0 = time.monotonic()
    # a stop without a run id (0) is taken: stopping is always safe (issue 14)
    rec.publish(command(301, command_t.KIND_STOP), stamp=False)
    done = rec.wait_for(lambda: [e for e in rec.events_since(t0)
                                 if e.command_seq == 301 and e.kind == event_t.KIND_DONE], 10)
    assert done, [e.text for e in rec.events_since(t0)]
    assert rec.wait_for(lambda: not all_enabled(rec.latest()), 10)
    # a fault reset from any sender on the well-known channel is refused, by
    # name, and re-enables nothing: commands go on the run's own channel,
    # named in a file of the daemon's user only (issue 14)
    path = command_channel_file(rec.latest().host_pid)
    assert os.stat(path).st_mode & 0o777 == 0o600, oct(os.stat(path).st_mode)
    assert os.stat(os.path.dirname(path)).st_mode & 0o777 == 0o700
    t1 = time.monotonic()
    rec.lc.publish("JACO2_COMMAND", command(302, command_t.KIND_FAULT_RESET).encode())
    ref = rec.wait_for(lambda: [e for e in rec.events_since(t1) if e.command_seq == 302], 10)
    assert [e.kind for e in ref] == [event_t.KIND_REFUSED], [e.text for e in ref]
    assert "on JACO2_COMMAND" in ref[0].text and "run's own channel, named in %s" % path in ref[0].text, \
        ref[0].text
    # on the run's own channel, a fault reset without this run's id is refused too:
    # none (0), another run's (a tool of another run, an older run's log played back)
    run = rec.latest().run_id
    t2 = time.monotonic()
    rec.publish(command(303, command_t.KIND_FAULT_RESET), stamp=False)
    c = command(304, command_t.KIND_FAULT_RESET)
    c.run_id = run ^ 0x5A5A
    rec.publish(c, stamp=False)

    def both():
        d = {e.command_seq: e for e in rec.events_since(t2) if e.command_seq in (303, 304)}
        return d if len(d) == 2 else None
    ref = rec.wait_for(both, 10)
    assert ref and {e.kind for e in ref.values()} == {event_t.KIND_REFUSED}, ref
    assert "carries no run id (0), and only a stop may come without one" in ref[303].text, ref[303].text
    assert ("it is for run %016x, and this daemon is run %016x" % ((run ^ 0x5A5A) & (2**64 - 1), run & (2**64 - 1))
            in ref[304].text), ref[304].text
    assert all(e.run_id == run for e in ref.values())
    time.sleep(2)
    assert not all_enabled(rec.latest()), "a fault reset on JACO2_COMMAND or of another run re-enabled the arm"
    # a stopped arm refuses a move, and says why
    rc, out, err = jaco2("joint", "2", "150")
    assert rc == 2 and "not running" in err, (rc, out, err)
    rc, out, err = jaco2("recover")
    assert rc == 0, (rc, out, err)
    got = answers(out)
    mine = [a["event"] for a in got if a["command_seq"] == got[0]["command_seq"]]
    assert mine == ["accepted", "done"], out
    assert rec.wait_for(lambda: all_enabled(rec.latest()), 20)
    # that recover sent again as it was (an LCM log of this run played back): refused
    sent = [c for c in rec.commands if c.seq == got[0]["command_seq"]]
    assert len(sent) == 1 and sent[0].run_id == run, [(c.seq, c.run_id) for c in rec.commands]
    t3 = time.monotonic()
    rec.lc.publish(rec.command_channel(), sent[0].encode())
    again = rec.wait_for(lambda: [e for e in rec.events_since(t3) if e.command_seq == sent[0].seq], 10)
    assert [e.kind for e in again] == [event_t.KIND_REFUSED] and "not after the last recover" in again[0].text, \
        [e.text for e in again]
    # and the arm takes the next command
    rc, out, err = jaco2("joint", "2", "150")
    assert rc == 0, (rc, out, err)
    assert rec.wait_for(lambda: abs(joint_deg(rec, 2) - 150.0) <= 0.5, 20), joint_deg(rec, 2)
    assert arm.daemon.poll() is None


def test_a_daemon_without_accept_commands_is_named_and_the_bus_untouched(arm):
    rec = arm.rec
    arm.stop_daemon()
    arm.start_daemon(accept=False)
    pid = arm.daemon.pid
    assert rec.latest().host_accepts_commands is False
    nmt0 = arm.nmt_frames()
    rc, out, err = jaco2("joint", "2", "150")
    assert rc == 2, (rc, out, err)
    assert "pid %d" % pid in err and "--accept-commands" in err and "not touched" in err, err
    assert out == ""
    # read-only: the status comes through it all the same
    rc, out, err = jaco2("status")
    assert rc == 0, (rc, out, err)
    st = json.loads(out)
    assert st["daemon"]["pid"] == pid and st["daemon"]["accepts_commands"] is False
    assert len(st["status"]) == 9 and [n["node"] for n in st["status"]] == list(range(1, 10))
    assert all(n["nmt"] in ("operational", "lost", "pre-operational", "stopped", "boot-up")
               for n in st["status"]), st
    assert 0 <= st["drives_enabled"] <= 9
    assert arm.nmt_frames() == nmt0
    assert arm.daemon.poll() is None


def test_make_run_prints_a_command_that_works(arm):
    arm.close()  # one daemon on this LCM at a time
    log = os.path.join(arm.tmp, "run.log")
    # the daemon's timeouts as the fixture's: a false "node lost" on a loaded
    # machine is not this test's subject
    env = dict(ENV, RUN_TELEMETRY_ARGS="--heartbeat-timeout 2000 --host-watch 3000",
               RUN_DIR=os.path.join(arm.tmp, "run"))  # its run folder: not in build/runs
    run = subprocess.Popen([sys.executable, "-c", "import os, signal, sys\n"
                            "signal.signal(signal.SIGINT, signal.SIG_DFL)\nos.setsid()\n"
                            "os.execv(sys.argv[1], sys.argv[1:])",
                            str(ROOT / "host" / "scripts" / "run.sh"), "--plain"],
                           stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env,
                           stdin=subprocess.DEVNULL)
    try:
        end = time.monotonic() + 120
        text = ""
        while time.monotonic() < end and run.poll() is None:
            text = pathlib.Path(log).read_text()
            if re.search(r"^status sync=.* enabled=9/9 ", text, re.M):
                break
            time.sleep(0.2)
        m = re.search(r"^  commands +from another terminal of this machine: (.+)$", text, re.M)
        assert m, "no command line printed:\n" + text[-2000:]
        assert re.search(r"^status sync=.* enabled=9/9 ", text, re.M), text[-2000:]
        argv = shlex.split(m.group(1))
        p = subprocess.run(argv, capture_output=True, text=True, timeout=180, env=ENV)
        assert p.returncode == 0 and "sent to the daemon" in p.stderr, (argv, p.returncode, p.stdout, p.stderr)
        assert answers(p.stdout)[-1]["event"] == "done", p.stdout
    finally:
        run.send_signal(signal.SIGINT)
        run.wait(30)
    assert "nothing left running" in pathlib.Path(log).read_text()
