"""From the nodes' raw units to physical ones: the one table.

The object dictionary (jaco2_od.py) gives every object its raw unit (`unit=`:
"0.001 deg", "0.1 degC", "per mille of 0x6075" ...). This table says what each
raw unit is in physical units: physical = raw x factor. firmware/od/gen_od.py
turns it into
  - build/gen/jaco2_units.hpp: the host's factors (the LCM status and the
    commands it takes are converted with them, host/telemetry/telemetry.cpp),
  - the DBC files (firmware/od/dbc/jaco2_<map>.dbc: each signal's factor and
    unit),
  - the Unit= and Factor= keys of the EDS files and DCFs (docs/decisions.md,
    "Units in the EDS"),
  - the units table of docs/protocol.md.
No factor of these is written anywhere else by hand.

UNITS: name (the C++ constant units::NAME), raw unit, physical unit, factor.
"per mille of 0xNNNN" is 1/1000 of that object's value, so its factor is
permille x the object's own value (per actuator kind: 0x6075 in mA, 0x6076 in
mNm) x that object's unit's factor; the DBC and the EDS use the factory values,
the host the values it reads from each node after the bring-up (the same
unless a node was changed).

FINGER: a finger node's positions and velocities are of its finger motor
(0.001 deg of the motor); the finger's travel in mm is the motor's angle over
the motor degrees per mm of travel (jaco2_arm.py: the seed's finger travel in
motor degrees over the same travel in mm).
"""
from fractions import Fraction as F
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import jaco2_arm as arm  # noqa: E402

UNITS = [
    ("deg", "0.001 deg", "deg", F(1, 1000)),
    ("deg_s", "0.001 deg/s", "deg/s", F(1, 1000)),
    ("degC", "0.1 degC", "\u00b0C", F(1, 10)),
    ("m_s2", "mm/s2", "m/s\u00b2", F(1, 1000)),
    ("A", "mA", "A", F(1, 1000)),
    ("Nm", "mNm", "N\u00b7m", F(1, 1000)),
    ("permille", "per mille", "", F(1, 1000)),
    ("ms", "ms", "ms", F(1)),
    ("ms_100us", "100 us", "ms", F(1, 10)),
    ("rpm", "rpm", "rpm", F(1)),
]

# The finger nodes' positions and velocities as finger travel.
FINGER = [
    ("finger_mm", "0.001 deg", "mm", F(1, 1000) / arm.FINGER_MOTOR_DEG_PER_MM),
    ("finger_mm_s", "0.001 deg/s", "mm/s", F(1, 1000) / arm.FINGER_MOTOR_DEG_PER_MM),
]
FINGER_KIND = "finger"

# The ASCII spelling of each physical unit, for files and text that stay ASCII
# (C++ comments, the EDS files).
ASCII = {"\u00b0C": "degC", "m/s\u00b2": "m/s2", "N\u00b7m": "Nm"}
