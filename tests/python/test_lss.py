"""LSS (CiA 305): python-canopen's LSS master (network.lss) against the nine
nodes of jaco2-sim on the simulated bus: inquire, switch one node by its
identity, configure node-ID (of its kind; of another kind: error 1), bit timing,
store, identify remote slave, fast scan, and node IDs changed at a reset
communication: at rest, and under load beside a master that holds the arm
(the drives stay powered, the joints where they were)."""
from __future__ import annotations

import queue
import time
from typing import Iterator

import canopen
import pytest
from canopen.lss import LssError

import jaco2_od  # noqa: E402  vendor, product codes, revision (firmware/od, on sys.path)
from conftest import EDS_DIR, Bus

ANY = dict(interface="jaco2sim")
INQ_VENDOR, INQ_PRODUCT, INQ_REVISION, INQ_SERIAL = 0x5A, 0x5B, 0x5C, 0x5D


def identity(node_id: int) -> list:
    """The LSS address of a simulated node: 0x1018 (serial = the boot node ID)."""
    kind = next(k for k, ids in jaco2_od.KIND_NODES.items() if node_id in ids)
    return [jaco2_od.VENDOR_ID, jaco2_od.PRODUCT_CODE[kind], jaco2_od.REVISION, node_id]


@pytest.fixture
def network(arm: Bus) -> Iterator[canopen.Network]:
    net = canopen.Network()
    net.connect(channel=arm.path, **ANY)
    net.lss.RESPONSE_TIMEOUT = 2.0
    yield net
    net.lss.send_switch_state_global(net.lss.WAITING_STATE)   # every node back to waiting
    net.disconnect()


def select(net: canopen.Network, node_id: int) -> bool:
    return net.lss.send_switch_state_selective(*identity(node_id))


def test_switch_by_identity_and_inquire(network: canopen.Network) -> None:
    lss = network.lss
    assert select(network, 5)
    assert lss.inquire_node_id() == 5
    assert [lss.inquire_lss_address(cs) for cs in
            (INQ_VENDOR, INQ_PRODUCT, INQ_REVISION, INQ_SERIAL)] == identity(5)
    lss.send_switch_state_global(lss.WAITING_STATE)
    with pytest.raises(LssError):                    # waiting: nobody answers
        lss.inquire_node_id()


def test_no_node_of_that_identity(network: canopen.Network) -> None:
    with pytest.raises(LssError):                    # no answer: python-canopen raises
        network.lss.send_switch_state_selective(jaco2_od.VENDOR_ID, 1, jaco2_od.REVISION, 4)


def test_configure_node_id_bit_timing_and_store(network: canopen.Network) -> None:
    lss = network.lss
    assert select(network, 8)
    with pytest.raises(LssError, match="LSS Error: 1"):   # 2: a big joint's ID
        lss.configure_node_id(2)
    with pytest.raises(LssError, match="LSS Error: 1"):
        lss.configure_node_id(0x7F)
    lss.configure_node_id(8)                         # an ID of its kind: accepted
    lss.configure_bit_timing(0)                      # 1 Mbit/s
    with pytest.raises(LssError, match="LSS Error: 1"):
        lss.configure_bit_timing(1)                  # 800 kbit/s: not supported
    lss.activate_bit_timing(10)                      # no answer; nothing to switch
    lss.store_configuration()                        # the board's storage: stored
    assert lss.inquire_node_id() == 8


def test_identify_remote_slave(network: canopen.Network) -> None:
    lss = network.lss
    vendor, product, rev, _ = identity(4)
    lss.responses = queue.Queue()
    lss.send_identify_remote_slave(vendor, product, rev, rev, 5, 6)   # small joints 5 and 6
    answers = []
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        try:
            answers.append(lss.responses.get(timeout=0.2))
        except queue.Empty:
            if answers:
                break
    assert answers and all(a[0] == 0x4F for a in answers)
    assert len(answers) == 2, answers


def test_fast_scan_finds_a_node(network: canopen.Network) -> None:
    found, lss_id = network.lss.fast_scan()
    assert found
    assert lss_id == identity(1)                     # the lowest address: node 1
    assert network.lss.inquire_node_id() == 1        # the one found is in configuration


def assign(net: canopen.Network, ids: dict) -> None:
    """Gives the node of each serial number its new ID, then resets communication."""
    for serial, new in ids.items():
        assert select(net, serial)
        net.lss.configure_node_id(new)
        net.lss.send_switch_state_global(net.lss.WAITING_STATE)
    net.nmt.send_command(0x82)                        # reset communication, all nodes
    time.sleep(0.5)


def test_node_id_changes_at_reset_communication(network: canopen.Network) -> None:
    eds = str(EDS_DIR / "jaco2_big.eds")
    n2, n3 = network.add_node(2, eds), network.add_node(3, eds)
    for n in (n2, n3):
        n.sdo.RESPONSE_TIMEOUT = 5.0
    assert (n2.sdo[0x1018][4].raw, n3.sdo[0x1018][4].raw) == (2, 3)
    assign(network, {2: 3, 3: 2})                    # the two big joints swap their IDs
    try:
        assert (n2.sdo[0x1018][4].raw, n3.sdo[0x1018][4].raw) == (3, 2)
        assert select(network, 2)                    # the board of serial 2 ...
        assert network.lss.inquire_node_id() == 3    # ... is node 3 now
        network.lss.send_switch_state_global(network.lss.WAITING_STATE)
    finally:
        assign(network, {2: 2, 3: 3})
    assert (n2.sdo[0x1018][4].raw, n3.sdo[0x1018][4].raw) == (2, 3)


def powered(statusword: int) -> bool:
    """CiA 402: operation enabled or quick stop active (the drive holds), no fault."""
    return statusword & 0x0F == 0x07 and not statusword & 0x08


def raw(node, index: int, sub: int = -1) -> int:
    """An SDO upload beside a master: the master is an SDO client of the same
    server channel (CiA 301 allows one at a time), so an answer meant for its
    request can arrive first; such an exchange is tried again, up to 5 times."""
    for attempt in range(5):
        try:
            return (node.sdo[index] if sub < 0 else node.sdo[index][sub]).raw
        except canopen.SdoCommunicationError:
            if attempt == 4:
                raise
            time.sleep(0.2)
    raise AssertionError("unreachable")


def test_id_swap_under_load_keeps_the_joints_powered() -> None:
    """A master holds joint 2 at 150 deg against gravity (an arm of its own);
    then the two big joints swap their node IDs through LSS and every node
    resets communication. The drives stay powered and the joints where they
    were: reset communication leaves the drive as it was (docs/firmware.md),
    and a node that loses its master's RPDOs stops and holds (0x2040). A
    joint 2 made limp there falls about 100 deg in the 2 s this waits."""
    from conftest import BIN, start_arm, stop_arm
    import signal
    import subprocess
    bus = Bus()
    sim = start_arm(bus)
    log = bus.dir / "master.out"
    master = subprocess.Popen([str(BIN / "jaco2"), "joint", "2", "150", "--bus", f"sim:{bus.path}",
                               "--hold", "600", "--heartbeat-timeout", "2000", "--sdo-timeout", "1000"],
                              stdout=open(log, "w"), stderr=subprocess.STDOUT)
    net = canopen.Network()
    try:
        deadline = time.monotonic() + 60
        while '"bringup_ok"' not in log.read_text():   # its SDO exchanges are over then
            assert master.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)
        net.connect(channel=bus.path, **ANY)
        net.lss.RESPONSE_TIMEOUT = 2.0
        eds = str(EDS_DIR / "jaco2_big.eds")
        n2, n3 = net.add_node(2, eds), net.add_node(3, eds)
        for n in (n2, n3):
            n.sdo.RESPONSE_TIMEOUT = 5.0
        while abs(raw(n2, 0x6064) - 150000) > 500 or raw(n2, 0x606C) != 0:
            assert master.poll() is None, log.read_text()
            assert time.monotonic() < deadline + 60, "joint 2 did not reach 150 deg"
            time.sleep(0.2)
        time.sleep(0.5)
        before = {2: raw(n2, 0x6064), 3: raw(n3, 0x6064)}
        assert powered(raw(n2, 0x6041)) and powered(raw(n3, 0x6041))
        assert raw(n2, 0x6077) != 0, "joint 2 holds no torque: not under load"
        assign(net, {2: 3, 3: 2})                    # under load: the big joints swap IDs
        time.sleep(2.0)
        assert (raw(n2, 0x1018, 4), raw(n3, 0x1018, 4)) == (3, 2)
        board2, board3 = n3, n2                      # the boards of serials 2 and 3, by their new IDs
        for serial, node in ((2, board2), (3, board3)):
            sw = raw(node, 0x6041)
            assert powered(sw), f"the board of joint {serial} is not powered: statusword {sw:#06x}"
            moved = abs(raw(node, 0x6064) - before[serial])
            assert moved < 2000, f"joint {serial} moved {moved / 1000:.1f} deg"
    finally:
        if net.bus is not None:
            net.disconnect()
        master.send_signal(signal.SIGINT)
        master.wait(timeout=20)
        stop_arm(bus, sim)
        bus.stop()
