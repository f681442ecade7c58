#!/usr/bin/env python3
"""jaco2 monitor: the live terminal view of the arm's LCM telemetry.

Subscribes to JACO2_STATUS (jaco2.arm_status_t) and JACO2_EVENT (jaco2.event_t)
and shows joints, fingers, temperatures, caps, drive states, active limits,
faults, the end-effector pose, the bus load and the recent events.

On a terminal it redraws one screen a few times a second (plain ANSI, no
curses). Without a terminal (a pipe, a log, a test) or with --plain it prints
one summary line per --period seconds and every event as it arrives, so the
output can be read back. Run as `jaco2 monitor` (build/bin/jaco2 sets the
paths) or with build/venv/bin/python and PYTHONPATH=build/gen/lcmtypes/python.

Exit status: 0 (Ctrl-C, --duration reached, --once printed), 1 bad arguments,
2 no status arrived within --timeout (with --once or --timeout).
"""
import argparse
import collections
import math
import os
import select
import signal
import sys
import time

try:
    import lcm
    from jaco2 import arm_status_t, event_t
except ImportError as e:  # pragma: no cover - depends on the environment
    sys.stderr.write("jaco2 monitor: %s (run through build/bin/jaco2 monitor, after make all)\n" % e)
    sys.exit(2)

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"

DRIVE = {-1: "unknown", 0: "not ready", 1: "sw-on dis", 2: "ready", 3: "switched on",
         4: "enabled", 5: "quick stop", 6: "fault react", 7: "FAULT"}
NMT = {-1: "lost", 0: "boot-up", 4: "stopped", 5: "oper", 127: "pre-op"}
# KIND_EMCY = 1 -> "EMCY": from the generated type, so that a new kind shows by name
EVENT_KIND = {getattr(event_t, n): n[len("KIND_"):] for n in dir(event_t) if n.startswith("KIND_")}
LIMITS = [(1, "min"), (2, "max"), (4, "speed"), (8, "current"), (16, "thermal")]


def limits_text(bits):
    names = [n for b, n in LIMITS if bits & b]
    return ",".join(names) if names else "-"


def fault_text(code):
    return "0x%04X" % (code & 0xFFFF) if code else "-"


def quat_to_rpy_deg(q):
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2 * (w * y - z * x)))
    pitch = math.asin(s)
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [math.degrees(a) for a in (roll, pitch, yaw)]


def event_line(e):
    t = time.strftime("%H:%M:%S", time.localtime(e.utime / 1e6)) + ".%03d" % ((e.utime // 1000) % 1000)
    code = " 0x%04X" % (e.emcy_error_code & 0xFFFF) if e.kind == 1 else ""
    return "%s %-11s node %d%s: %s" % (t, EVENT_KIND.get(e.kind, "kind %d" % e.kind), e.node_id,
                                       code, e.text)


def summary_line(s, rate_hz):
    j = " ".join("%.2f" % v for v in s.joint_position_deg)
    f = " ".join("%.2f" % v for v in s.finger_position_mm)
    temps = list(s.joint_temperature_degC) + list(s.finger_temperature_degC)
    drives = list(s.joint_drive_state) + list(s.finger_drive_state)
    enabled = sum(1 for d in drives if d == 4)
    faults = [("J%d" % (i + 1), c) for i, c in enumerate(s.joint_fault_code) if c] + \
             [("F%d" % (i + 1), c) for i, c in enumerate(s.finger_fault_code) if c]
    lims = [("J%d" % (i + 1), b) for i, b in enumerate(s.joint_active_limits) if b] + \
           [("F%d" % (i + 1), b) for i, b in enumerate(s.finger_active_limits) if b]
    lost = [str(i + 1) for i, n in enumerate(s.node_nmt_state) if n == -1]
    p = s.ee_position_m
    age = time.time() - s.utime / 1e6
    stale = " STALE(last status %.1f s ago)" % age if age > 1.0 else ""
    return ("status sync=%d rate=%.0fHz joints_deg=[%s] fingers_mm=[%s] temp_max_C=%.1f "
            "current_cap_min_A=%.2f enabled=%d/9 limits=%s faults=%s lost=%s "
            "ee_m=[%.4f %.4f %.4f] bus_load=%.1f%%%s" % (
                s.sync_count, rate_hz, j, f, max(temps),
                min(list(s.joint_current_cap_A) + list(s.finger_current_cap_A)), enabled,
                ",".join("%s:%s" % (n, limits_text(b)) for n, b in lims) or "-",
                ",".join("%s:%s" % (n, fault_text(c)) for n, c in faults) or "-",
                ",".join(lost) or "-", p[0], p[1], p[2], s.bus_load_percent, stale))


def screen(s, events, rate_hz, url):
    out = []
    age = time.time() - s.utime / 1e6
    out.append("JACO2 telemetry  %s  sync %d  %.0f Hz  (status %.1f s old)   Ctrl-C quits"
               % (url, s.sync_count, rate_hz, age))
    out.append("")
    out.append("%-7s %9s %9s %7s %7s %6s %8s %7s %-11s %-6s %-16s %s" % (
        "joint", "pos deg", "vel deg/s", "cur A", "cap A", "T degC", "cap d/s", "tau Nm",
        "drive", "nmt", "limits", "fault"))
    for i in range(6):
        out.append("%-7s %9.3f %9.3f %7.3f %7.3f %6.1f %8.1f %7.3f %-11s %-6s %-16s %s" % (
            "J%d" % (i + 1), s.joint_position_deg[i], s.joint_velocity_deg_s[i], s.joint_current_A[i],
            s.joint_current_cap_A[i], s.joint_temperature_degC[i], s.joint_speed_cap_deg_s[i],
            s.joint_torque_Nm[i], DRIVE.get(s.joint_drive_state[i], "?"),
            NMT.get(s.node_nmt_state[i], "?"), limits_text(s.joint_active_limits[i]),
            fault_text(s.joint_fault_code[i])))
    out.append("%-7s %9s %9s %7s %7s %6s %8s" % ("finger", "pos mm", "vel mm/s", "cur A", "cap A",
                                                 "T degC", "cap mm/s"))
    for i in range(3):
        out.append("%-7s %9.3f %9.3f %7.3f %7.3f %6.1f %8.1f %7s %-11s %-6s %-16s %s" % (
            "F%d" % (i + 1), s.finger_position_mm[i], s.finger_velocity_mm_s[i], s.finger_current_A[i],
            s.finger_current_cap_A[i], s.finger_temperature_degC[i], s.finger_speed_cap_mm_s[i], "",
            DRIVE.get(s.finger_drive_state[i], "?"), NMT.get(s.node_nmt_state[6 + i], "?"),
            limits_text(s.finger_active_limits[i]), fault_text(s.finger_fault_code[i])))
    out.append("")
    p = s.ee_position_m
    rpy = quat_to_rpy_deg(s.ee_quaternion_xyzw)
    out.append("end effector  x %.4f  y %.4f  z %.4f m   quaternion xyzw [%.4f %.4f %.4f %.4f]"
               "   rpy %.1f %.1f %.1f deg" % (p[0], p[1], p[2], *s.ee_quaternion_xyzw, *rpy))
    out.append("accelerometers (m/s^2, read / expected at rest): " + "  ".join(
        "J%d %.2f/%.2f" % (i + 1, math.sqrt(sum(a * a for a in s.joint_accel_m_s2[i])),
                          math.sqrt(sum(a * a for a in s.joint_accel_expected_m_s2[i]))) for i in range(6)))
    out.append("bus  load %.1f %%   frames rx %d tx %d   errors %d" % (
        s.bus_load_percent, s.bus_frames_rx, s.bus_frames_tx, s.bus_errors))
    out.append("host  pid %d  bus %s  commands %s" % (
        s.host_pid, s.host_bus or "?",
        "on: jaco2 joint 2 150 ... go through it" if s.host_accepts_commands
        else "off (jaco2 telemetry --accept-commands)"))
    out.append("")
    out.append("recent events:")
    for e in list(events)[-10:]:
        out.append("  " + event_line(e))
    return "\n".join(out)


def main(argv):
    ap = argparse.ArgumentParser(
        prog="jaco2 monitor",
        description="Live view of the JACO2 arm's LCM telemetry (JACO2_STATUS, JACO2_EVENT).",
        epilog="examples:\n  jaco2 monitor\n  jaco2 monitor --plain --period 0.5\n"
               "  jaco2 monitor --once --timeout 5\n",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL,
                    help="LCM URL (default $LCM_DEFAULT_URL, else %s)" % DEFAULT_URL)
    ap.add_argument("--plain", action="store_true",
                    help="plain lines even on a terminal (the default without one)")
    ap.add_argument("--period", type=float, default=1.0,
                    help="seconds between summary lines / screen refreshes (default 1; 0.2 on a terminal)")
    ap.add_argument("--once", action="store_true", help="print the first status and exit")
    ap.add_argument("--duration", type=float, default=0, help="stop after this many seconds")
    ap.add_argument("--timeout", type=float, default=0,
                    help="exit 2 when no status arrived within this many seconds")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 1
    if args.period <= 0 or args.duration < 0 or args.timeout < 0:
        sys.stderr.write("jaco2 monitor: --period must be > 0, --duration and --timeout >= 0\n")
        return 1
    tty = sys.stdout.isatty() and not args.plain and not args.once
    period = args.period if (not tty or args.period != 1.0) else 0.2

    try:
        lc = lcm.LCM(args.lcm_url)
    except Exception as e:  # lcm raises RuntimeError / IOError
        sys.stderr.write("jaco2 monitor: LCM on %s: %s\n" % (args.lcm_url, e))
        return 2
    state = {"status": None, "count": 0, "first": None, "times": collections.deque(maxlen=200)}
    events = collections.deque(maxlen=50)

    def on_status(_ch, data):
        s = arm_status_t.decode(data)
        state["status"] = s
        state["count"] += 1
        state["times"].append(time.monotonic())

    def on_event(_ch, data):
        e = event_t.decode(data)
        events.append(e)
        if not tty and not args.once:
            print("event " + event_line(e), flush=True)

    lc.subscribe("JACO2_STATUS", on_status)
    lc.subscribe("JACO2_EVENT", on_event)

    stop = {"now": False}

    def on_signal(_sig, _frm):
        stop["now"] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    if not tty:
        print("jaco2 monitor: listening on %s (JACO2_STATUS, JACO2_EVENT), a line every %g s"
              % (args.lcm_url, period), flush=True)
    start = time.monotonic()
    next_draw = start + (0 if tty else period)
    fd = lc.fileno()
    rc = 0
    while not stop["now"]:
        now = time.monotonic()
        if args.duration and now - start >= args.duration:
            break
        if args.timeout and state["count"] == 0 and now - start >= args.timeout:
            sys.stderr.write("jaco2 monitor: no JACO2_STATUS within %g s on %s\n" % (args.timeout, args.lcm_url))
            rc = 2
            break
        try:
            r, _, _ = select.select([fd], [], [], max(0.0, min(0.05, next_draw - now)))
        except InterruptedError:
            continue
        if r:
            lc.handle()
        s = state["status"]
        if s is not None and args.once:
            print(summary_line(s, 0.0))
            break
        now = time.monotonic()
        if now < next_draw:
            continue
        next_draw = now + period
        t = state["times"]
        rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0
        if s is None:
            if tty:
                sys.stdout.write("\x1b[H\x1b[2Jwaiting for JACO2_STATUS on %s ...\n" % args.lcm_url)
                sys.stdout.flush()
            continue
        if tty:
            sys.stdout.write("\x1b[H\x1b[2J" + screen(s, events, rate, args.lcm_url) + "\n")
            sys.stdout.flush()
        else:
            print(summary_line(s, rate), flush=True)
    if not tty and not args.once:
        print("jaco2 monitor: stopped after %d status messages, %d events"
              % (state["count"], len(events)), flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
