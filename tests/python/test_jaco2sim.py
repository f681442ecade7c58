"""The jaco2sim interface: frames both ways against the C clients, filters,
python-can's logger and player, python-canopen's SDO, and its answers to bad
input."""
from __future__ import annotations

import os
import pty
import re
import select
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import List, Tuple

import can
import canopen
import pytest
from canopen.sdo import SdoAbortedError

import jaco2_arm as arm  # noqa: E402  the arm's numbers (firmware/od, on sys.path)
import jaco2_od  # noqa: E402  the SDO abort codes
from conftest import BIN, EDS_DIR, PYTHON, ROOT, Bus, wait_for_client

ABORT = {name: code for name, code, *_ in jaco2_od.SDO_ABORTS}
ANY = dict(interface="jaco2sim")

FRAMES = [
    can.Message(arbitration_id=0x123, data=bytes.fromhex("DEADBEEF"), is_extended_id=False),
    can.Message(arbitration_id=0x1ABCDEF, data=b"\x01\x02", is_extended_id=True),
    can.Message(arbitration_id=0x7FF, is_remote_frame=True, dlc=3, is_extended_id=False),
    can.Message(arbitration_id=0x042, data=bytes(range(12)), is_fd=True, bitrate_switch=True,
                is_extended_id=False),
    can.Message(arbitration_id=0x1F00042, data=bytes(range(64)), is_fd=True,
                error_state_indicator=True, is_extended_id=True),
    can.Message(arbitration_id=0x321, data=b"", is_fd=True, is_extended_id=False),
]
# the same frames in the bus's candump log (firmware/can/canlog.c writes it)
LOGGED = ["123#DEADBEEF", "01ABCDEF#0102", "7FF#R3",
          "042##1" + bytes(range(12)).hex().upper(),
          "01F00042##2" + bytes(range(64)).hex().upper(), "321##0"]


def recv_n(bus: can.BusABC, n: int, timeout: float = 5.0) -> List[can.Message]:
    out: List[can.Message] = []
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        msg = bus.recv(0.2)
        if msg is not None:
            out.append(msg)
    return out


def same_frame(a: can.Message, b: can.Message) -> bool:
    return (a.arbitration_id, a.is_extended_id, a.is_remote_frame, a.is_fd, a.bitrate_switch,
            a.error_state_indicator, a.dlc, bytes(a.data)) == \
           (b.arbitration_id, b.is_extended_id, b.is_remote_frame, b.is_fd, b.bitrate_switch,
            b.error_state_indicator, b.dlc, bytes(b.data))


TEST_IDS = [{"can_id": m.arbitration_id, "can_mask": 0x1FFFFFFF, "extended": m.is_extended_id}
            for m in FRAMES]


# ---- (a) frames -----------------------------------------------------------------------
def test_classic_and_fd_frames_between_two_clients(fd_bus: Bus) -> None:
    with can.Bus(channel=fd_bus.path, **ANY) as tx, \
            can.Bus(channel=f"sim:{fd_bus.path}", can_filters=TEST_IDS, **ANY) as rx:
        assert tx.protocol == can.CanProtocol.CAN_FD
        t0 = time.time()
        for m in FRAMES:
            tx.send(m)
        got = recv_n(rx, len(FRAMES))
    assert len(got) == len(FRAMES)
    for sent, came in zip(FRAMES, got):
        assert same_frame(sent, came), f"{sent} came as {came}"
        assert came.is_rx and t0 - 1 < came.timestamp < time.time() + 1  # the bus's wall clock
    assert [g.timestamp for g in got] == sorted(g.timestamp for g in got)
    # the bus itself read them so: its candump log, written by the C library
    logged = [line.split()[2] for line in fd_bus.log_lines()]
    for text in LOGGED:
        assert text in logged


def test_frames_through_the_c_bridge(fd_bus: Bus) -> None:
    """The C client (jaco2-bus-bridge) takes our frames off one bus and puts
    them on another: both sides of the encoding against canbus.c."""
    other = Bus("-D", "5000000")
    bridge = subprocess.Popen([str(BIN / "jaco2-bus-bridge"), "-1", f"sim:{fd_bus.path}",
                               f"sim:{other.path}"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE)
    try:
        wait_for_client(other, "bridge")
        with can.Bus(channel=fd_bus.path, **ANY) as tx, \
                can.Bus(channel=other.path, can_filters=TEST_IDS, **ANY) as rx:
            time.sleep(0.2)  # the bridge's side on fd_bus too
            for m in FRAMES:
                tx.send(m)
            got = recv_n(rx, len(FRAMES))
        assert [str(m.arbitration_id) for m in got] == [str(m.arbitration_id) for m in FRAMES]
        for sent, came in zip(FRAMES, got):
            assert same_frame(sent, came), f"{sent} came as {came}"
    finally:
        bridge.send_signal(signal.SIGTERM)
        bridge.wait(timeout=10)
        assert other.stop() == 0


def test_own_frames_and_filters_on_the_bus(fd_bus: Bus) -> None:
    """The filters go to the bus: it delivers this client only what passes."""
    with can.Bus(channel=fd_bus.path, receive_own_messages=True, name="filtered",
                 can_filters=[{"can_id": 0x5A0, "can_mask": 0x7F0, "extended": False}],
                 **ANY) as me:
        me.send(can.Message(arbitration_id=0x5A1, data=b"\x01", is_extended_id=False))
        me.send(can.Message(arbitration_id=0x5B1, data=b"\x02", is_extended_id=False))
        me.send(can.Message(arbitration_id=0x5A2, data=b"\x03", is_extended_id=True))
        got = recv_n(me, 3, timeout=1.0)
        mine = [line for line in fd_bus.ctl("stats").stdout.splitlines() if "filtered" in line]
    assert [(m.arbitration_id, m.is_rx) for m in got] == [(0x5A1, False)]
    assert len(mine) == 1 and " tx 3 " in mine[0] and " rx 1 " in mine[0], mine


def test_filters_set_with_frames_already_delivered(fd_bus: Bus) -> None:
    """Frames the bus delivered before it took new filters (in the socket,
    unread) are filtered too: only what passes the filters comes out."""
    with can.Bus(channel=fd_bus.path, **ANY) as me, can.Bus(channel=fd_bus.path, **ANY) as other:
        other.send(can.Message(arbitration_id=0x5C1, data=b"\x01", is_extended_id=False))
        time.sleep(0.3)   # delivered into me's socket, not read
        me.set_filters([{"can_id": 0x5C2, "can_mask": 0x7FF, "extended": False}])
        time.sleep(0.3)   # the bus has the filters
        other.send(can.Message(arbitration_id=0x5C2, data=b"\x02", is_extended_id=False))
        got = recv_n(me, 1, timeout=2.0)
        late = me.recv(0.3)
    assert [m.arbitration_id for m in got] == [0x5C2] and late is None, (got, late)


def test_a_sender_that_closes_with_frames_unread(fd_bus: Bus) -> None:
    """A client that sends frames and closes at once while deliveries sit
    unread in its socket (the kernel then resets the connection): the bus
    still takes every frame it had sent (sim/bus/jaco2_bus.c reads on after
    the reset). The plain close bypasses the interface's careful shutdown."""
    with can.Bus(channel=fd_bus.path, name="noisy", **ANY) as noisy, \
            can.Bus(channel=fd_bus.path, can_filters=[{"can_id": 0x6E0, "can_mask": 0x7F0,
                                                        "extended": False}], **ANY) as rx:
        quick = can.Bus(channel=fd_bus.path, name="quick", **ANY)
        for k in range(5):  # deliveries for quick, which it never reads
            noisy.send(can.Message(arbitration_id=0x100 + k, data=b"\x00", is_extended_id=False))
        time.sleep(0.3)
        for k in range(10):
            quick.send(can.Message(arbitration_id=0x6E0 + k % 8, data=bytes([k]),
                                   is_extended_id=False))
        quick._sock.close()  # no SHUT_WR, no draining: the reset case
        got = recv_n(rx, 10, timeout=3.0)
        quick.shutdown()  # the interface's own bookkeeping (its socket is closed already)
    assert [m.data[0] for m in got] == list(range(10)), got


def test_bus_state_as_the_bus_tells_it(classic_bus: Bus) -> None:
    """python-can's bus state is the controller state the bus tells this client
    (SBP_ERRSTATE): its transmitter failing every attempt (txerr 100) takes it
    bus-off (ERROR), the bus-off count says so; recovered it is ACTIVE again."""
    with can.Bus(channel=classic_bus.path, name="pystate", **ANY) as bus:
        bus.recv(0.2)
        assert bus.state == can.BusState.ACTIVE
        assert bus.error_state is not None and bus.error_state.tec == 0
        assert classic_bus.ctl("txerr", "pystate", "100").returncode == 0
        try:
            bus.send(can.Message(arbitration_id=0x5B0, data=b"\x01", is_extended_id=False))
            deadline = time.monotonic() + 5
            while (bus.error_state.bus_off_count == 0 or bus.state != can.BusState.ACTIVE) \
                    and time.monotonic() < deadline:
                bus.recv(0.1)
        finally:
            classic_bus.ctl("txerr", "pystate", "0")
        assert bus.error_state.bus_off_count == 1, bus.error_state
        assert bus.state == can.BusState.ACTIVE and bus.error_state.tec == 0


# ---- (b) python-canopen -------------------------------------------------------------
@pytest.fixture
def network(arm: Bus):
    net = canopen.Network()
    net.connect(channel=arm.path, **ANY)
    yield net
    net.disconnect()


def test_canopen_reads_and_writes_objects(network: canopen.Network) -> None:
    node = network.add_node(1, str(EDS_DIR / "jaco2_big.eds"))
    node.sdo.RESPONSE_TIMEOUT = 5.0
    od = node.object_dictionary
    assert node.sdo[0x1000].raw == od[0x1000].default
    assert node.sdo[0x1018][1].raw == od[0x1018][1].default   # vendor ID
    assert node.sdo[0x1018][2].raw == od[0x1018][2].default   # product code
    pos = node.sdo[0x6064].raw
    assert arm.POS_MIN_MDEG[1] <= pos <= arm.POS_MAX_MDEG[1]
    lo, hi = node.sdo[0x607D][1].raw, node.sdo[0x607D][2].raw
    assert (lo, hi) == (arm.POS_MIN_MDEG[1], arm.POS_MAX_MDEG[1])
    node.sdo[0x607D][2].raw = hi - 1000                       # narrower: allowed
    try:
        assert node.sdo[0x607D][2].raw == hi - 1000
    finally:
        node.sdo[0x607D][2].raw = hi
    assert node.sdo[0x607D][2].raw == hi
    with pytest.raises(SdoAbortedError) as e:                # wider than the joint: refused
        node.sdo[0x607D][2].raw = hi + 1
    assert e.value.code == ABORT["VALUE_HIGH"]
    with pytest.raises(SdoAbortedError) as e:
        node.sdo.download(0x1000, 0, b"\x01\x00\x00\x00")
    assert e.value.code == ABORT["READ_ONLY"]


# ---- (c) can.logger and can.player -----------------------------------------------------
def test_logger_logs_frames(arm: Bus, tmp_path: Path) -> None:
    out = tmp_path / "heartbeats.log"
    # can.logger as `python -m can.logger` would run it, with Ctrl-C's
    # KeyboardInterrupt whatever this suite was started with (a shell's
    # background job starts its children with SIGINT ignored, and Python then
    # leaves it ignored), and a traceback of every thread on SIGUSR1: a logger
    # that does not stop says where it is
    run_logger = ("import faulthandler, runpy, signal, sys; faulthandler.register(signal.SIGUSR1); "
                  "signal.signal(signal.SIGINT, signal.default_int_handler); "
                  "sys.argv = ['can.logger'] + sys.argv[1:]; "
                  "runpy.run_module('can.logger', run_name='__main__')")
    logger = subprocess.Popen([PYTHON, "-u", "-c", run_logger, "-i", "jaco2sim", "-c", arm.path,
                               "-f", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True)
    try:
        wait_for_client(arm, f"python-can-{logger.pid}")
        with can.Bus(channel=arm.path, **ANY) as tx:
            for m in FRAMES:
                tx.send(m)
        time.sleep(1.0)  # ten heartbeats of each node (0x1017: 100 ms)
    finally:
        logger.send_signal(signal.SIGINT)
        try:
            text, _ = logger.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            logger.send_signal(signal.SIGUSR1)
            time.sleep(1.0)
            logger.kill()
            text, _ = logger.communicate()
            pytest.fail(f"can.logger did not stop within 30 s of SIGINT; where it was:\n{text}")
    assert logger.returncode == 0, text
    frames = [line.split()[2] for line in out.read_text().splitlines()]
    for text in LOGGED:
        # python-can's writer leaves the DLC of a remote frame out
        assert (text[:-1] if text.endswith("#R3") else text) in frames
    beats = {f.split("#")[0] for f in frames if f.endswith("#05") or f.endswith("#7F")}
    assert {f"{0x700 + n:03X}" for n in range(1, 10)} <= beats


def test_player_replays_a_log(arm: Bus, tmp_path: Path) -> None:
    """A log in the format jaco2-bus -L writes (candump's), replayed onto the
    arm's bus: with the nodes' frames coming in, which can.player never reads,
    its last frame was lost when it closed the connection (shutdown())."""
    fd_bus = arm
    log = tmp_path / "replay.log"
    log.write_text("".join(f"({1000 + 0.01 * i:.6f}) sim0 {text}\n"
                           for i, text in enumerate(LOGGED)))
    with can.Bus(channel=fd_bus.path, can_filters=TEST_IDS, **ANY) as rx:
        run = subprocess.run([PYTHON, "-m", "can.player", "-i", "jaco2sim", "-c", fd_bus.path,
                              str(log)], capture_output=True, text=True, timeout=60)
        assert run.returncode == 0, run.stdout + run.stderr
        got = recv_n(rx, len(FRAMES))
    assert len(got) == len(FRAMES), f"{got} {run.stdout} {run.stderr}"
    for sent, came in zip(FRAMES, got):
        assert same_frame(sent, came), f"{sent} came as {came}"


def test_viewer_shows_frames(arm: Bus) -> None:
    """can.viewer under a pseudo-terminal: the nodes' heartbeats show, q quits."""
    pid, fd = pty.fork()
    if pid == 0:
        os.environ["TERM"] = "xterm"
        os.execv(PYTHON, [PYTHON, "-m", "can.viewer", "-i", "jaco2sim", "-c", arm.path])
    screen = b""
    try:
        deadline = time.monotonic() + 30
        while b"0x701" not in screen and time.monotonic() < deadline:
            if select.select([fd], [], [], 0.2)[0]:
                screen += os.read(fd, 65536)
        os.write(fd, b"q")
        _, status = os.waitpid(pid, 0)
    finally:
        os.close(fd)
    assert b"0x701" in screen
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0


# ---- bad input ------------------------------------------------------------------------
def init_error(**kwargs) -> str:
    with pytest.raises(can.CanInitializationError) as e:
        can.Bus(**ANY, **kwargs)
    return str(e.value)


def test_missing_socket(tmp_path: Path) -> None:
    path = str(tmp_path / "nobus")
    msg = init_error(channel=path)
    assert path in msg and "no such socket" in msg and f"build/bin/jaco2-bus {path}" in msg


def test_not_a_socket(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    msg = init_error(channel=str(f))
    assert str(f) in msg and "not a socket" in msg
    msg = init_error(channel=str(tmp_path))
    assert str(tmp_path) in msg and "a directory" in msg


def test_a_socket_that_is_no_bus(tmp_path: Path) -> None:
    stream = tmp_path / "stream"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(stream))
    s.listen()
    stale = tmp_path / "stale"
    t = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    t.bind(str(stale))   # bound, nobody listening: a bus that is gone
    try:
        msg = init_error(channel=str(stream))
        assert str(stream) in msg and "not a jaco2-bus" in msg
        msg = init_error(channel=str(stale))
        assert str(stale) in msg and "nobody serves it" in msg
    finally:
        s.close()
        t.close()


def test_bad_channels_and_names(fd_bus: Bus) -> None:
    assert "give the socket path" in init_error(channel="")
    assert "1 to 107 bytes" in init_error(channel="/tmp/" + "x" * 200)
    assert "at most 31 bytes" in init_error(channel=fd_bus.path, name="n" * 32)


def test_a_lockstep_bus_is_refused() -> None:
    bus = Bus("--lockstep")
    try:
        msg = init_error(channel=bus.path)
        assert bus.path in msg and "lockstep" in msg and "real time only" in msg
    finally:
        assert bus.stop() == 0


def test_options_the_bus_cannot_meet(classic_bus: Bus, fd_bus: Bus) -> None:
    assert "classic CAN only" in init_error(channel=classic_bus.path, fd=True)
    msg = init_error(channel=classic_bus.path, bitrate=500000)
    assert "500000" in msg and "1000000" in msg
    msg = init_error(channel=fd_bus.path, data_bitrate=2000000)
    assert "2000000" in msg and "5000000" in msg


@pytest.mark.parametrize("msg,why", [
    (can.Message(arbitration_id=0x42, data=bytes(8), is_fd=True), "classic bus"),
    (can.Message(arbitration_id=0x800, data=b"", is_extended_id=False), "11 bits"),
    (can.Message(arbitration_id=0x1, is_error_frame=True), "error frames"),
])
def test_frames_a_classic_bus_refuses(classic_bus: Bus, msg: can.Message, why: str) -> None:
    with can.Bus(channel=classic_bus.path, **ANY) as bus:
        with pytest.raises(can.CanOperationError) as e:
            bus.send(msg)
    assert why in str(e.value) and classic_bus.path in str(e.value)


def test_fd_lengths_refused(fd_bus: Bus) -> None:
    with can.Bus(channel=fd_bus.path, **ANY) as bus:
        with pytest.raises(can.CanOperationError) as e:
            bus.send(can.Message(arbitration_id=0x42, data=bytes(13), is_fd=True))
        assert "13 data bytes" in str(e.value) and "12, 16" in str(e.value)
        with pytest.raises(can.CanOperationError) as e:
            bus.send(can.Message(arbitration_id=0x42, data=bytes(9), is_extended_id=False,
                                 check=False))
        assert "at most 8" in str(e.value)


def test_the_bus_going_away() -> None:
    bus = Bus()
    with can.Bus(channel=bus.path, **ANY) as client:
        assert bus.stop() == 0
        with pytest.raises(can.CanOperationError) as e:
            client.recv(5)
    assert "went away" in str(e.value)
    assert os.path.basename(bus.path) in str(e.value)


# ---- the docs ---------------------------------------------------------------------------
def doc_blocks() -> List[Tuple[str, str]]:
    """(language, text) of the fenced blocks of docs/simbus.md's python-can section."""
    text = (ROOT / "docs" / "simbus.md").read_text()
    start = text.index("\n## python-can")
    section = text[start:text.index("\n## ", start + 1)]
    return re.findall(r"^```(\w+)\n(.*?)^```$", section, re.M | re.S)


def test_the_docs_commands_work_as_written(tmp_path: Path) -> None:
    blocks = doc_blocks()
    assert [lang for lang, _ in blocks] == ["sh", "python"]
    script = ["set -e", "trap 'kill $(jobs -p) 2>/dev/null || true' EXIT"]
    for lang, body in blocks:
        body = body.replace("/tmp/jaco2.bus", str(tmp_path / "bus")) \
                   .replace("/tmp/jaco2-run.log", str(tmp_path / "run.log"))
        if lang == "sh":
            # the one line a user ends with Ctrl-C gets its Ctrl-C after 5 s
            ctrl_c = "timeout --foreground --preserve-status -s INT 5 "
            script += [ctrl_c + line if "Ctrl-C" in line else line for line in body.splitlines()]
        else:
            script.append(f"build/venv/bin/python - <<'PY'\n{body}PY")
    script += ["kill %2 %1", "wait"]
    # a session of its own: on a time-out the bus and the arm it started go too
    proc = subprocess.Popen(["bash", "-c", "\n".join(script)], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
    assert proc.returncode == 0, out + err
    logged = (tmp_path / "run.log").read_text().splitlines()
    assert any(" 701#" in line for line in logged), out + err   # node 1's heartbeat
    assert "0x20192" in out, out + err                          # 0x1000 of node 1 over SDO
