"""Suite "dbc_decode" (tests/dbc/run.sh runs it in a network namespace of its
own): the shipped DBC (firmware/od/dbc/jaco2_<map>.dbc) decodes a run's
candump log into the physical values the host publishes on LCM.

The rig: build/bin/jaco2-sim in lockstep (-c lockstep -H 1) with its candump
log (-L), the host daemon `jaco2 telemetry --clock lockstep --accept-commands`
publishing on LCM (ttl=0), a recorder of JACO2_STATUS (tests/telemetry/
telem_support.py). Joints 1 and 2 and finger 1 are moved, then the log is
decoded with `cantools decode --single-line` (the CLI, as a user would) and
each status is compared with what the log's frames say at its SYNC: positions,
velocities, currents, current caps, torques, temperatures and accelerations of
the joints, positions, velocities, currents and temperatures of the fingers,
each within the resolution of its raw unit (the DBC's factor).

  decode_vs_lcm.py DIR [--rate HZ] [--dbitrate BPS] [--map NAME] [--dbc FILE]

--rate: the daemon's SYNC rate (400 makes the master choose the map `fast`);
--dbitrate: a CAN FD bus (jaco2-sim -D: 1 Mbit/s arbitration, this data
bitrate): the master must take the map `fd`, every node's TPDO1 with every
field is a CAN FD frame at every SYNC, and every SYNC of the run gets its
status (sync_count without a gap);
--map: the map the master must take on the CAN FD bus (default fd; fd_shared:
one RPDO from the master for every node, 0x200, decoded slot by slot);
--dbc: decode with this file instead of the map's (to see the test fail on a
wrong factor). Prints one line per check and "N passed, N failed".
"""
import argparse
import collections
import pathlib
import re
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "telemetry"))
from telem_support import URL, Recorder, all_enabled, command, command_t  # noqa: E402

BIN = ROOT / "build" / "bin"
# the simulated arm without sanitizers when it is built (faster), the host as built
SIM = ROOT / "build" / "opt" / "bin" / "jaco2-sim"
SIM = SIM if SIM.exists() else BIN / "jaco2-sim"
CANTOOLS = ROOT / "build" / "venv" / "bin" / "cantools"
ENV = {"ASAN_OPTIONS": "detect_leaks=0", "PATH": "/usr/bin:/bin"}
BUS_S = 4.0          # bus time of the run (lockstep; the bring-up takes about 0.5 s)
NPASS, NFAIL = [0], [0]
WINDOW = 3           # SYNC periods a status's values may come from (compare())


def check(ok, what):
    (NPASS if ok else NFAIL)[0] += 1
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    return ok


def bus_time(bus):
    r = subprocess.run([str(BIN / "jaco2-bus"), "ctl", str(bus), "time"],
                       capture_output=True, text=True, env=ENV)
    m = re.search(r"time_ns (\d+)", r.stdout)
    return int(m.group(1)) / 1e9 if m else None


def wait_bus(bus, sim, t, real_s=180.0):
    end = time.monotonic() + real_s
    while time.monotonic() < end and sim.poll() is None:
        now = bus_time(bus)
        if now is not None and now >= t:
            return True
        time.sleep(0.02)
    return False


def run_arm(d, rate, dbitrate=0):
    """Brings the arm up, moves it, returns (statuses, the daemon's PDO map)."""
    bus, log = d / "bus", d / "bus.log"
    fd = ["-D", str(dbitrate)] if dbitrate else []
    # the nine nodes in one process with the bus (--one-process: the same
    # frames, about twice as fast); its LCM statuses come in bursts, which the
    # recorder keeps (tests/telemetry/lcm_listen.py: LCM's default queue of 30
    # once lost 7 at 1 kHz on a loaded machine)
    sim = subprocess.Popen([str(SIM), "-b", "sim:%s" % bus, "-c", "lockstep",
                            "-H", "1", "-u", "%g" % BUS_S, "-s", "1", "-L", str(log), "-g", "4",
                            "--one-process"] + fd,
                           stdout=open(d / "sim.log", "w"), stderr=subprocess.STDOUT, env=ENV)
    for _ in range(200):
        if bus.exists():
            break
        time.sleep(0.05)
    rec = Recorder(keep=100000)
    daemon = subprocess.Popen([str(BIN / "jaco2"), "telemetry", "-b", "sim:%s" % bus,
                               "--clock", "lockstep", "--accept-commands", "--rate", str(rate),
                               "--lcm-url", URL], stdout=open(d / "daemon.log", "w"),
                              stderr=subprocess.STDOUT, env=ENV)
    try:
        up = rec.wait_for(lambda: all_enabled(rec.latest()), 180)
        check(up, "bring-up: every drive operation enabled (LCM status)")
        t0 = bus_time(bus) or 0.0
        # joint 1 turns, joint 2 leaves the vertical (gravity: current, torque)
        rec.publish(command(1, command_t.KIND_MOVE_JOINTS, joints={1: 200.0, 2: 205.0}, speed=1.0))
        wait_bus(bus, sim, t0 + 1.5)
        rec.publish(command(2, command_t.KIND_MOVE_FINGERS, fingers={1: 9.0}, speed=1.0))
        sim.wait(300)
    finally:
        for p in (sim, daemon):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
        rec.stop = True
    text = (d / "daemon.log").read_text()
    m = re.search(r"PDO map (\w+)", text)
    with rec.lock:
        statuses = [s for _t, s in rec.status]
    return statuses, (m.group(1) if m else None)


SIGNAL = re.compile(r"(\w+): (-?[0-9.e+-]+)(?: ([^,)]+))?")
MESSAGE = re.compile(r"^\((\d+\.\d+)\) \S+ ([0-9A-F]{3})##?[0-9A-F]* :: (\w+)\((.*)\)$")


def decode_log(dbc, log):
    """`cantools decode --single-line DBC < LOG`, parsed: [(id, message name,
    {signal: (value, unit)})] in log order; frames it cannot decode are kept
    with name None (SYNC, 0 bytes, is a message with no signals)."""
    with open(log) as f:
        r = subprocess.run([str(CANTOOLS), "decode", "--single-line", str(dbc)], stdin=f,
                           capture_output=True, text=True)
    out, undecoded = [], []
    for line in r.stdout.splitlines():
        m = MESSAGE.match(line.strip())
        if not m:
            undecoded.append(line.strip())
            continue
        sig = {k: (float(v), (u or "").strip()) for k, v, u in SIGNAL.findall(m.group(4))}
        out.append((int(m.group(2), 16), m.group(3), sig))
    return r, out, undecoded


# What a status field is in the decoded frames: (LCM field, joint/finger
# index base node, message, signal, unit the DBC must give).
JOINT_FIELDS = [
    ("joint_position_deg", "TPDO", "Position_actual_value", "deg"),
    ("joint_velocity_deg_s", "TPDO", "Velocity_actual_value", "deg/s"),
    ("joint_current_A", "TPDO", "Current_actual_value", "A"),
    ("joint_current_cap_A", "TPDO", "Derated_current_cap", "A"),
    ("joint_torque_Nm", "TPDO", "Torque_actual_value", "N\u00b7m"),
    ("joint_temperature_degC", "TPDO", "Temperature", "\u00b0C"),
]
FINGER_FIELDS = [
    ("finger_position_mm", "TPDO", "Position_actual_value", "mm"),
    ("finger_velocity_mm_s", "TPDO", "Velocity_actual_value", "mm/s"),
    ("finger_current_A", "TPDO", "Current_actual_value", "A"),
    ("finger_temperature_degC", "TPDO", "Temperature", "\u00b0C"),
]
ACCEL = ["Accelerometer_X", "Accelerometer_Y", "Accelerometer_Z"]


def states_at_syncs(frames, sync_id):
    """What each node's signals were between two SYNCs: [({node: {signal:
    {values}}}, {node: {signal: value in force at the SYNC}})], index k = from
    SYNC k+1 of the log to the next (every value decoded meanwhile)."""
    now = collections.defaultdict(dict)
    out = []
    for cid, name, sig in frames:
        if cid == sync_id:
            start = {n: {k: v[0] for k, v in s.items()} for n, s in now.items()}
            out.append(({n: {k: {v} for k, v in s.items()} for n, s in start.items()}, start))
        elif name and name.startswith("TPDO"):
            n = int(name.rsplit("node", 1)[1])
            now[n].update(sig)
            if out:
                for k, v in sig.items():
                    out[-1][0].setdefault(n, {}).setdefault(k, set()).add(v[0])
    return out


def expected(status, node):
    """{signal: LCM value} of one node in a status."""
    if node <= 6:
        j = node - 1
        e = {sig: getattr(status, f)[j] for f, _m, sig, _u in JOINT_FIELDS}
        e.update({sig: status.joint_accel_m_s2[j][a] for a, sig in enumerate(ACCEL)})
        return e
    f = node - 7
    return {sig: getattr(status, fld)[f] for fld, _m, sig, _u in FINGER_FIELDS}


def compare(statuses, states, db):
    """Matches each status to its SYNC in the log: a status reports what the
    host had received when it built it, within a SYNC period or two of its
    SYNC (at 400 Hz the frames of the every-40th-SYNC PDOs spill into the
    next period), so each value must be one the log's frames gave that signal
    in the WINDOW periods from the status's SYNC (+ the offset) on. Returns (statuses compared, mismatches
    [(sync_count, node, signal, lcm, dbc values)], offset): the offset between
    the status's sync_count and the log's SYNC number is the one most statuses
    agree with, and then must hold for all."""
    # each signal's factor, looked up once (asked for every status, node and signal)
    scales = {}
    for m in db.messages:
        if m.name.startswith("TPDO") and "_node" in m.name:
            node = int(m.name.rsplit("_node", 1)[1])
            for sg in m.signals:
                scales.setdefault((node, sg.name), abs(sg.scale))

    def factor(node, sig):
        return scales.get((node, sig))

    def mismatches(s, st):
        bad = []
        for node in range(1, 10):
            have = {}
            for period, _start in st:
                for sig, vals in period.get(node, {}).items():
                    have.setdefault(sig, set()).update(vals)
            for sig, want in expected(s, node).items():
                # not in force at the window's start: the host may not have it yet (0)
                if sig not in have or sig not in st[0][1].get(node, {}):
                    continue
                tol = factor(node, sig) / 2 + 1e-9
                if not any(abs(v - want) <= tol for v in have[sig]):
                    bad.append((s.sync_count, node, sig, want, sorted(have[sig])))
        return bad

    usable = [s for s in statuses if all_enabled(s)]
    best = None
    for off in range(-3, 4):
        pairs = [(s, states[s.sync_count + off:s.sync_count + off + WINDOW]) for s in usable
                 if 0 <= s.sync_count + off < len(states) - WINDOW + 1]
        bad = [b for s, st in pairs for b in mismatches(s, st)]
        if pairs and (best is None or len(bad) < len(best[1])):
            best = (len(pairs), bad, off)
    return best


def units_given(frames):
    """{(signal, kind): {units}} as the decode printed them, every node's
    (kind: joint, finger)."""
    out = collections.defaultdict(set)
    for _cid, name, sig in frames:
        if name and name.startswith("TPDO"):
            kind = "joint" if int(name.rsplit("node", 1)[1]) <= 6 else "finger"
            for k, (_v, u) in sig.items():
                out[(k, kind)].add(u)
    return out


def shared_checks(frames, shared, own, syncs):
    """The map fd_shared: one RPDO (0x200, 64 bytes) from the master at
    (almost) every SYNC, no per-node RPDO, and each node's slot decoded with
    its names: controlword 15 (operation enabled) and a target within 5 deg
    (or mm) of the node's position decoded last before it."""
    check(shared >= syncs * 0.8 and not own,
          "one shared RPDO (0x200, a CAN FD frame of 64 bytes) at (almost) every one of %d SYNCs: "
          "%d, per-node RPDOs %d" % (syncs, shared, own))
    pos, bad, seen = {}, [], 0
    for cid, name, sig in frames:
        if name and name.startswith("TPDO1_node") and "Position_actual_value" in sig:
            pos[int(name[len("TPDO1_node"):])] = sig["Position_actual_value"][0]
        if name == "RPDO1_shared" and len(pos) == 9:
            seen += 1
            for n in range(1, 10):
                cw = sig["Controlword_node%d" % n][0]
                tgt = sig["Target_position_node%d" % n][0]
                if cw == 15 and abs(tgt - pos[n]) > 5:
                    bad.append((n, tgt, pos[n]))
    last = [f for f in frames if f[1] == "RPDO1_shared"][-1:]
    enabled = bool(last) and all(last[0][2]["Controlword_node%d" % n][0] == 15 for n in range(1, 10))
    check(seen > 100 and enabled and not bad and len(last[0][2]) == 18,
          "RPDO1_shared decodes into each node's controlword and target (18 signals, %d frames): "
          "every node enabled at the end, targets beside the positions%s"
          % (seen, "; %d far: %s" % (len(bad), bad[:3]) if bad else ""))


def fd_checks(d, pdo_map, statuses, want_map, frames):
    """On a CAN FD bus: the map want_map, its TPDO1 an FD frame (candump '##',
    BRS) of 32 bytes from every node at every SYNC, SDO/NMT/heartbeats
    classic, and a status for every SYNC once the arm is up."""
    check(pdo_map == want_map and "CAN FD" in (d / "daemon.log").read_text(),
          "the daemon is on a CAN FD bus and takes the map %s (took %s)" % (want_map, pdo_map))
    fd_tpdo = collections.Counter()
    classic_fd, syncs, shared, own = [], 0, 0, 0
    for line in open(d / "bus.log"):
        m = re.match(r"^\(\S+\) \S+ ([0-9A-F]{3})(##?)([0-9A-F]*)", line)
        if not m:
            continue
        cid, fd, data = int(m.group(1), 16), m.group(2) == "##", m.group(3)
        if cid == 0x80:
            syncs += 1
        if 0x181 <= cid <= 0x189 and fd and data[:1] == "1" and len(data) == 1 + 64:
            fd_tpdo[cid - 0x180] += 1
        shared += cid == 0x200 and fd and data[:1] == "1" and len(data) == 1 + 128
        own += 0x201 <= cid <= 0x209
        if fd and not (0x181 <= cid <= 0x189 or 0x200 <= cid <= 0x209):
            classic_fd.append(line.strip())
    check(len(fd_tpdo) == 9 and min(fd_tpdo.values()) >= syncs * 0.8,
          "every node's TPDO1 is a CAN FD frame of 32 bytes with BRS at (almost) every one of "
          "%d SYNCs: %s" % (syncs, dict(fd_tpdo)))
    check(not classic_fd, "SYNC, SDO, NMT, heartbeat, EMCY stay classic frames%s"
          % (": FD " + str(classic_fd[:2]) if classic_fd else ""))
    if want_map == "fd_shared":
        shared_checks(frames, shared, own, syncs)
    # the run's last SYNCs are left out: the bus stops at --until, a SYNC's
    # TPDOs may then not come
    up = [s for s in statuses if all_enabled(s)]
    last = max((s.sync_count for s in up), default=0)
    up = [s for s in up if s.sync_count <= last - 5]
    gaps = [(a.sync_count, b.sync_count) for a, b in zip(up, up[1:]) if b.sync_count != a.sync_count + 1]
    check(len(up) > 100 and not gaps, "a status for every SYNC once up: %d statuses, sync_count "
          "%s..%s, %d gaps%s" % (len(up), up[0].sync_count if up else "-",
                                 up[-1].sync_count if up else "-", len(gaps),
                                 " (first %s)" % (gaps[:3],) if gaps else ""))


def counter_checks(frames, db, pdo_map):
    """A map with PDOs of type n > 1 (firmware/od/gen_od.py, sync_plan()):
    every SYNC carries the counter, 1..C in turn, and each slower TPDO is
    spread over the SYNCs -- between two SYNCs at most ceil(9 / n) of them,
    and one more that spilled over from the cycle before (with no counter
    every node's would come at the same SYNC, nine at once)."""
    sync = db.get_message_by_name("SYNC")
    sigs = [sg.name for sg in sync.signals]
    check(sigs == ["Counter"], "the %s map's SYNC carries a counter (DBC: %s)" % (pdo_map, sigs))
    if sigs != ["Counter"]:
        return
    run = int(re.search(r"1\.\.(\d+)", sync.signals[0].comment).group(1))
    counters = [int(sig["Counter"][0]) for cid, _n, sig in frames if cid == sync.frame_id]
    wrong = [(k, a, b) for k, (a, b) in enumerate(zip(counters, counters[1:])) if b != a % run + 1]
    check(len(counters) > 100 and not wrong,
          "%d SYNCs carry the counter 1..%d in turn%s" % (len(counters), run,
                                                        "; out of turn: %s" % wrong[:3] if wrong else ""))
    types = {}
    for m in db.messages:
        t = re.search(r"every (\d+)\w\w SYNC from counter", m.comment or "")
        if m.name.startswith("TPDO") and t:
            types[m.frame_id] = (m.name.split("_node")[0], int(t.group(1)))
    per = collections.defaultdict(list)   # TPDO name -> how many in each window
    window = collections.Counter()
    for cid, _n, _sig in frames:
        if cid == sync.frame_id:
            for name, t in set(types.values()):
                per[name].append(window[name])
            window.clear()
        elif cid in types:
            window[types[cid][0]] += 1
    tt = {name: t for name, t in types.values()}
    over = {name: max(v) for name, v in per.items() if max(v) > -(-9 // tt[name]) + 1}
    check(per and not over, "the slower TPDOs are spread over the SYNCs: at most %s between two "
          "SYNCs%s" % ({name: max(v) for name, v in per.items()},
                       "; too many: %s" % over if over else ""))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--rate", type=int, default=100)
    ap.add_argument("--dbitrate", type=int, default=0)
    ap.add_argument("--map", default="fd")
    ap.add_argument("--dbc")
    a = ap.parse_args()
    d = pathlib.Path(a.dir)
    statuses, pdo_map = run_arm(d, a.rate, a.dbitrate)
    with open(d / "status.txt", "w") as f:  # for a run kept after a failure
        for s in statuses:
            f.write("%d %d %s %s\n" % (s.sync_count, s.utime, list(s.joint_position_deg),
                                      list(s.joint_temperature_degC)))
    check(pdo_map is not None, "the daemon names its PDO map: %s" % pdo_map)
    dbc = pathlib.Path(a.dbc) if a.dbc else ROOT / "firmware" / "od" / "dbc" / ("jaco2_%s.dbc" % pdo_map)
    check(dbc.exists(), "the DBC to decode with exists: %s" % dbc)
    import cantools
    db = cantools.database.load_file(str(dbc))
    r, frames, undecoded = decode_log(dbc, d / "bus.log")
    nlog = sum(1 for _ in open(d / "bus.log"))
    # LSS (0x7E4/0x7E5) is not in the DBC (docs/decisions.md); every other frame decodes
    other = [u for u in undecoded if not re.match(r"^\(\S+\) \S+ 7E[45]#", u)]
    check(r.returncode == 0 and len(frames) + len(undecoded) == nlog and not other and
          len(frames) > 1000,
          "cantools decode --single-line %s < bus.log: %d of %d frames decoded (exit %d)%s"
          % (dbc.name, len(frames), nlog, r.returncode,
             "; not decoded: %s" % other[:3] if other else ""))
    names = collections.Counter(n.split("_node")[0] for _c, n, _s in frames if n)
    # the fd map has one TPDO (every field), the others two or more
    need = ("NMT_command", "SYNC", "TPDO1", "RPDO1_shared" if pdo_map == "fd_shared" else "RPDO1",
            "SDO_request", "SDO_response", "Heartbeat") \
        + (() if pdo_map in ("fd", "fd_shared") else ("TPDO2",))
    check(all(names[k] > 0 for k in need),
          "the log decodes into NMT, SYNC, TPDOs, RPDOs, SDO and heartbeats: %s" % dict(names))
    given = units_given(frames)
    want_units = {(sig, "joint"): u for _f, _m, sig, u in JOINT_FIELDS}
    want_units.update({(sig, "finger"): u for _f, _m, sig, u in FINGER_FIELDS})
    want_units.update({(sig, "joint"): "m/s\u00b2" for sig in ACCEL})
    wrong = {k: (sorted(given.get(k, ())), u) for k, u in want_units.items() if given.get(k) != {u}}
    check(not wrong, "cantools prints the physical units (deg, deg/s, A, N\u00b7m, \u00b0C, "
          "m/s\u00b2, mm, mm/s)%s" % (": wrong " + str(wrong) if wrong else ""))
    states = states_at_syncs(frames, db.get_message_by_name("SYNC").frame_id)
    usable = [s for s in statuses if all_enabled(s)]
    # at least a second's worth (bring-up about 0.5 s of the BUS_S seconds)
    check(len(usable) >= a.rate, "%d statuses with every drive enabled recorded (of %d)"
          % (len(usable), len(statuses)))
    moved = [s for s in usable if abs(s.joint_velocity_deg_s[0]) > 1.0]
    fmoved = [s for s in usable if abs(s.finger_velocity_mm_s[0]) > 0.5]
    loaded = [s for s in usable if abs(s.joint_current_A[1]) > 0.05 and abs(s.joint_torque_Nm[1]) > 0.5]
    check(moved and fmoved and loaded, "the run moved joint 1 (%d statuses), finger 1 (%d) and "
          "loaded joint 2 (%d)" % (len(moved), len(fmoved), len(loaded)))
    if a.dbitrate:
        fd_checks(d, pdo_map, statuses, a.map, frames)
    else:
        counter_checks(frames, db, pdo_map)
    n, bad, off = compare(statuses, states, db)
    check(n >= a.rate and not bad, "%d statuses agree with the decoded log at their SYNC (sync_count "
          "%+d): every joint's position, velocity, current, cap, torque, temperature, "
          "accelerometer, every finger's position, velocity, current, temperature%s"
          % (n, off, "" if not bad else "; %d mismatches, first %s" % (len(bad), bad[:3])))
    print("%d passed, %d failed" % (NPASS[0], NFAIL[0]))
    return 1 if NFAIL[0] else 0


if __name__ == "__main__":
    sys.exit(main())
