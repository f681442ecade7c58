"""The project's Python packages on a real vcan bus (run by test_canutils.sh).

Prints one line per check, "ok NAME" or "FAIL NAME: why". The frames on the
bus are checked by the caller's candump, in this order:
  vcan0 1A2B3C4D#0102030405060708      (python-can, extended id)
  vcan1 0C3##1<64 bytes>               (python-can, CAN FD with BRS)
  vcan0 456#CAFE                       (cansend, python-can receives)
  vcan1 12345678##1<48 bytes>          (cansend, python-can receives)
"""
import subprocess
import sys
import time


def report(ok, name, why=""):
    print(f"ok {name}" if ok else f"FAIL {name}: {why}", flush=True)
    return ok


try:
    import can
    import canopen
    import lcm
except Exception as exc:  # noqa: BLE001 -- any import failure is the answer
    report(False, "import can, canopen, lcm", repr(exc))
    sys.exit(1)
report(True, f"import can ({can.__version__}), canopen ({canopen.__version__}), lcm")

FD64 = bytes(((i * 7 + 3) & 255) for i in range(64))

# python-can sends: candump (the caller) must see exactly these.
with can.Bus(interface="socketcan", channel="vcan0") as bus:
    bus.send(can.Message(arbitration_id=0x1A2B3C4D, is_extended_id=True,
                         data=bytes(range(1, 9))))
with can.Bus(interface="socketcan", channel="vcan1", fd=True) as bus:
    bus.send(can.Message(arbitration_id=0x0C3, is_extended_id=False, is_fd=True,
                         bitrate_switch=True, data=FD64))

# cansend sends, python-can receives.
with can.Bus(interface="socketcan", channel="vcan0",
             can_filters=[{"can_id": 0x456, "can_mask": 0x7FF, "extended": False}]) as bus:
    subprocess.run(["cansend", "vcan0", "456#CAFE"], check=True)
    msg = bus.recv(timeout=10.0)
    report(msg is not None and msg.arbitration_id == 0x456 and not msg.is_extended_id
           and bytes(msg.data) == b"\xca\xfe",
           "cansend 456#CAFE -> python-can receives it", repr(msg))
with can.Bus(interface="socketcan", channel="vcan1", fd=True) as bus:
    subprocess.run(["cansend", "vcan1", "12345678##1" + FD64[:48].hex()], check=True)
    msg = bus.recv(timeout=10.0)
    report(msg is not None and msg.arbitration_id == 0x12345678 and msg.is_extended_id
           and msg.is_fd and msg.bitrate_switch and bytes(msg.data) == FD64[:48],
           "cansend of a CAN FD frame (48 bytes, BRS) -> python-can receives it", repr(msg))

# Periodic sending: python-can's socketcan interface hands it to the kernel's
# broadcast manager (can-bcm); another socket sees the frames come.
with can.Bus(interface="socketcan", channel="vcan0",
             can_filters=[{"can_id": 0x5C5, "can_mask": 0x7FF, "extended": False}]) as rx, \
        can.Bus(interface="socketcan", channel="vcan0") as tx:
    task = tx.send_periodic(can.Message(arbitration_id=0x5C5, is_extended_id=False,
                                        data=b"\x01\x02\x03"), period=0.02)
    seen = []
    deadline = time.monotonic() + 10.0
    while len(seen) < 3 and time.monotonic() < deadline:
        msg = rx.recv(timeout=1.0)
        if msg is not None:
            seen.append(msg)
    task.stop()
    bcm = type(task).__module__ + "." + type(task).__name__
    report(len(seen) == 3 and all(bytes(m.data) == b"\x01\x02\x03" for m in seen)
           and "socketcan" in bcm,
           "python-can send_periodic through can-bcm: 3 periodic frames seen",
           f"{len(seen)} frames, task {bcm}")

# LCM on lo: needs the multicast route; ttl=0 keeps it on this machine.
got = []
lc = lcm.LCM()   # LCM's default URL, the project's (ttl=0: host/telemetry/telemetry.hpp)
lc.subscribe("VCAN_SELFTEST", lambda channel, data: got.append((channel, data)))
deadline = time.monotonic() + 10.0
payload = b"vcan runner " + bytes(range(32))
while not got and time.monotonic() < deadline:
    lc.publish("VCAN_SELFTEST", payload)
    lc.handle_timeout(200)
report(got[:1] == [("VCAN_SELFTEST", payload)],
       "LCM publish and subscribe over lo (udpm ttl=0)", repr(got[:1]))
