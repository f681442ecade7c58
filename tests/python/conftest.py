"""Suite python_can: the python-can interface ``jaco2sim`` (host/python/jaco2_can)
on real buses (build/bin/jaco2-bus, real-time clock) with the simulated arm
(jaco2-sim) on one of them. No vcan, no qemu: the bus is a Unix socket.

    build/venv/bin/python -m pytest -q -p no:cacheprovider tests/python
"""
from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterator, List

import can
import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"
# the optimised simulator where it is built: nine processes at 1 kHz on a small machine
SIM = ROOT / "build/opt/bin/jaco2-sim"
if not SIM.exists():
    SIM = BIN / "jaco2-sim"
EDS_DIR = ROOT / "firmware" / "od" / "eds"
PYTHON = sys.executable
sys.path.insert(0, str(ROOT / "firmware" / "od"))
# this tree's interface, also where the venv's editable install is another checkout's
sys.path.insert(0, str(ROOT / "host" / "python" / "jaco2_can" / "src"))


class Bus:
    """A jaco2-bus process serving a socket in a folder of its own."""

    def __init__(self, *options: str) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="jaco2sim.", dir="/tmp"))
        self.path = str(self.dir / "bus")
        self.log = self.dir / "bus.log"
        self.proc = subprocess.Popen([str(BIN / "jaco2-bus"), *options, "-L", str(self.log),
                                      self.path], stdout=subprocess.DEVNULL,
                                     stderr=open(self.dir / "bus.err", "w"))
        deadline = time.monotonic() + 10
        while self.ctl("time").returncode != 0:
            assert self.proc.poll() is None, f"jaco2-bus exited: {self.err()}"
            assert time.monotonic() < deadline, "jaco2-bus did not answer within 10 s"
            time.sleep(0.05)

    def ctl(self, *command: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(BIN / "jaco2-bus"), "ctl", self.path, *command],
                              capture_output=True, text=True)

    def err(self) -> str:
        return (self.dir / "bus.err").read_text()

    def log_lines(self) -> List[str]:
        return self.log.read_text().splitlines()

    def stop(self) -> int:
        self.proc.send_signal(signal.SIGTERM)
        code = self.proc.wait(timeout=10)
        shutil.rmtree(self.dir, ignore_errors=True)
        return code


def wait_for_client(bus: Bus, name: str, timeout: float = 20.0) -> None:
    """Until a client called NAME is connected to BUS (ctl clients)."""
    deadline = time.monotonic() + timeout
    while name not in bus.ctl("clients").stdout.split():
        assert time.monotonic() < deadline, f"no client {name} on the bus within {timeout:g} s"
        time.sleep(0.05)


@pytest.fixture(scope="session")
def fd_bus() -> Iterator[Bus]:
    """A CAN FD bus (1 Mbit/s, data phase 5 Mbit/s), real time."""
    bus = Bus("-D", "5000000")
    yield bus
    assert bus.stop() == 0


@pytest.fixture(scope="session")
def classic_bus() -> Iterator[Bus]:
    bus = Bus()
    yield bus
    assert bus.stop() == 0


def start_arm(bus: Bus, *options: str) -> subprocess.Popen:
    """jaco2-sim (nine nodes, real time) on BUS, once its nodes have booted."""
    err = bus.dir / "sim.err"
    with can.Bus(interface="jaco2sim", channel=bus.path,
                 can_filters=[{"can_id": 0x700, "can_mask": 0x780, "extended": False}]) as watch:
        sim = subprocess.Popen([str(SIM), "--bus", f"sim:{bus.path}", *options],
                               stdout=subprocess.DEVNULL, stderr=open(err, "w"))
        try:
            booted = set()
            deadline = time.monotonic() + 30
            while booted != set(range(1, 10)) and time.monotonic() < deadline:
                msg = watch.recv(0.5)
                if msg is not None and bytes(msg.data) == b"\x00":
                    booted.add(msg.arbitration_id - 0x700)
                assert sim.poll() is None, f"jaco2-sim exited: {err.read_text()}"
            assert booted == set(range(1, 10)), f"boot-ups seen: {sorted(booted)}"
        except BaseException:
            sim.kill()
            sim.wait()
            raise
    return sim


def stop_arm(bus: Bus, sim: subprocess.Popen) -> None:
    sim.send_signal(signal.SIGTERM)
    assert sim.wait(timeout=20) == 0, (bus.dir / "sim.err").read_text()


@pytest.fixture(scope="session")
def arm(fd_bus: Bus) -> Iterator[Bus]:
    """jaco2-sim (nine nodes, real time) on the FD bus, once its nodes have booted."""
    sim = start_arm(fd_bus)
    yield fd_bus
    stop_arm(fd_bus, sim)
