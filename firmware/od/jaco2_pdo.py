"""The PDO maps the host's master configures at bring-up: the one source.

The node boots with the default map of the object dictionary (jaco2_od.py,
RPDO_DEFAULT / TPDO_DEFAULT: the EDS files' DefaultValue). At bring-up the
host's master writes one of the maps below into every node over SDO
(docs/host.md, "Bring-up"). firmware/od/gen_od.py turns them into
  - build/gen/jaco2_pdo_map.hpp: the master's tables (what it writes, how it
    decodes each TPDO: entry sizes and byte offsets, what its frame budget
    counts),
  - one DCF per node and map (firmware/od/dcf/<map>/jaco2_node<N>.dcf, shipped:
    the EDS with ParameterValue = the value in force after bring-up),
  - the "PDO map the master configures" table of docs/protocol.md.
Nothing about these maps is written anywhere else by hand.

A map: title, then rpdo and tpdo, four each; a PDO is None (disabled: COB-ID
with bit 31) or (transmission type, [(index, sub), ...]). The entries' sizes
come from the objects' types in jaco2_od.py. Transmission type 1..240: the
TPDO is sent at every n-th SYNC; an RPDO is sent by the master at every n-th
SYNC and applied by the node at the next one.

The master configures the default map when its frame budget fits the SYNC
rate (docs/host.md, "Frame budget", gives the highest rate of each), else the
first other map that fits. "fast" is made for 400 Hz on 1 Mbit/s: status and
position every SYNC (400 Hz), the target every 2nd (200 Hz), velocity, current
and torque every 4th (100 Hz), temperature, accelerometer, derating, error and
mode every 40th (10 Hz). A field sent at a lower rate keeps its last value in
the master (and in the LCM status) until the next one.

A map with fd=True is for a CAN FD bus only (a PDO may then hold up to 64
bytes; the node refuses a mapping over 8 bytes on a classic bus, SDO abort
0x06040042): the master picks it when its bus carries FD frames and never on
a classic one. "fd" carries every field of a node in one TPDO every SYNC.

An RPDO written (ttype, entries, SHARED) is one frame from the master for
every node (CAN FD maps only): on COB-ID SHARED_RPDO_COB, a slot of the
entries' bytes per node in the order of the master's nodes (node N of the arm:
slot N - 1). Each node maps the whole frame: CiA 301 dummy entries (objects
0x0005-0x0007, UNSIGNED8/16/32) over the other nodes' slots, its own entries
in its slot; the master writes the same number of mapping entries into every
node (a node's unused sub-indices 0). "fd_shared" is made for 1 kHz: every
field of every node every SYNC in one TPDO each, every node's controlword and
target in one RPDO (docs/decisions.md, "CAN FD").
"""

# The shared RPDO's COB-ID: 0x200, the RPDO1 base (node ID 0 is no node).
SHARED_RPDO_COB = 0x200
SHARED = "shared"

# RPDO1 at every SYNC (controlword, target position): the standard and fd maps'
RPDO_EVERY_SYNC = [
    (1, [(0x6040, 0), (0x607A, 0)]),     # controlword, target position
    None,
    None,
    None,
]

# TPDO1 with every field of a node every SYNC, the other TPDOs off: the fd maps'
TPDO_EVERY_FIELD = [
    (1, [(0x6041, 0), (0x6061, 0), (0x6064, 0), (0x606C, 0), (0x6078, 0),
         (0x6077, 0), (0x2010, 0), (0x2011, 0), (0x603F, 0), (0x1001, 0),
         (0x2020, 1), (0x2020, 2), (0x2020, 3)]),   # 28 bytes: every field
    None,
    None,
    None,
]

MAPS = {
    "standard": dict(
        title="every SYNC: state, position, velocity, current, torque; "
              "every 10th: temperature, derating, error, accelerometer",
        rpdo=RPDO_EVERY_SYNC,
        tpdo=[
            (1, [(0x6041, 0), (0x6061, 0), (0x6064, 0)]),   # statusword, mode, position
            (1, [(0x606C, 0), (0x6078, 0), (0x6077, 0)]),   # velocity, current, torque
            (10, [(0x2010, 0), (0x2011, 0), (0x603F, 0), (0x1001, 0)]),  # thermal, error
            (10, [(0x2020, 1), (0x2020, 2), (0x2020, 3)]),  # accelerometer
        ],
    ),
    "fast": dict(
        title="for SYNC rates the standard map does not fit: every SYNC state and position; "
              "every 2nd the target; every 4th velocity, current, torque; every 40th "
              "temperature, accelerometer, derating, error, mode",
        rpdo=[
            (2, [(0x6040, 0), (0x607A, 0)]),     # controlword, target position
            None,
            None,
            None,
        ],
        tpdo=[
            (1, [(0x6041, 0), (0x6064, 0)]),                  # statusword, position
            (4, [(0x606C, 0), (0x6078, 0), (0x6077, 0)]),     # velocity, current, torque
            (40, [(0x2010, 0), (0x2020, 1), (0x2020, 2), (0x2020, 3)]),  # temp, accel
            (40, [(0x2011, 0), (0x603F, 0), (0x1001, 0), (0x6061, 0)]),  # derating, error, mode
        ],
    ),
    "fd": dict(
        title="every SYNC one TPDO with every field (state, mode, position, "
              "velocity, current, torque, temperature, derating, error, accelerometer) "
              "and the target",
        fd=True,
        rpdo=RPDO_EVERY_SYNC,
        tpdo=TPDO_EVERY_FIELD,
    ),
    "fd_shared": dict(
        title="every SYNC one TPDO per node with every field, and one RPDO from the master "
              "with every node's controlword and target",
        fd=True,
        rpdo=[
            (1, [(0x6040, 0), (0x607A, 0)], SHARED),   # 6 bytes a node, 54 for nine
            None,
            None,
            None,
        ],
        tpdo=TPDO_EVERY_FIELD,
    ),
}

# The map the master configures unless told otherwise.
DEFAULT_MAP = "standard"
