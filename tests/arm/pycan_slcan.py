"""python-can's own `slcan` interface against the ARM image's UART (qemu's
-serial pty): the adapter's version and serial number, then an SDO upload of
0x1000 from node N and its answer. Part of tests/arm/mixed_arm.sh; needs
pyserial (tests/requirements.txt).

    build/venv/bin/python tests/arm/pycan_slcan.py /dev/pts/K N

Exit status 0 when the image answered both commands and the SDO request.
"""
import sys
import time

import can


def main() -> int:
    tty, n = sys.argv[1], int(sys.argv[2])
    bus = can.Bus(interface="slcan", channel=tty, bitrate=1000000, sleep_after_open=0.2)
    bad = []
    try:
        hw_sw = bus.get_version(5.0)
        serial = bus.get_serial_number(5.0)
        print(f"  the image as an SLCAN adapter: version {hw_sw}, serial number {serial!r}")
        if hw_sw == (None, None) or serial is None:
            bad.append("no answer to V or N")
        bus.send(can.Message(arbitration_id=0x600 + n, is_extended_id=False,
                             data=bytes([0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0])))
        answer = None
        end = time.monotonic() + 20
        while answer is None and time.monotonic() < end:
            m = bus.recv(1.0)
            if m is not None and m.arbitration_id == 0x580 + n:
                answer = m
        print(f"  SDO upload 0x1000 from node {n}: {answer}")
        if answer is None or answer.data[0] != 0x43 or answer.data[1:4] != bytes([0x00, 0x10, 0x00]):
            bad.append(f"no expedited SDO answer for 0x1000: {answer}")
    finally:
        bus.shutdown()
    for b in bad:
        print("  FAIL", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
