"""After the ARM image lost the bus (tests/arm/mixed_arm.sh, step 8): reads
its statusword, error code and position with python-canopen and checks that
it holds, powered, where it was: quick stop active (statusword & 0x6F ==
0x07), 0x603F = 0x8130 (the host's heartbeat lost; read again until it is,
for up to 20 s: before, it may still be the command timeout's 0x8A00),
0x6064 within 1 deg of the goal.

    build/venv/bin/python tests/arm/read_held.py BUS_PATH N EDS GOAL_DEG
"""
import sys
import time

import canopen


WITHIN_S = 20.0   # how long 0x603F may take to say so, from the first read


def main() -> int:
    path, n, eds, goal_deg = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    net = canopen.Network()
    net.connect(interface="jaco2sim", channel=path)
    try:
        node = net.add_node(n, eds)
        node.sdo.RESPONSE_TIMEOUT = 5.0
        node.sdo.MAX_RETRIES = 2
        t0 = time.monotonic()
        seen = []
        while True:   # until the error code is the host's lost heartbeat, or WITHIN_S
            sw, err, pos = node.sdo[0x6041].raw, node.sdo[0x603F].raw, node.sdo[0x6064].raw
            if not seen or seen[-1][1] != err:
                seen.append((time.monotonic() - t0, err))
            if err == 0x8130 or time.monotonic() - t0 > WITHIN_S:
                break
            time.sleep(0.2)
    finally:
        net.disconnect()
    print(f"  the image after losing the bus: statusword 0x{sw:04X}, 0x603F 0x{err:04X}, "
          f"0x6064 {pos} mdeg; 0x603F read " +
          ", ".join(f"0x{e:04X} at {t:.1f} s" for t, e in seen))
    bad = []
    if sw & 0x6F != 0x07:
        bad.append(f"statusword 0x{sw:04X} is not quick stop active (powered, holding)")
    if err != 0x8130:
        bad.append(f"0x603F 0x{err:04X}, expected 0x8130 (heartbeat of the host lost)")
    if abs(pos - goal_deg * 1000) > 1000:
        bad.append(f"0x6064 {pos} mdeg: not held at {goal_deg} deg")
    for b in bad:
        print("  FAIL", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
