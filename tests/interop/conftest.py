"""Interop suite: our nodes (build/bin/jaco2-node, a process each) against
the independent CANopen master of the `canopen` package (PyPI) over python-can.

The bus is INTEROP_BUS, as jaco2-node's --bus reads it:
  unset              a simulated bus of the suite's own (build/bin/jaco2-bus,
                     real time, 1 Mbit/s classic), python-can's interface
                     jaco2sim (host/python/jaco2_can): suite canopen_interop
  socketcan:vcan0    a real SocketCAN bus, python-can's socketcan; through
                     the vcan runner, the tests marked vcan: suite
                     canopen_interop_vcan (tests/suites.txt)

    build/venv/bin/python -m pytest -q -p no:cacheprovider tests/interop
    tests/vcan/run.sh -- env INTEROP_BUS=socketcan:vcan0 build/venv/bin/python -m pytest -q -p no:cacheprovider -m vcan tests/interop
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import canopen
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
NODE_BIN = os.path.join(ROOT, "build", "bin", "jaco2-node")
BUS_BIN = os.path.join(ROOT, "build", "bin", "jaco2-bus")
EDS_DIR = os.path.join(ROOT, "firmware", "od", "eds")
# this tree's python-can interface, also where the venv's editable install is another checkout's
sys.path.insert(0, os.path.join(ROOT, "host", "python", "jaco2_can", "src"))
KIND = {1: "big", 2: "big", 3: "big", 4: "small", 5: "small", 6: "small",
        7: "finger", 8: "finger", 9: "finger"}
START_POS_DEG = {2: 300.0}   # joint 2 starts near its 310 deg limit


def pytest_configure(config):
    config.addinivalue_line("markers", "vcan: also run on a real SocketCAN bus "
                            "(suite canopen_interop_vcan)")


def eds_path(node_id):
    return os.path.join(EDS_DIR, f"jaco2_{KIND[node_id]}.eds")


class SimBus:
    """A jaco2-bus process (real time, classic 1 Mbit/s) in a folder of its own."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="interop.", dir="/tmp")
        self.path = os.path.join(self.dir, "bus")
        self.err = open(os.path.join(self.dir, "bus.err"), "w")
        self.proc = subprocess.Popen([BUS_BIN, self.path], stdout=subprocess.DEVNULL,
                                     stderr=self.err)
        deadline = time.monotonic() + 10
        while subprocess.run([BUS_BIN, "ctl", self.path, "time"],
                             capture_output=True).returncode != 0:
            assert self.proc.poll() is None, f"jaco2-bus exited with {self.proc.returncode}"
            assert time.monotonic() < deadline, "jaco2-bus did not answer within 10 s"
            time.sleep(0.05)

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        code = self.proc.wait(timeout=10)
        self.err.close()
        shutil.rmtree(self.dir, ignore_errors=True)
        return code


@pytest.fixture(scope="session")
def bus_spec():
    """The bus as jaco2-node's --bus reads it (INTEROP_BUS, or a jaco2-bus
    started here)."""
    spec = os.environ.get("INTEROP_BUS")
    if spec:
        assert spec.startswith("socketcan:"), \
            f"INTEROP_BUS is socketcan:IFNAME or unset (a simulated bus of the suite's own), not {spec!r}"
        yield spec
        return
    bus = SimBus()
    yield f"sim:{bus.path}"
    assert bus.stop() == 0


class NodeProcs:
    def __init__(self, bus):
        self.bus = bus      # jaco2-node's --bus
        self.procs = {}
        self.tick_us = {}

    def start(self, node_id, pos_deg=None, tick_us=None):
        args = [NODE_BIN, "--bus", self.bus, "--id", str(node_id)]
        if tick_us is not None:
            args += ["--tick-us", str(tick_us)]
        pos = pos_deg if pos_deg is not None else START_POS_DEG.get(node_id)
        if pos is not None:
            args += ["--pos", str(pos)]
        self.tick_us[node_id] = tick_us
        self.procs[node_id] = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                                               stderr=subprocess.PIPE)

    def only(self, network, *ids, tick_us=None):
        """Exactly these nodes run (the machine is small: few at a time);
        returns when each started one has sent its boot-up."""
        for nid in list(self.procs):
            if nid not in ids or tick_us != self.tick_us.get(nid):
                p = self.procs.pop(nid)
                p.send_signal(signal.SIGTERM)
                code = p.wait(timeout=10)
                assert code == 0, f"node {nid} exited with {code}"
        boots = set()

        def on_boot(can_id, data, timestamp):
            if bytes(data) == b"\x00":
                boots.add(can_id - 0x700)

        new = [nid for nid in ids if nid not in self.procs]
        for nid in new:
            network.subscribe(0x700 + nid, on_boot)
            self.start(nid, tick_us=tick_us)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not set(new) <= boots:
            time.sleep(0.02)
        for nid in new:
            network.unsubscribe(0x700 + nid, on_boot)
        assert set(new) <= boots, f"no boot-up from {sorted(set(new) - boots)}"

    def signal(self, node_id, sig):
        self.procs[node_id].send_signal(sig)

    def stop_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        codes = {}
        for nid, p in self.procs.items():
            try:
                codes[nid] = p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[nid] = "killed"
        return codes


@pytest.fixture(scope="session")
def network(bus_spec):
    kind, channel = bus_spec.split(":", 1)
    net = canopen.Network()
    net.connect(interface="socketcan" if kind == "socketcan" else "jaco2sim", channel=channel)
    yield net
    net.disconnect()


@pytest.fixture(scope="session")
def nodes(network, bus_spec):
    """The node processes; each test says which ones it needs (nodes.only)."""
    procs = NodeProcs(bus_spec)
    yield procs
    codes = procs.stop_all()
    assert all(c == 0 for c in codes.values()), f"nodes exited with {codes}"


class Raw:
    """Raw SDO frames to and from one node (for the cases a master never sends)."""

    def __init__(self, network, node_id):
        self.network = network
        self.node_id = node_id
        self.rx = []
        network.subscribe(0x580 + node_id, self._on)

    def _on(self, can_id, data, timestamp):
        self.rx.append(bytes(data))

    def send(self, data, wait=3.0):
        self.rx.clear()
        self.network.send_message(0x600 + self.node_id, bytes(data))
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline and not self.rx:
            time.sleep(0.002)
        return self.rx[0] if self.rx else None

    def wait(self, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not self.rx:
            time.sleep(0.01)
        return self.rx[0] if self.rx else None

    def close(self):
        self.network.unsubscribe(0x580 + self.node_id, self._on)
