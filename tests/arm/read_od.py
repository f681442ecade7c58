"""Reads the OD of the ARM image (node N) and of a Linux node of the same
actuator type with python-canopen over the simulated bus (python-can's
jaco2sim interface), prints them, and checks the image's against its EDS
and the Linux node's. Part of tests/arm/mixed_arm.sh.

    build/venv/bin/python tests/arm/read_od.py BUS_PATH N PEER EDS GOAL_DEG

Exit status 0 when every check holds; each failed check is printed.
"""
import sys

import canopen


def main() -> int:
    path, n, peer, eds, goal_deg = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], \
        float(sys.argv[5])
    net = canopen.Network()
    net.connect(interface="jaco2sim", channel=path)
    bad = []
    try:
        image = net.add_node(n, eds)
        linux = net.add_node(peer, eds)
        for node in (image, linux):
            node.sdo.RESPONSE_TIMEOUT = 5.0
            node.sdo.MAX_RETRIES = 2
        od = image.object_dictionary

        def read(node, index, sub=None):
            return node.sdo[index].raw if sub is None else node.sdo[index][sub].raw

        rows = [("device type 0x1000", 0x1000, None), ("vendor ID 0x1018:1", 0x1018, 1),
                ("product code 0x1018:2", 0x1018, 2), ("revision 0x1018:3", 0x1018, 3),
                ("heartbeat time 0x1017", 0x1017, None), ("statusword 0x6041", 0x6041, None),
                ("position actual 0x6064", 0x6064, None),
                ("position limit min 0x607D:1", 0x607D, 1),
                ("position limit max 0x607D:2", 0x607D, 2)]
        got = {}
        for name, index, sub in rows:
            got[(index, sub)] = (read(image, index, sub), read(linux, index, sub))
            print(f"  {name:30s} image (node {n}): {got[(index, sub)][0]!r:>12}"
                  f"   linux node {peer}: {got[(index, sub)][1]!r:>12}")
        for index, sub in ((0x1000, None), (0x1018, 1), (0x1018, 2)):
            want = od[index].default if sub is None else od[index][sub].default
            if got[(index, sub)][0] != want:
                bad.append(f"0x{index:04X}:{sub}: image {got[(index, sub)][0]}, EDS {want}")
        for index, sub in ((0x1000, None), (0x1018, 1), (0x1018, 2), (0x1018, 3)):
            if got[(index, sub)][0] != got[(index, sub)][1]:
                bad.append(f"0x{index:04X}:{sub}: image {got[(index, sub)][0]}, "
                           f"linux node {got[(index, sub)][1]}")
        pos = got[(0x6064, None)][0]
        if abs(pos - goal_deg * 1000) > 1000:
            bad.append(f"0x6064: the image is at {pos} mdeg, the goal {goal_deg} deg")
        lo, hi = got[(0x607D, 1)][0], got[(0x607D, 2)][0]
        if not lo <= pos <= hi:
            bad.append(f"0x6064 {pos} outside 0x607D {lo} ... {hi}")
    finally:
        net.disconnect()
    for b in bad:
        print("  FAIL", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
