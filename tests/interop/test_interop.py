"""Our nodes against the `canopen` package: EDS, NMT, heartbeat, SDO and its
abort codes, PDO mapping, CiA 402 with BaseNode402, CSP under SYNC, the
position limit, a fault and its reset. Every test on the simulated bus; those
marked vcan on a real SocketCAN bus too (conftest.py): raw SDO frames, PDO
mapping, CSP under SYNC, the heartbeat's loss, nine nodes at once."""
import logging
import os
import signal
import struct
import sys
import threading
import time

import canopen
import pytest
from canopen.profiles.p402 import BaseNode402
from canopen.sdo import SdoAbortedError

from conftest import KIND, ROOT, Raw, eds_path

sys.path.insert(0, os.path.join(ROOT, "firmware", "od"))
import jaco2_arm as arm  # noqa: E402  the arm's numbers (docs/arm.md)


def remote(network, nid, cls=canopen.RemoteNode):
    if nid in network:
        del network[nid]
    node = cls(nid, eds_path(nid))
    node.sdo.RESPONSE_TIMEOUT = 5.0   # a loaded machine under qemu (TCG) answers late
    network.add_node(node)
    return node


def u32(v):
    return struct.pack("<I", v & 0xFFFFFFFF)


def nmt_reset(network, node, command, timeout=5.0):
    """Sends a reset command and waits for the boot-up that answers it
    (listening first: the node may boot before a later listener starts)."""
    booted = threading.Event()

    def on_hb(can_id, data, timestamp):
        if bytes(data) == b"\x00":
            booted.set()

    network.subscribe(0x700 + node.id, on_hb)
    try:
        node.nmt.state = command
        assert booted.wait(timeout), f"no boot-up of node {node.id} after {command}"
    finally:
        network.unsubscribe(0x700 + node.id, on_hb)


# ---- EDS ---------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["big", "small", "finger"])
def test_eds_imports_without_warnings(kind, caplog):
    caplog.set_level(logging.DEBUG, logger="canopen")
    od = canopen.import_od(f"firmware/od/eds/jaco2_{kind}.eds", 1)
    bad = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert bad == []
    assert od[0x1000].default == 0x00020192
    assert od.device_information.nr_of_RXPDO == 4 and od.device_information.nr_of_TXPDO == 4


LIVE = {0x1001, 0x1003, 0x603F}   # change at run time besides the reported (TPDO-only) values


@pytest.mark.parametrize("nid", [1, 4, 7])
def test_eds_matches_the_node(network, nodes, nid):
    nodes.only(network, nid)
    node = remote(network, nid)
    checked = 0
    for obj in node.object_dictionary.values():
        members = obj.values() if hasattr(obj, "values") else [obj]
        for var in members:
            if "r" not in var.access_type and var.access_type != "const":
                continue
            if var.index in LIVE or (var.pdo_mappable and var.access_type == "ro"):
                continue
            if var.index < 0x1000:
                # [DummyUsage]: python-canopen adds the data types 0x0002-0x0007 that
                # RPDOs may map as dummies; they are no objects the node serves
                continue
            got = node.sdo.upload(var.index, var.subindex)
            want = var.encode_raw(var.default)
            assert got == want, f"0x{var.index:04X}:{var.subindex} node {nid}: {got!r} != {want!r}"
            checked += 1
    assert checked > 100


def test_node_specific_factory_limits(network, nodes):
    """Joints 2 and 3 carry the seed's own limits (EDS comment of the big kind)."""
    nodes.only(network, 2, 3)
    for nid in (2, 3):
        lo, hi = arm.POS_MIN_MDEG[nid], arm.POS_MAX_MDEG[nid]
        assert (lo, hi) != (arm.POS_MIN_MDEG[1], arm.POS_MAX_MDEG[1])   # not the kind's default
        node = remote(network, nid)
        assert node.sdo[0x607D][1].raw == lo
        assert node.sdo[0x607D][2].raw == hi


# ---- NMT and heartbeat -------------------------------------------------------------
def test_nmt_and_heartbeat(network, nodes):
    nodes.only(network, 5)
    node = remote(network, 5)
    assert heartbeat_state(node, "PRE-OPERATIONAL") == "PRE-OPERATIONAL"
    node.nmt.state = "OPERATIONAL"
    assert heartbeat_state(node, "OPERATIONAL") == "OPERATIONAL"
    node.nmt.state = "STOPPED"
    assert heartbeat_state(node, "STOPPED") == "STOPPED"
    node.sdo.RESPONSE_TIMEOUT = 0.3
    with pytest.raises(canopen.SdoCommunicationError):
        node.sdo.upload(0x1000, 0)   # a stopped node answers no SDO
    node.sdo.RESPONSE_TIMEOUT = 1.0
    node.sdo.MAX_RETRIES = 1
    node.nmt.state = "PRE-OPERATIONAL"
    time.sleep(0.25)
    # 300 ms, three times the default (100 ms), so that a loaded host's
    # latency cannot pass the old period off as the new one
    node.sdo[0x1017].raw = 300
    node.nmt.wait_for_heartbeat(timeout=2.0)
    t0 = time.monotonic()
    for _ in range(5):
        node.nmt.wait_for_heartbeat(timeout=2.0)
    period = (time.monotonic() - t0) / 5
    assert 0.2 < period < 0.6
    nmt_reset(network, node, "RESET COMMUNICATION")
    assert node.sdo[0x1017].raw == 100
    node.sdo[0x6073].raw = 600
    nmt_reset(network, node, "RESET")
    assert node.sdo[0x6073].raw == 1000
    assert heartbeat_state(node, "PRE-OPERATIONAL") == "PRE-OPERATIONAL"


# ---- SDO ------------------------------------------------------------------------------
def test_sdo_reads_and_writes(network, nodes):
    nodes.only(network, 4)
    node = remote(network, 4)
    assert node.sdo[0x1000].raw == 0x00020192
    assert node.sdo[0x1008].raw == "JACO2 small actuator (58 mm, joints 4-6)"   # segmented
    assert node.sdo[0x1018][2].raw == 2
    assert node.sdo[0x6075].raw == arm.CURRENT_CAP_MA["small"]
    assert node.sdo[0x6502].raw == 0x81
    node.sdo[0x6073].raw = 800
    assert node.sdo[0x6073].raw == 800
    node.sdo.download(0x607A, 0, struct.pack("<i", 123456), force_segment=True)
    assert node.sdo[0x607A].raw == 123456
    node.sdo[0x6073].raw = 1000


ABORTS = [
    ("object does not exist", "ul", 0x1234, 0, None, 0x06020000),
    ("sub-index does not exist", "ul", 0x1018, 9, None, 0x06090011),
    ("read-only", "dl", 0x1000, 0, u32(1), 0x06010002),
    ("write-only", "ul", 0x2030, 0, None, 0x06010001),
    ("length too high", "dl", 0x6073, 0, u32(1), 0x06070012),
    ("length too low", "dl", 0x607A, 0, b"\x01\x00", 0x06070013),
    ("value too high", "dl", 0x6073, 0, struct.pack("<H", 1001), 0x06090031),
    ("value too low", "dl", 0x6007, 0, struct.pack("<h", -1), 0x06090032),
    ("value range", "dl", 0x1003, 0, b"\x02", 0x06090030),
    ("position limit widened", "dl", 0x607D, 2, struct.pack("<i", arm.POS_MAX_MDEG[1] + 1), 0x06090031),
    ("min not below max", "dl", 0x607D, 1, struct.pack("<i", arm.POS_MAX_MDEG[1]), 0x06090036),
]


@pytest.mark.parametrize("what,op,index,sub,data,code", ABORTS, ids=[a[0] for a in ABORTS])
def test_sdo_abort_codes(network, nodes, what, op, index, sub, data, code):
    nodes.only(network, 1)
    node = remote(network, 1)
    with pytest.raises(SdoAbortedError) as e:
        if op == "ul":
            node.sdo.upload(index, sub)
        else:
            node.sdo.download(index, sub, data)
    assert e.value.code == code


def _abort(frame):
    assert frame is not None and frame[0] == 0x80, frame
    return struct.unpack_from("<I", frame, 4)[0]


@pytest.mark.vcan
def test_sdo_protocol_aborts(network, nodes):
    nodes.only(network, 6)
    raw = Raw(network, 6)
    try:
        # invalid command specifier
        assert _abort(raw.send([0xE0, 0x00, 0x10, 0, 0, 0, 0, 0])) == 0x05040001
        # toggle bit: segmented upload of 0x1008, then two segments with t = 0
        assert raw.send([0x40, 0x08, 0x10, 0, 0, 0, 0, 0])[0] == 0x41
        assert raw.send([0x60, 0, 0, 0, 0, 0, 0, 0])[0] & 0xE0 == 0x00
        assert _abort(raw.send([0x60, 0, 0, 0, 0, 0, 0, 0])) == 0x05030000
        # length mismatch: 4 bytes announced, 2 sent as the last segment
        assert raw.send([0x21, 0x7A, 0x60, 0, 4, 0, 0, 0])[0] == 0x60
        assert _abort(raw.send([0x0B, 1, 2, 0, 0, 0, 0, 0])) == 0x06070010
        # request while another is in flight
        assert raw.send([0x40, 0x08, 0x10, 0, 0, 0, 0, 0])[0] == 0x41
        assert _abort(raw.send([0x40, 0x00, 0x10, 0, 0, 0, 0, 0])) == 0x05040001
        # broken off half-way: the server times out
        assert raw.send([0x21, 0x7A, 0x60, 0, 4, 0, 0, 0])[0] == 0x60
        raw.rx.clear()
        frame = raw.wait(5.0)
        assert _abort(frame) == 0x05040000
        # a short SDO frame is not answered; the server still works
        assert raw.send([0x40, 0x00, 0x10, 0], wait=0.3) is None
        ok = raw.send([0x40, 0x00, 0x10, 0, 0, 0, 0, 0])
        assert ok[0] == 0x43 and struct.unpack_from("<I", ok, 4)[0] == 0x00020192
    finally:
        raw.close()


# ---- PDO mapping -------------------------------------------------------------------------
@pytest.mark.vcan
def test_pdo_mapping_read_and_change(network, nodes):
    nodes.only(network, 9)
    node = remote(network, 9)
    node.nmt.state = "PRE-OPERATIONAL"
    node.tpdo.read()
    node.rpdo.read()
    assert [v.index for v in node.tpdo[1].map] == [0x6041, 0x6061]
    assert [v.index for v in node.tpdo[2].map] == [0x6064, 0x606C]
    assert [v.index for v in node.rpdo[1].map] == [0x6040, 0x6060]
    assert node.tpdo[1].cob_id == 0x189 and node.tpdo[1].enabled
    # Remap TPDO4: statusword + position on every 2nd SYNC.
    node.tpdo[4].clear()
    node.tpdo[4].add_variable(0x6041)
    node.tpdo[4].add_variable(0x6064)
    node.tpdo[4].trans_type = 2
    node.tpdo[4].enabled = True
    node.tpdo[4].save()
    assert node.sdo[0x1A03][0].raw == 2
    assert node.sdo[0x1A03][1].raw == 0x60410010
    assert node.sdo[0x1A03][2].raw == 0x60640020
    assert node.sdo[0x1803][2].raw == 2
    node.nmt.state = "OPERATIONAL"
    # python-canopen's wait_for_reception() waits for a TPDO that comes after
    # the call: with two SYNCs sent first, a TPDO4 that came before the call
    # was missed. TPDO4 goes at every second SYNC: one SYNC at a time, until
    # the PDO's time stamp (set on every reception) says it came.
    before = node.tpdo[4].timestamp
    for _ in range(20):
        network.sync.transmit()
        node.tpdo[4].wait_for_reception(timeout=0.5)
        if node.tpdo[4].timestamp != before:
            break
    assert node.tpdo[4].timestamp != before, "no TPDO4 after 20 SYNCs"
    assert node.tpdo[4]["Position actual value"].raw == 0
    # The standard checks.
    with pytest.raises(SdoAbortedError) as e:
        node.sdo[0x1A03][0].raw = 0          # PDO still valid
    assert e.value.code == 0x06010000
    node.sdo[0x1803][1].raw = 0xC0000489
    node.sdo[0x1A03][0].raw = 0
    with pytest.raises(SdoAbortedError) as e:
        node.sdo[0x1A03][1].raw = 0x10000020  # device type: not mappable
    assert e.value.code == 0x06040041
    with pytest.raises(SdoAbortedError) as e:
        node.sdo[0x1A03][1].raw = 0x60410020  # wrong length
    assert e.value.code == 0x06040043
    node.sdo[0x1A03][1].raw = 0x60640020
    node.sdo[0x1A03][2].raw = 0x606C0020
    node.sdo[0x1A03][3].raw = 0x60410010
    with pytest.raises(SdoAbortedError) as e:
        node.sdo[0x1A03][0].raw = 3           # 80 bits
    assert e.value.code == 0x06040042
    nmt_reset(network, node, "RESET COMMUNICATION")
    assert node.sdo[0x1A03][0].raw == 4        # factory mapping back


# ---- CiA 402 -------------------------------------------------------------------------------
class Cyclic:
    """SYNC and an RPDO every period, sent from a thread (python-can's cyclic
    sending needs the can-bcm module, which the vcan guest does not load)."""

    def __init__(self, network, pdo, period=0.01):
        self.network, self.pdo, self.period = network, pdo, period
        self.stop_ev = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self.stop_ev.is_set():
            self.pdo.transmit()
            self.network.sync.transmit()
            self.stop_ev.wait(self.period)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop_ev.set()
        self.thread.join()


def drive(network, nid):
    node = remote(network, nid, BaseNode402)
    # A loaded machine under qemu (TCG): give the state changes time.
    node.TIMEOUT_SWITCH_STATE_FINAL = 5.0
    node.TIMEOUT_SWITCH_STATE_SINGLE = 2.0
    node.TIMEOUT_CHECK_TPDO = 1.0
    node.TIMEOUT_RESET_FAULT = 2.0
    node.TIMEOUT_SWITCH_OP_MODE = 2.0
    node.nmt.state = "PRE-OPERATIONAL"
    node.setup_402_state_machine()
    node.nmt.state = "OPERATIONAL"
    deadline = time.monotonic() + 2
    while node.state != "SWITCH ON DISABLED" and time.monotonic() < deadline:
        time.sleep(0.02)
    return node


@pytest.mark.parametrize("nid", range(1, 10))
def test_base_node_402_enable_and_back(network, nodes, nid, caplog):
    nodes.only(network, nid)
    caplog.set_level(logging.WARNING, logger="canopen")
    node = drive(network, nid)
    # The default PDOs carry what BaseNode402 looks for (controlword and mode
    # in an RPDO, statusword and mode display in a TPDO): it warns of nothing.
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []
    assert node.state == "SWITCH ON DISABLED"
    assert node.is_op_mode_supported("CYCLIC SYNCHRONOUS POSITION")
    assert node.is_op_mode_supported("PROFILED POSITION")
    assert not node.is_op_mode_supported("HOMING")
    node.state = "OPERATION ENABLED"
    assert node.state == "OPERATION ENABLED"
    assert node.sdo[0x6041].raw & 0x6F == 0x27
    node.state = "SWITCH ON DISABLED"
    assert node.state == "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


@pytest.mark.vcan
def test_csp_move_under_sync(network, nodes):
    nodes.only(network, 4)
    node = drive(network, 4)
    node.state = "OPERATION ENABLED"
    start = node.sdo[0x6064].raw
    target = start + 5000
    node.rpdo[2]["Target position"].raw = target
    with Cyclic(network, node.rpdo[2]):
        deadline = time.monotonic() + 5
        pos = start
        while time.monotonic() < deadline:
            node.tpdo[2].wait_for_reception(timeout=0.5)
            pos = node.tpdo[2]["Position actual value"].raw
            if abs(pos - target) < 200:
                break
        assert abs(pos - target) < 500, (start, pos, target)
        assert node.tpdo[3].wait_for_reception(timeout=5.0) is not None   # current, torque, temperature
        assert 0 < node.tpdo[3]["Temperature"].raw < 800   # 0.1 degC, below 80 degC
        assert node.tpdo[3]["Derated current cap"].raw == 1000
    node.state = "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


def test_target_past_the_limit_stops_there(network, nodes):
    nodes.only(network, 2)
    node = drive(network, 2)          # joint 2: 50 ... 310 deg, starts at 300
    node.emcy.reset()
    node.state = "OPERATION ENABLED"
    node.rpdo[2]["Target position"].raw = 330000
    with Cyclic(network, node.rpdo[2]):
        err = node.emcy.wait(0x8612, timeout=5.0)
        assert err is not None and err.code == 0x8612
        assert err.register & 0x20
        # It gets there (at 36 deg/s: 0.3 s on time; a loaded host runs slower) ...
        highest = 0
        deadline = time.monotonic() + 10.0
        top = arm.POS_MAX_MDEG[2]
        while time.monotonic() < deadline and highest < top - 500:
            node.tpdo[2].wait_for_reception(timeout=0.5)
            highest = max(highest, node.tpdo[2]["Position actual value"].raw)
        # ... and stays there: the demand never past 310 deg, the position
        # within the core's 20 mdeg of it (docs/firmware.md).
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline:
            node.tpdo[2].wait_for_reception(timeout=0.5)
            highest = max(highest, node.tpdo[2]["Position actual value"].raw)
        assert top - 500 <= highest <= top + 20
        assert node.sdo[0x6062].raw == top
        assert node.sdo[0x6041].raw & 0x0800       # internal limit active
        node.rpdo[2]["Target position"].raw = 300000
        cleared = node.emcy.wait(0x0000, timeout=5.0)
        assert cleared is not None
    node.state = "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


def test_fault_and_reset(network, nodes):
    nodes.only(network, 3)
    node = drive(network, 3)
    node.emcy.reset()
    node.state = "OPERATION ENABLED"
    nodes.signal(3, signal.SIGUSR1)        # the plant's encoder fails
    err = node.emcy.wait(0x7300, timeout=5.0)
    assert err is not None and err.register & 0x80
    deadline = time.monotonic() + 2
    while node.state != "FAULT" and time.monotonic() < deadline:
        time.sleep(0.02)
    assert node.state == "FAULT"
    assert node.sdo[0x603F].raw == 0x7300
    assert node.sdo[0x1003][1].raw & 0xFFFF == 0x7300
    nodes.signal(3, signal.SIGUSR1)        # encoder back
    time.sleep(0.1)
    node.reset_from_fault()
    assert node.state == "OPERATION ENABLED"
    assert node.sdo[0x1001].raw == 0
    node.state = "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


@pytest.mark.vcan
def test_heartbeat_loss_stops_and_holds_the_drive(network, nodes):
    """Factory 0x6007 = 3, 0x605A = 6: the drive quick-stops and holds, powered,
    says why (EMCY 0x8130, 0x603F), and enable operation goes on (16)."""
    nodes.only(network, 8)
    node = drive(network, 8)
    assert node.sdo[0x6007].raw == 3
    assert node.sdo[0x605A].raw == 6
    node.emcy.reset()
    node.state = "OPERATION ENABLED"
    for _ in range(3):                     # the host (node 0x7F) beats, then stops
        network.send_message(0x77F, b"\x05")
        time.sleep(0.1)
    err = node.emcy.wait(0x8130, timeout=5.0)
    assert err is not None and err.register & 0x10
    deadline = time.monotonic() + 2
    while node.state != "QUICK STOP ACTIVE" and time.monotonic() < deadline:
        time.sleep(0.02)
    assert node.state == "QUICK STOP ACTIVE"
    assert node.sdo[0x603F].raw == 0x8130
    assert node.sdo[0x6041].raw & 0x0080          # warning while the host is away
    time.sleep(0.5)
    assert node.state == "QUICK STOP ACTIVE"      # holding, powered
    resets = sum(1 for e in node.emcy.log if e.code == 0x0000)
    network.send_message(0x77F, b"\x05")          # the host is back: EMCY 0x0000
    deadline = time.monotonic() + 5
    while (sum(1 for e in node.emcy.log if e.code == 0x0000) == resets
           and time.monotonic() < deadline):
        time.sleep(0.02)
    assert sum(1 for e in node.emcy.log if e.code == 0x0000) > resets
    assert node.sdo[0x603F].raw == 0
    node.state = "OPERATION ENABLED"               # transition 16
    assert node.state == "OPERATION ENABLED"
    node.state = "SWITCH ON DISABLED"
    node.sdo[0x1016][1].raw = 0             # stop watching before the host goes quiet again
    node.nmt.state = "PRE-OPERATIONAL"


def test_profile_position_move(network, nodes):
    nodes.only(network, 5)
    node = drive(network, 5)
    node.op_mode = "PROFILED POSITION"            # through RPDO1, confirmed by TPDO1
    assert node.op_mode == "PROFILED POSITION"
    assert node.sdo[0x6061].raw == 1
    node.state = "OPERATION ENABLED"
    start = node.sdo[0x6064].raw
    node.sdo[0x6081].raw = 24000                  # 24 deg/s
    node.sdo[0x607A].raw = start - 6000
    node.controlword = 0x1F                       # new set-point
    deadline = time.monotonic() + 2
    while not node.sdo[0x6041].raw & 0x1000 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert node.sdo[0x6041].raw & 0x1000          # set-point acknowledged
    node.controlword = 0x0F
    deadline = time.monotonic() + 5
    while not node.sdo[0x6041].raw & 0x0400 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert node.sdo[0x6041].raw & 0x0400          # target reached
    assert abs(node.sdo[0x6064].raw - (start - 6000)) <= 500
    node.op_mode = "CYCLIC SYNCHRONOUS POSITION"
    assert node.sdo[0x6061].raw == 8
    node.state = "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


def test_torque_zero_refused_unless_still(network, nodes):
    nodes.only(network, 1)                        # joint 1: any position is a zero pose
    node = drive(network, 1)
    node.state = "OPERATION ENABLED"
    time.sleep(0.5)
    node.sdo[0x2030].raw = 1                      # still: accepted
    start = node.sdo[0x6064].raw
    node.sdo[0x6060].raw = 1
    node.sdo[0x607A].raw = start + 20000
    node.controlword = 0x1F
    time.sleep(0.2)
    with pytest.raises(SdoAbortedError) as e:
        node.sdo[0x2030].raw = 1                  # moving: refused
    assert e.value.code == 0x08000022
    node.controlword = 0x0F
    node.state = "SWITCH ON DISABLED"
    node.nmt.state = "PRE-OPERATIONAL"


# ---- the whole arm on one bus ----------------------------------------------------------------
@pytest.mark.vcan
def test_nine_nodes_share_the_bus(network, nodes):
    """All nine at once. No motion here, so the nodes tick every 10 ms: nine
    sanitized 1 kHz loops under qemu (TCG) on this machine starve each other."""
    nodes.only(network, *range(1, 10), tick_us=10000)
    code = {"big": 1, "small": 2, "finger": 3}
    remotes = {nid: remote(network, nid) for nid in range(1, 10)}
    for nid, node in remotes.items():
        assert node.sdo[0x1018][2].raw == code[KIND[nid]]
        assert node.sdo[0x1018][4].raw == nid          # serial number = node ID here
    network.nmt.state = "OPERATIONAL"                  # broadcast (node ID 0)
    for nid, node in remotes.items():
        assert heartbeat_state(node, "OPERATIONAL") == "OPERATIONAL", nid
    network.nmt.state = "PRE-OPERATIONAL"
    for nid, node in remotes.items():
        assert heartbeat_state(node, "PRE-OPERATIONAL") == "PRE-OPERATIONAL", nid


def heartbeat_state(node, want, timeout=10.0):
    """The state of the node's heartbeats, once it is want (or the last seen)."""
    deadline = time.monotonic() + timeout
    state = None
    while time.monotonic() < deadline and state != want:
        try:
            state = node.nmt.wait_for_heartbeat(timeout=1.0)
        except canopen.nmt.NmtError:
            state = None
    return state
