"""The jaco2 LCM types (host/lcmtypes/*.lcm) as lcm-gen generates them.

Every type round-trips through the generated Python code with every field
set to a value other than its default; a message of another type or a
truncated one is refused; what the generated C and C++ code encode
(build/tests/host/lcm_sample) Python decodes to the values that were put in;
the Java classes for lcm-spy are in their jar. Run by `make test`.
"""
import glob
import math
import os
import subprocess
import sys
import zipfile

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GEN = os.path.join(ROOT, "build", "gen", "lcmtypes")
sys.path.insert(0, os.path.join(GEN, "python"))

import jaco2  # noqa: E402  (generated)

TYPE_NAMES = sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(ROOT, "host", "lcmtypes", "*.lcm")))


def test_every_lcm_file_was_generated():
    assert TYPE_NAMES == ["arm_status_t", "command_t", "event_t"]
    for name in TYPE_NAMES:
        assert hasattr(jaco2, name), name
        assert os.path.exists(os.path.join(GEN, "c", "jaco2_%s.h" % name))
        assert os.path.exists(os.path.join(GEN, "cpp", "jaco2", "%s.hpp" % name))
        assert os.path.exists(os.path.join(GEN, "java", "jaco2", "%s.java" % name))


def plain(v):
    """Decoded arrays come back as tuples; compare them as lists."""
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    return v


def decode(cls, data):
    msg = cls.decode(data)
    for field in cls.__slots__:
        setattr(msg, field, plain(getattr(msg, field)))
    return msg


def scalar(typename, k):
    """A value of the LCM type that is not the default, different per k."""
    return {
        "int8_t": (k % 100) - 50 or 1,
        "int16_t": -1000 - k,
        "int32_t": -100000 - k,
        "int64_t": 1700000000000000 + k,
        "float": 0.5 + k,
        "double": math.pi * (k + 1),
        "boolean": k % 2 == 0,
        "string": "joint %d \u00b0C" % k,
    }[typename]


def filled(cls):
    msg = cls()
    k = 0
    for name, typ, dims in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
        if typ == "boolean" and not dims:  # a lone flag: not its default (False)
            setattr(msg, name, True)
            k += 1
            continue
        if typ == "byte":
            assert dims is not None and len(dims) == 1
            setattr(msg, name, bytes((k + i) % 256 for i in range(dims[0])))
            k += 1
            continue

        def build(d):
            nonlocal k
            if not d:
                k += 1
                return scalar(typ, k)
            return [build(d[1:]) for _ in range(d[0])]

        setattr(msg, name, build(dims or []))
    return msg


@pytest.mark.parametrize("name", TYPE_NAMES)
def test_utime_first(name):
    cls = getattr(jaco2, name)
    assert cls.__slots__[0] == "utime"
    assert cls.__typenames__[0] == "int64_t"


@pytest.mark.parametrize("name", TYPE_NAMES)
def test_round_trip(name):
    cls = getattr(jaco2, name)
    msg = filled(cls)
    data = msg.encode()
    back = decode(cls, data)
    for field in cls.__slots__:
        assert getattr(back, field) == getattr(msg, field), field
        # and not merely the defaults
        assert getattr(back, field) != getattr(cls(), field), field
    assert back.encode() == data


@pytest.mark.parametrize("name", TYPE_NAMES)
def test_refuses_other_types_and_truncation(name):
    cls = getattr(jaco2, name)
    data = filled(cls).encode()
    with pytest.raises(ValueError):
        cls.decode(b"\0" * 8 + data[8:])  # wrong fingerprint
    for other in TYPE_NAMES:
        if other != name:
            with pytest.raises(ValueError):
                cls.decode(getattr(jaco2, other)().encode())
    with pytest.raises(Exception):
        cls.decode(data[: len(data) // 2])


def test_constants():
    s = jaco2.arm_status_t
    assert (s.DRIVE_STATE_UNKNOWN, s.DRIVE_STATE_OPERATION_ENABLED, s.DRIVE_STATE_FAULT) == (-1, 4, 7)
    assert [s.LIMIT_POSITION_MIN, s.LIMIT_POSITION_MAX, s.LIMIT_SPEED, s.LIMIT_CURRENT, s.LIMIT_THERMAL] == [1, 2, 4, 8, 16]
    assert (s.NMT_LOST, s.NMT_OPERATIONAL, s.NMT_PRE_OPERATIONAL) == (-1, 5, 127)
    assert (s.CAN_STATE_ERROR_ACTIVE, s.CAN_STATE_ERROR_PASSIVE, s.CAN_STATE_BUS_OFF) == (0, 1, 2)
    e = jaco2.event_t
    kinds = [e.KIND_EMCY, e.KIND_NODE_LOST, e.KIND_NODE_BACK, e.KIND_FAULT, e.KIND_FAULT_RESET,
             e.KIND_NODE_RESET, e.KIND_QUICK_STOP, e.KIND_REFUSED, e.KIND_INFO, e.KIND_ACCEPTED,
             e.KIND_DONE, e.KIND_FAILED]
    assert len(set(kinds)) == len(kinds)
    c = jaco2.command_t
    ckinds = [c.KIND_MOVE_JOINTS, c.KIND_MOVE_FINGERS, c.KIND_RESET_POSITION, c.KIND_ZERO_TORQUE,
              c.KIND_STOP, c.KIND_FAULT_RESET]
    assert len(set(ckinds)) == len(ckinds)


def test_array_sizes():
    s = jaco2.arm_status_t()
    assert len(s.joint_position_deg) == 6 and len(s.finger_position_mm) == 3
    assert len(s.joint_accel_m_s2) == 6 and all(len(r) == 3 for r in s.joint_accel_m_s2)
    assert len(s.node_nmt_state) == 9 and len(s.node_pdo_age_us) == 9
    assert len(s.node_can_state) == 9 and len(s.node_bus_off_count) == 9
    assert len(s.ee_position_m) == 3 and len(s.ee_quaternion_xyzw) == 4


def samples():
    exe = os.path.join(ROOT, "build", "tests", "host", "lcm_sample")
    out = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        name, c_hex, cxx_hex = line.split()
        rows[name] = (bytes.fromhex(c_hex), bytes.fromhex(cxx_hex))
    return rows


def test_c_and_cxx_encode_what_python_decodes():
    rows = samples()
    assert sorted(rows) == TYPE_NAMES
    for name, (c_bytes, cxx_bytes) in rows.items():
        assert c_bytes == cxx_bytes, name
        assert getattr(jaco2, name).decode(c_bytes).encode() == c_bytes, name

    s = decode(jaco2.arm_status_t, rows["arm_status_t"][0])
    assert s.utime == 1700000000123456 and s.sync_count == 42 and s.cycle_period_us == 10000
    assert s.joint_position_deg == [180.0 + i for i in range(6)]
    assert s.joint_speed_cap_deg_s == [36.0] * 3 + [48.0] * 3
    assert s.joint_accel_m_s2[4] == pytest.approx([4.0, 4.1, 4.2])
    assert s.joint_accel_expected_m_s2[5] == pytest.approx([-5.0, -5.1, -5.2])
    assert s.joint_drive_state == [4, 4, 7, 4, 4, 4]
    assert s.joint_statusword == [0x0637] * 6
    assert s.joint_fault_code[2] == 0x4310 and s.joint_active_limits[1] == s.LIMIT_POSITION_MIN
    assert s.finger_position_mm == pytest.approx([0.0, 6.3, 12.6])
    assert s.finger_current_cap_A == [1.4] * 3
    assert s.node_nmt_state == [5] * 8 + [-1] and s.node_heartbeat_age_ms[8] == 80
    assert s.node_pdo_age_us == [1000 * i for i in range(8)] + [-1]
    assert s.node_can_state == [0, 0, 0, s.CAN_STATE_ERROR_PASSIVE] + [0] * 4 + [s.CAN_STATE_BUS_OFF]
    assert s.node_bus_off_count == [0] * 8 + [300]
    assert s.run_id & 0xFFFFFFFFFFFFFFFF == 0xFEDCBA9876543210
    assert s.ee_position_m == [0.41, 0.2595142, 0.0840275] and s.ee_quaternion_xyzw == [0, 0, 0, 1.0]
    assert s.bus_load_percent == 37.5 and s.bus_frames_rx == 123456789012 and s.bus_errors == 3
    assert (s.host_pid, s.host_bus, s.host_accepts_commands) == (4242, "sim:/tmp/jaco2.bus", True)

    e = decode(jaco2.event_t, rows["event_t"][0])
    assert (e.kind, e.node_id, e.emcy_error_code, e.error_register) == (e.KIND_FAULT, 3, 0x4310, 9)
    assert e.emcy_data == bytes([1, 2, 3, 0xFE, 0xFF])
    assert e.text == "node 3 (joint 3) fault: over-temperature 81.2 degC"
    assert e.run_id == 0x0123456789ABCDEF
    assert e.clock_us == 86400000123

    c = decode(jaco2.command_t, rows["command_t"][0])
    assert (c.seq, c.kind, c.speed_fraction, c.run_id) == (7, c.KIND_MOVE_JOINTS, 0.5, -2)
    assert c.joint_target_deg == [90.0, 100.0, 110.0, 120.0, 130.0, 140.0]
    assert c.joint_mask == [True, False, True, False, True, False]
    assert c.finger_target_mm == [18.9] * 3 and c.finger_mask == [True] * 3


def test_java_jar_for_lcm_spy():
    with zipfile.ZipFile(os.path.join(GEN, "jaco2_lcmtypes.jar")) as jar:
        names = set(jar.namelist())
    for name in TYPE_NAMES:
        assert "jaco2/%s.class" % name in names


JAVA_DECODER = r"""
import jaco2.*;
import java.io.*;

public class DecodeSample {
    static byte[] hex(String s) {
        byte[] b = new byte[s.length() / 2];
        for (int i = 0; i < b.length; i++)
            b[i] = (byte) Integer.parseInt(s.substring(2 * i, 2 * i + 2), 16);
        return b;
    }
    public static void main(String[] a) throws IOException {
        PrintStream out = new PrintStream(new FileOutputStream(FileDescriptor.out), true, "UTF-8");
        arm_status_t s = new arm_status_t(hex(a[0]));
        event_t e = new event_t(hex(a[1]));
        command_t c = new command_t(hex(a[2]));
        out.println(s.utime + " " + s.joint_position_deg[5] + " " + s.joint_accel_m_s2[4][2]
            + " " + s.node_nmt_state[8] + " " + s.bus_frames_rx + " " + Long.toHexString(s.run_id)
            + " " + s.node_can_state[8] + " " + s.node_pdo_age_us[7]);
        out.println(e.node_id + " " + e.emcy_error_code + " " + Long.toHexString(e.run_id) + " " + e.text);
        out.println(c.seq + " " + c.joint_target_deg[5] + " " + c.joint_mask[1]);
    }
}
"""


def test_java_decodes_what_c_encodes(tmp_path):
    """The classes lcm-spy loads read the bytes the host's C/C++ code writes."""
    import shutil
    import site

    if not shutil.which("javac"):
        pytest.fail("javac missing (openjdk-17-jdk-headless, see .ci/deps.sh)")
    lcm_jar = os.path.join(site.getsitepackages()[0], "share", "java", "lcm.jar")
    cp = os.pathsep.join([lcm_jar, os.path.join(GEN, "jaco2_lcmtypes.jar"), str(tmp_path)])
    (tmp_path / "DecodeSample.java").write_text(JAVA_DECODER)
    subprocess.run(["javac", "-nowarn", "-cp", cp, "-d", str(tmp_path), str(tmp_path / "DecodeSample.java")],
                   check=True)
    rows = samples()
    out = subprocess.run(["java", "-cp", cp, "DecodeSample"] + [rows[n][0].hex() for n in
                         ("arm_status_t", "event_t", "command_t")],
                         check=True, capture_output=True, text=True, encoding="utf-8").stdout.splitlines()
    assert out[0] == "1700000000123456 185.0 4.2 -1 123456789012 fedcba9876543210 2 7000"
    assert out[1] == "3 17168 123456789abcdef node 3 (joint 3) fault: over-temperature 81.2 degC"
    assert out[2] == "7 140.0 false"
