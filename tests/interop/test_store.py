"""0x1010 / 0x1011 end to end: jaco2-node with --store FILE (the board's
storage as a file, firmware/boards/linux-node/file_store.h) and a torque
sensor that reads an offset at rest (--torque-offset). The torque zero taken
over CAN (0x2030) and saved with "save" is there after the node process
restarted; "load" drops it from the next start on; a wrong signature gets
0x08000020 (CiA 301), as does a node without storage."""
import os
import signal
import subprocess
import sys
import time

import canopen
import pytest
from canopen.sdo import SdoAbortedError

from conftest import NODE_BIN, ROOT, eds_path

sys.path.insert(0, os.path.join(ROOT, "firmware", "od"))
import jaco2_od as od  # noqa: E402  the signatures' one source

NID = 1
OFFSET_MNM = 3000
SAVE = od.STORE_SIGNATURE
LOAD = od.RESTORE_SIGNATURE


class Node:
    """One jaco2-node process of its own (the session's nodes are stopped)."""

    def __init__(self, network, bus, *extra):
        self.network = network
        booted = []

        def on_boot(can_id, data, timestamp):
            if bytes(data) == b"\x00":
                booted.append(can_id)

        network.subscribe(0x700 + NID, on_boot)
        self.proc = subprocess.Popen([NODE_BIN, "--bus", bus, "--id", str(NID),
                                      "--torque-offset", str(OFFSET_MNM), *extra],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not booted:
            time.sleep(0.02)
        network.unsubscribe(0x700 + NID, on_boot)
        assert booted, "no boot-up from node 1"
        if NID in network:
            del network[NID]
        self.od = canopen.RemoteNode(NID, eds_path(NID))
        self.od.sdo.RESPONSE_TIMEOUT = 5.0
        network.add_node(self.od)

    def torque_permille(self):
        return self.od.sdo[0x6077].raw

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        assert self.proc.wait(timeout=10) == 0


def test_torque_zero_survives_a_restart(network, nodes, tmp_path):
    nodes.only(network)                     # no other node 1 on the bus
    store = str(tmp_path / "node1.params")
    n = Node(network, nodes.bus, "--store", store)
    assert n.od.sdo[0x1010][1].raw == 1     # saves on command
    assert n.od.sdo[0x1011][1].raw == 1
    raw = n.torque_permille()
    assert raw != 0                         # the sensor's offset shows
    time.sleep(0.5)                         # still for the zero
    n.od.sdo[0x2030].raw = 1
    assert n.torque_permille() == 0
    with pytest.raises(SdoAbortedError) as e:
        n.od.sdo[0x1010][1].raw = SAVE ^ 1
    assert e.value.code == 0x08000020
    n.od.sdo[0x1010][1].raw = SAVE
    n.stop()
    assert os.path.getsize(store) > 0

    n = Node(network, nodes.bus, "--store", store)     # a restart: the zero is kept
    assert n.torque_permille() == 0
    with pytest.raises(SdoAbortedError) as e:
        n.od.sdo[0x1011][1].raw = SAVE
    assert e.value.code == 0x08000020
    n.od.sdo[0x1011][1].raw = LOAD          # defaults from the next start
    assert n.torque_permille() == 0
    n.stop()

    n = Node(network, nodes.bus, "--store", store)
    assert n.torque_permille() == raw       # the default: no zero
    n.stop()

    n = Node(network, nodes.bus)            # no storage on this board
    with pytest.raises(SdoAbortedError) as e:
        n.od.sdo[0x1010][1].raw = SAVE
    assert e.value.code == 0x08000020
    n.stop()
