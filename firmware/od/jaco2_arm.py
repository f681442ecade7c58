"""The JACO2 arm's numbers: the one source.

Every figure of the vendor's specification guide ("the seed", JACO2 6 DOF
advanced specification guide; "seed line N" is the line of its text copy) and
every decision this project took on them is written here once, in the seed's
own units. firmware/od/gen_arm.py turns it into
  - build/gen/jaco2_arm.h: one header for C11 and C++17 (JACO2_* macros and
    table initialisers), used by the firmware's tables (fw_config.c), the
    benches, the self-test, the host (planner, kinematics, telemetry) and the
    simulator (sim/physics);
  - docs/arm.md: the arm's tables (shipped; suite od_generated compares it
    with a fresh generation, `make od-update` refreshes it).
firmware/od/jaco2_od.py takes the object dictionary's caps, limits and rated
values from here. Derived units (mdeg, mdeg/s, mA, dC, rad, rpm) are computed
below, never written again. Python tests import this module.
Standard library only.
"""
from fractions import Fraction as F
import math

KINDS = ("big", "small", "finger")          # index = fw_actuator_type_t = co_od_kind_t
KIND_NODES = {"big": (1, 2, 3), "small": (4, 5, 6), "finger": (7, 8, 9)}
NODES = tuple(range(1, 10))                 # node 1..6 joints 1..6, 7..9 fingers 1..3
JOINTS = tuple(range(1, 7))


def kind_of(node):
    """The actuator kind of node 1..9."""
    for k, ns in KIND_NODES.items():
        if node in ns:
            return k
    raise ValueError(f"no node {node}")


# ---- seed lines 66-72: "Recommended maximum actuators utilization" ----------
# Seed line 69, "Maximum RPM": 6 RPM / 8 RPM (the fingers' "600RPM" is not
# used: docs/decisions.md, "Finger speed").
SEED_MAX_RPM = {"big": 6, "small": 8}
# Seed line 70, "Maximum Command/sec": 36 deg/s / 48 deg/s / "30 mm / sec
# 10800 deg / sec" (the 10 800 is the 30 mm/s rounded: docs/decisions.md).
SEED_MAX_DEG_S = {"big": 36, "small": 48}
SEED_FINGER_MAX_MM_S = 30
# Seed line 71, "Maximum repetitive Current", A.
SEED_MAX_CURRENT_A = {"big": "1.5", "small": "1.6", "finger": "1.4"}
# Seed line 72, "Maximum temperature", degC (every kind).
SEED_MAX_TEMP_C = 80

# ---- seed lines 82-102: software position limits ------------------------------
# Seed lines 86-92, actuators 1-6, degrees.
SEED_JOINT_LIMITS_DEG = {1: (-10000, 10000), 2: (50, 310), 3: (19, 341),
                         4: (-10000, 10000), 5: (-10000, 10000), 6: (-10000, 10000)}
# Seed lines 98-102, fingers 1-3: 0 mm (0 deg) ... 18.9 mm (6800 deg) of the
# finger motor.
SEED_FINGER_TRAVEL_MM = "18.9"
SEED_FINGER_TRAVEL_DEG = 6800

# ---- seed lines 109-115: positions ---------------------------------------------
# Seed line 111, "Reset position", degrees of joints 1-6.
SEED_RESET_POSE_DEG = (180, 180, 180, 180, 180, 180)
# Seed line 115, torque-sensor zero: [*, 180, 180, 0, 0, 180] suggested (None:
# any position), the set zero position [180, ...] also good.
SEED_TORQUE_ZERO_POSE_DEG = (None, 180, 180, 0, 0, 180)
SEED_TORQUE_ZERO_ALT_DEG = SEED_RESET_POSE_DEG

# ---- seed lines 125-142: "Robot length values (meters)", alternate parameters --
SEED_LENGTHS_M = {            # name: (metres, seed line, what)
    "D1": ("0.2755", 126, "base to elbow"),
    "D2": ("0.4100", 127, "arm length"),
    "D3": ("0.2073", 128, "front arm length"),
    "D4": ("0.0741", 129, "first wrist length"),
    "D5": ("0.0741", 130, "second wrist length"),
    "D6": ("0.1600", 131, "wrist to center of the hand"),
    "e2": ("0.0098", 132, "joint 3-4 lateral offset"),
}
# Seed line 135, aa (the wrist's bend angle), degrees.
SEED_WRIST_ANGLE_DEG = 30

# ---- seed lines 155-170: classic DH parameters and the angle conversion ------
# Rows i = 1..6: (alpha, a, d) as the seed writes them, symbolically; "2*aa"
# where the seed prints "2*pi" on rows 4 and 5 (docs/decisions.md, "The DH
# table's alpha"). Read as classic (distal) DH (docs/decisions.md).
SEED_DH = (("pi/2", "0", "D1"), ("pi", "D2", "0"), ("pi/2", "0", "-e2"),
           ("2*aa", "0", "-d4b"), ("2*aa", "0", "-d5b"), ("pi", "0", "-d6b"))
# Seed lines 165-170: Q(JACO2) = sign * Q(DH) + offset_deg, joints 1-6.
SEED_ANGLE_MAP = ((-1, 0), (1, 90), (1, -90), (1, 0), (1, 180), (1, -90))

# ---- seed lines 191-203: inertial parameters ----------------------------------
SEED_MASSES_KG = (("m0", "0.64"), ("m1", "0.60"), ("m2", "0.57"), ("m3", "0.60"),
                  ("m4", "0.37"), ("m5", "0.37"), ("m6", "0.37"), ("mH", "0.68"))
# Seed line 203: "From Joint 6 to center of mass of the hand: ~8.5 cm".
SEED_HAND_COM_FROM_J6_M = "0.085"

# ---- the project's decisions (docs/decisions.md) -------------------------------
# Finger speed: the largest whole rpm of the finger motor not above 30 mm/s
# (decided by the lead; docs/decisions.md "Finger speed"). Computed below.
# Rated torque of 0x6076, N*m: not in the seed; a scale for 0x6077 only
# (docs/decisions.md "0x6076 (rated torque) is not in the seed").
RATED_TORQUE_NM = {"big": 30, "small": 7, "finger": 1}
# Thermal model defaults of the firmware (docs/firmware.md, "Thermal"): derating
# starts at 70 degC (0 % at the seed's 80 degC), a fault reset needs 10 degC
# below the maximum, winding time constant 30 s, steady rise 8 degC per A^2.
DERATE_START_C = 70
TEMP_HYST_C = 10
THERMAL_TAU_S = 30
THERMAL_RISE_C_PER_A2 = 8
# The reference plant of each kind, the plant the firmware's default gains are
# tuned on (docs/firmware.md, "Reference plants and default gains"; the plant
# is sim/physics/ref_plant.c): dv/dt = k*i - v/tau - load, torque = kt*i.
# k: output acceleration per mA, mdeg/s^2 per mA (10x the default
# acceleration limit at the current cap); tau: viscous friction time
# constant, s; kt: what its torque sensor reads per mA, mNm per mA.
REF_PLANT_K_ACC = {"big": 1000, "small": 1500, "finger": 300000}
REF_PLANT_TAU_S = "0.2"
REF_PLANT_KT_MNM_PER_MA = {"big": 10, "small": 10, "finger": "0.5"}

# ==== derived (never written by hand elsewhere) =================================
MDEG_S_PER_RPM = 6000                       # 1 rpm = 360 deg / 60 s


def _exact(x):
    return F(x)


def _int(x):
    f = F(x)
    if f.denominator != 1:
        raise SystemExit(f"jaco2_arm: {x} is not a whole number")
    return int(f)


FINGER_MOTOR_DEG_PER_MM = F(SEED_FINGER_TRAVEL_DEG) / F(SEED_FINGER_TRAVEL_MM)
# 30 mm/s of finger travel in mdeg/s of the finger motor (10 793 650.79...).
FINGER_30MM_S_MDEG_S = F(SEED_FINGER_MAX_MM_S) * FINGER_MOTOR_DEG_PER_MM * 1000

for _k in ("big", "small"):
    if SEED_MAX_RPM[_k] * MDEG_S_PER_RPM != SEED_MAX_DEG_S[_k] * 1000:
        raise SystemExit(f"jaco2_arm: the seed's {_k} rpm and deg/s disagree")

SPEED_CAP_RPM = dict(SEED_MAX_RPM, finger=math.floor(FINGER_30MM_S_MDEG_S / MDEG_S_PER_RPM))
SPEED_CAP_MDEG_S = {k: SPEED_CAP_RPM[k] * MDEG_S_PER_RPM for k in KINDS}
CURRENT_CAP_MA = {k: _int(F(SEED_MAX_CURRENT_A[k]) * 1000) for k in KINDS}
TEMP_MAX_DC = SEED_MAX_TEMP_C * 10
RATED_TORQUE_MNM = {k: RATED_TORQUE_NM[k] * 1000 for k in KINDS}
FINGER_TRAVEL_UM = _int(F(SEED_FINGER_TRAVEL_MM) * 1000)
FINGER_TRAVEL_MDEG = SEED_FINGER_TRAVEL_DEG * 1000

POS_MIN_MDEG = {n: SEED_JOINT_LIMITS_DEG[n][0] * 1000 if n <= 6 else 0 for n in NODES}
POS_MAX_MDEG = {n: SEED_JOINT_LIMITS_DEG[n][1] * 1000 if n <= 6 else FINGER_TRAVEL_MDEG
                for n in NODES}
KIND_POS_MIN_MDEG = {k: POS_MIN_MDEG[KIND_NODES[k][0]] for k in KINDS}
KIND_POS_MAX_MDEG = {k: POS_MAX_MDEG[KIND_NODES[k][0]] for k in KINDS}


def _zero_poses(node):
    """Accepted torque-zero angles of a node, mdeg; () = any position."""
    if node > 6 or SEED_TORQUE_ZERO_POSE_DEG[node - 1] is None:
        return ()
    out = []
    for deg in (SEED_TORQUE_ZERO_POSE_DEG[node - 1], SEED_TORQUE_ZERO_ALT_DEG[node - 1]):
        if deg * 1000 not in out:
            out.append(deg * 1000)
    return tuple(out)


TORQUE_ZERO_POSES_MDEG = {n: _zero_poses(n) for n in NODES}
RESET_POSE_MDEG = tuple(d * 1000 for d in SEED_RESET_POSE_DEG)

THERMAL = {"DERATE_START_DC": DERATE_START_C * 10, "TEMP_HYST_DC": TEMP_HYST_C * 10,
           "THERMAL_TAU_MS": THERMAL_TAU_S * 1000,
           "THERMAL_RISE_DC_PER_A2": THERMAL_RISE_C_PER_A2 * 10}


# sa/s2a = sin(aa) / sin(2 aa), the factor of the alternate parameters: the
# distance along a wrist axis per unit of D4 or D5 (seed lines 136-142).
WRIST_SA_S2A = math.sin(math.radians(SEED_WRIST_ANGLE_DEG)) / math.sin(math.radians(2 * SEED_WRIST_ANGLE_DEG))


def lengths():
    """The seed's lengths and the alternate parameters, exact where possible:
    {name: float metres}."""
    L = {k: float(F(v[0])) for k, v in SEED_LENGTHS_M.items()}
    w = WRIST_SA_S2A
    L["d4b"] = L["D3"] + w * L["D4"]
    L["d5b"] = w * L["D4"] + w * L["D5"]
    L["d6b"] = w * L["D5"] + L["D6"]
    return L


def dh_value(expr):
    """A DH entry of SEED_DH as a float (rad or m)."""
    L = lengths()
    env = dict(L, pi=math.pi, aa=math.radians(SEED_WRIST_ANGLE_DEG))
    sign = -1.0 if expr.startswith("-") else 1.0
    e = expr.lstrip("-")
    if e == "0":
        return 0.0
    if "*" in e:
        n, name = e.split("*")
        return sign * float(n) * env[name]
    if "/" in e:
        name, d = e.split("/")
        return sign * env[name] / float(d)
    return sign * env[e]
