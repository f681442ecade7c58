#!/usr/bin/env python3
"""jaco2 plot: PNG plots of a `make run` folder.

Reads the run folder that `make run` keeps (host/scripts/run.sh): the LCM log
telemetry.lcm (every jaco2.arm_status_t of the run's daemon; other runs'
messages on the same LCM are left out by the run id in run.json, or in a
folder from before run ids, by the daemon's pid),
events.jsonl (the daemon's events; else the log's JACO2_EVENT) and can.log
(the bus's frames, candump format: frames per second beside the load the
daemon reports). Writes into --out (default RUN/plots):

  positions.png     joints 1-6, deg, with their position limits
  velocities.png    joints 1-6, deg/s, with the speed cap and the cap in force
  currents.png      joints 1-6, A, with the current cap and the cap in force
                    (thermal derating), derated stretches shaded
  temperatures.png  joints and fingers, degC, derating start and maximum
  fingers.png       fingers 1-3, mm, with their travel
  bus.png           bus load, %, and frames per second of can.log; below,
                    each node's PDO age (ms since its last TPDO) with the
                    time its CAN controller was error passive or bus-off
  events.png        events per node (EMCY, faults, lost/back, quick stops,
                    commands) and every drive's CiA 402 state over time

EMCY, fault and node-lost events are also marked on the joint plots. The
limits and caps come from the arm's one source (firmware/od/jaco2_arm.py).
Run as `jaco2 plot RUN` (build/bin/jaco2 sets the paths).

Exit status: 0 plots written, 1 bad arguments or RUN not a run folder,
2 the run holds no status of its daemon (nothing to plot).
"""
import argparse
import collections
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "firmware", "od"))

try:
    import jaco2_arm as arm
    import lcm
    from jaco2 import arm_status_t, event_t
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover - depends on the environment
    sys.stderr.write("jaco2 plot: %s (run through build/bin/jaco2 plot, after make deps and make all)\n" % e)
    sys.exit(1)

PROG = "jaco2 plot"
EVENT_KIND = {getattr(event_t, n): n[len("KIND_"):] for n in dir(event_t) if n.startswith("KIND_")}
DRIVE_STATE = {getattr(arm_status_t, n): n[len("DRIVE_STATE_"):].replace("_", " ").lower()
               for n in dir(arm_status_t) if n.startswith("DRIVE_STATE_")}
# Colours: limits from the one source in LIMIT_COLOR, drawn without
# antialiasing (tests look for these pixels); what is in force in CAP_COLOR.
LIMIT_COLOR = "#cc0000"  # in no line colour of matplotlib's cycle
CAP_COLOR = "#ff7f0e"
EVENT_STYLE = {"EMCY": ("#d62728", "x"), "EMCY_RESET": ("#98df8a", "x"),
               "FAULT": ("#8b0000", "X"), "FAULT_RESET": ("#2ca02c", "o"),
               "NODE_LOST": ("#ff7f0e", "v"), "NODE_BACK": ("#2ca02c", "^"),
               "NODE_RESET": ("#1f77b4", "s"), "QUICK_STOP": ("#9467bd", "D"),
               "REFUSED": ("#7f7f7f", "1"), "INFO": ("#bcbd22", "."), "ACCEPTED": ("#17becf", ">"),
               "DONE": ("#17becf", "o"), "FAILED": ("#e377c2", "X")}
MARKED = ("EMCY", "FAULT", "NODE_LOST")      # drawn on the joint plots too
JOINT_NAMES = ["joint %d" % j for j in arm.JOINTS]
FINGER_NAMES = ["finger %d" % (n - 6) for n in arm.NODES if n > 6]


class NotARun(Exception):
    """RUN is not a run folder, or holds nothing to plot: the message says which."""


def fail(msg, code=1):
    sys.stderr.write("%s: %s\n" % (PROG, msg))
    sys.exit(code)


def read_meta(run):
    path = os.path.join(run, "run.json")
    if not os.path.exists(path):
        return {}
    try:
        with open(path) as f:
            return json.load(f)
    except ValueError as e:
        raise NotARun("%s is not JSON (%s)" % (path, e))


def read_lcm(path, daemon_pid, run_id=None):
    """Statuses and events of the run's daemon, in log order: those of run_id
    (run.json's), else of the daemon's pid, else of the run heard most."""
    statuses, events = [], []
    try:
        log = lcm.EventLog(path, "r")
    except IOError as e:
        raise NotARun("cannot read %s as an LCM log: %s" % (path, e))
    try:
        for ev in log:
            try:
                if ev.channel == "JACO2_STATUS":
                    statuses.append(arm_status_t.decode(ev.data))
                elif ev.channel == "JACO2_EVENT":
                    events.append(event_t.decode(ev.data))
            except ValueError:
                pass  # another type on the channel (an older run's build)
    except IOError:
        pass  # cut short (the logger was killed): what came before counts
    if not statuses:
        return statuses, events
    runs = collections.Counter(s.run_id for s in statuses)
    if run_id not in runs:
        pids = collections.Counter(s.host_pid for s in statuses)
        pid = daemon_pid if daemon_pid in pids else pids.most_common(1)[0][0]
        run_id = collections.Counter(s.run_id for s in statuses if s.host_pid == pid).most_common(1)[0][0]
    return [s for s in statuses if s.run_id == run_id], [e for e in events if e.run_id == run_id]


def meta_run_id(meta):
    """run.json's run id (16 hex digits) as LCM's signed 64-bit value; None if absent."""
    try:
        v = int(str(meta.get("run_id", "")), 16)
    except ValueError:
        return None
    return v - (1 << 64) if v >= 1 << 63 else v


def event_name(kind):
    if isinstance(kind, str):
        return kind.upper()
    return EVENT_KIND.get(kind, "KIND_%s" % kind)


def read_events_json(path):
    """The daemon's events.jsonl as (utime, name, node, code, text); None if absent."""
    if not os.path.exists(path):
        return None
    out = []
    with open(path, errors="replace") as f:
        for line in f:
            try:
                e = json.loads(line)
            except ValueError:
                continue
            # the one JSON event line (docs/telemetry.md, "One JSON event line")
            kind = e.get("event")
            if "utime" not in e or kind is None:
                continue
            out.append((int(e["utime"]), event_name(kind), int(e.get("node", 0)),
                        int(e.get("code", 0) or 0), str(e.get("text", ""))))
    return out


def read_can_rate(path, t0_us):
    """Frames per second of a candump log: (second since t0, frames)."""
    if not os.path.exists(path):
        return [], []
    per_s = collections.Counter()
    with open(path, errors="replace") as f:
        for line in f:
            if not line.startswith("("):
                continue
            try:
                t = float(line[1:line.index(")")])
            except ValueError:
                continue
            per_s[int(t - t0_us / 1e6)] += 1
    secs = sorted(per_s)
    return [s + 0.5 for s in secs], [per_s[s] for s in secs]


def load_run(run):
    """Everything to plot from the run folder RUN, or NotARun."""
    if not os.path.isdir(run):
        raise NotARun("%s: no such folder (make run names its run folder; build/runs/latest is the newest)" % run)
    lcm_path = os.path.join(run, "telemetry.lcm")
    if not os.path.isfile(lcm_path):
        raise NotARun("%s is not a make run folder: it has no telemetry.lcm (make run writes "
                      "build/runs/<UTC time>/; build/runs/latest is the newest)" % run)
    meta = read_meta(run)
    statuses, lcm_events = read_lcm(lcm_path, int(meta.get("daemon_pid") or 0), meta_run_id(meta))
    if not statuses:
        raise NotARun("%s holds no jaco2.arm_status_t on JACO2_STATUS: the run stopped before its "
                      "daemon published (see %s)" % (lcm_path, os.path.join(run, "logs")))
    events = read_events_json(os.path.join(run, "events.jsonl"))
    if events is None:
        events = [(e.utime, event_name(e.kind), e.node_id, e.emcy_error_code & 0xFFFF, e.text)
                  for e in lcm_events]
    # An EMCY of code 0 says an error went away (CiA 301): not an error mark.
    events = [(u, "EMCY_RESET" if k == "EMCY" and c == 0 else k, n, c, x) for u, k, n, c, x in events]
    t0 = statuses[0].utime
    can_t, can_n = read_can_rate(os.path.join(run, "can.log"), t0)
    return {"t0": t0, "t": [(s.utime - t0) / 1e6 for s in statuses], "s": statuses,
            "events": [((u - t0) / 1e6, k, n, c, x) for u, k, n, c, x in events],
            "can_t": can_t, "can_n": can_n, "meta": meta}


def series(run, field, i, known_only=True):
    """FIELD[i] of every status; NaN (a gap) while that drive's state is unknown
    (no PDO of it yet, or lost), unless known_only is False."""
    if not known_only or field.endswith("_drive_state"):
        return [getattr(s, field)[i] for s in run["s"]]
    state = "finger_drive_state" if field.startswith("finger_") else "joint_drive_state"
    unknown = arm_status_t.DRIVE_STATE_UNKNOWN
    return [float("nan") if getattr(s, state)[i] == unknown else getattr(s, field)[i] for s in run["s"]]


def finite(values):
    return [v for v in values if v == v]


def limit_line(ax, y, label=None):
    ax.axhline(y, color=LIMIT_COLOR, lw=1.5, ls="--", antialiased=False, label=label)


def position_limits(ax, lo, hi, data):
    """Draw the limits within a turn of the data; name the others in the title."""
    data = finite(data) or [0.0]
    dmin, dmax = min(data), max(data)
    off = []
    for y, label in ((lo, "min"), (hi, "max")):
        if dmin - 360 <= y <= dmax + 360:
            limit_line(ax, y)
        else:
            off.append("%s %g" % (label, y))
    pad = max(5.0, 0.1 * (dmax - dmin))
    shown = [y for y in (lo, hi) if dmin - 360 <= y <= dmax + 360]
    ax.set_ylim(min([dmin - pad] + shown) - pad, max([dmax + pad] + shown) + pad)
    return ("limits %s deg off scale" % ", ".join(off)) if off else ""


def mark_events(ax, run, node):
    for t, kind, n, _c, _x in run["events"]:
        if kind in MARKED and n in (node, 0):
            ax.axvline(t, color=EVENT_STYLE[kind][0], lw=0.8, alpha=0.7)


def joint_grid(title):
    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True)
    fig.suptitle(title)
    return fig, axes.flatten(order="F")


def plot_positions(run):
    fig, axes = joint_grid("Joint positions (deg) and their position limits (0x607D, dashed red)")
    for i, ax in enumerate(axes):
        node = i + 1
        q = series(run, "joint_position_deg", i)
        ax.plot(run["t"], q, lw=1.2)
        note = position_limits(ax, arm.POS_MIN_MDEG[node] / 1000, arm.POS_MAX_MDEG[node] / 1000, q)
        mark_events(ax, run, node)
        ax.set_title("%s%s" % (JOINT_NAMES[i], "  (%s)" % note if note else ""), fontsize=9)
    return fig


def cap_plot(run, title, value, cap_field, nominal_of, unit):
    """Joints' VALUE with +/- the nominal cap (the one source) and the cap in force."""
    fig, axes = joint_grid(title)
    for i, ax in enumerate(axes):
        node = i + 1
        ax.plot(run["t"], series(run, value, i), lw=1.2, label=unit)
        nominal = nominal_of(arm.kind_of(node))
        limit_line(ax, nominal, "cap")
        limit_line(ax, -nominal)
        cap = series(run, cap_field, i)
        ax.plot(run["t"], cap, color=CAP_COLOR, lw=1, ls=":", label="in force")
        ax.plot(run["t"], [-c for c in cap], color=CAP_COLOR, lw=1, ls=":")
        mark_events(ax, run, node)
        ax.set_ylim(-1.15 * nominal, 1.15 * nominal)
        ax.set_title(JOINT_NAMES[i], fontsize=9)
    axes[0].legend(fontsize=7, loc="upper right")
    return fig


def plot_velocities(run):
    return cap_plot(run, "Joint velocities (deg/s), speed cap (0x6080, dashed red) and cap in force (dotted)",
                    "joint_velocity_deg_s", "joint_speed_cap_deg_s",
                    lambda k: arm.SPEED_CAP_MDEG_S[k] / 1000, "deg/s")


def plot_currents(run):
    fig = cap_plot(run, "Joint currents (A), current cap (0x6073, dashed red), cap in force after "
                   "thermal derating (dotted), derated time shaded",
                   "joint_current_A", "joint_current_cap_A",
                   lambda k: arm.CURRENT_CAP_MA[k] / 1000, "A")
    for i, ax in enumerate(fig.axes):
        bits = series(run, "joint_active_limits", i)
        derated = [b == b and int(b) & arm_status_t.LIMIT_THERMAL != 0 for b in bits]
        ax.fill_between(run["t"], 0, 1, where=derated, transform=ax.get_xaxis_transform(),
                        color=CAP_COLOR, alpha=0.15, lw=0)
    return fig


def reported(values):
    """Temperatures: the status holds exactly 0.0 until a drive's first PDO
    with its temperature (during the bring-up); a gap, not a plunge to 0."""
    return [float("nan") if v == 0.0 else v for v in values]


def plot_temperatures(run):
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i, name in enumerate(JOINT_NAMES):
        ax.plot(run["t"], reported(series(run, "joint_temperature_degC", i)), lw=1.2, label=name)
    for i, name in enumerate(FINGER_NAMES):
        ax.plot(run["t"], reported(series(run, "finger_temperature_degC", i)), lw=1, ls="-.", label=name)
    limit_line(ax, arm.DERATE_START_C, "derating starts")
    limit_line(ax, arm.SEED_MAX_TEMP_C, "maximum (caps at 0)")
    ax.set_title("Temperatures (degC): derating from %d degC, none left at %d degC"
                 % (arm.DERATE_START_C, arm.SEED_MAX_TEMP_C))
    ax.set_ylim(min(15, ax.get_ylim()[0]), arm.SEED_MAX_TEMP_C + 5)
    ax.legend(fontsize=7, ncol=3, loc="center right")
    return fig


def plot_fingers(run):
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i, name in enumerate(FINGER_NAMES):
        ax.plot(run["t"], series(run, "finger_position_mm", i), lw=1.2, label=name)
    travel = arm.FINGER_TRAVEL_UM / 1000
    limit_line(ax, 0, "open / closed")
    limit_line(ax, travel)
    ax.set_ylim(-1.5, travel + 1.5)
    ax.set_title("Finger travel (mm): 0 open .. %g closed" % travel)
    ax.legend(fontsize=7)
    return fig


def plot_bus(run):
    fig, (ax, pa) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    ax.plot(run["t"], [s.bus_load_percent for s in run["s"]], lw=1.2, label="load (the daemon's, last second)")
    ax.set_ylim(0, 100)
    ax.set_ylabel("bus load, % of the bit time")
    ax.set_title("Bus load (%s)" % run["meta"].get("bus", "?"))
    if run["can_t"]:
        tw = ax.twinx()
        tw.step(run["can_t"], run["can_n"], where="mid", color="#7f7f7f", lw=1, label="frames/s (can.log)")
        tw.set_ylabel("frames per second in can.log")
        tw.set_ylim(0, max(run["can_n"]) * 1.3)
        tw.legend(fontsize=7, loc="upper right")
    ax.legend(fontsize=7, loc="upper left")
    plot_node_links(run, pa)
    return fig


def plot_node_links(run, ax):
    """Each node's PDO age (ms, log scale: a node whose PDOs stopped while its
    heartbeats go on climbs) and the stretches its CAN controller was error
    passive (yellow) or bus-off (red), as the host saw them."""
    t = run["t"]
    for i, name in enumerate(JOINT_NAMES + FINGER_NAMES):
        age = [s.node_pdo_age_us[i] / 1000 if s.node_pdo_age_us[i] >= 0 else float("nan") for s in run["s"]]
        ax.plot(t, [max(a, 0.01) for a in age], lw=0.8, label=name, ls="-" if i < 6 else "-.")
        for state, color in ((arm_status_t.CAN_STATE_ERROR_PASSIVE, "#e6b800"),
                             (arm_status_t.CAN_STATE_BUS_OFF, LIMIT_COLOR)):
            on = [s.node_can_state[i] == state for s in run["s"]]
            if any(on):
                ax.fill_between(t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color=color,
                                alpha=0.15, step="post")
    ax.set_yscale("log")
    ax.set_ylabel("ms since the node's last PDO")
    offs = {n: s for n, s in zip(JOINT_NAMES + FINGER_NAMES, run["s"][-1].node_bus_off_count) if s}
    ax.set_title("PDO age per node; CAN error passive (yellow) / bus-off (red) shaded%s"
                 % ("; bus-offs: " + ", ".join("%s %d" % kv for kv in offs.items()) if offs else ""))
    ax.legend(fontsize=6, ncol=5, loc="upper right")


def plot_events(run):
    fig, (ax, ds) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    seen = set()
    for t, kind, node, _c, _x in run["events"]:
        color, marker = EVENT_STYLE.get(kind, ("#000000", "+"))
        ax.scatter([t], [node], color=color, marker=marker, s=40,
                   label=None if kind in seen else kind.lower().replace("_", " "))
        seen.add(kind)
    ax.set_yticks(range(0, 10))
    ax.set_yticklabels(["host"] + JOINT_NAMES + FINGER_NAMES, fontsize=7)
    ax.set_ylim(-0.5, 9.5)
    ax.set_title("Events (%d)" % len(run["events"]))
    if seen:
        ax.legend(fontsize=7, ncol=4, loc="upper right")
    for i, name in enumerate(JOINT_NAMES):
        ds.step(run["t"], series(run, "joint_drive_state", i), where="post", lw=1, label=name)
    for i, name in enumerate(FINGER_NAMES):
        ds.step(run["t"], series(run, "finger_drive_state", i), where="post", lw=1, ls="-.", label=name)
    ds.set_yticks(sorted(DRIVE_STATE))
    ds.set_yticklabels([DRIVE_STATE[k] for k in sorted(DRIVE_STATE)], fontsize=7)
    ds.set_title("CiA 402 drive states")
    ds.set_xlabel("s since the first status")
    ds.legend(fontsize=6, ncol=5, loc="lower right")
    return fig


PLOTS = (("positions", plot_positions), ("velocities", plot_velocities), ("currents", plot_currents),
         ("temperatures", plot_temperatures), ("fingers", plot_fingers), ("bus", plot_bus),
         ("events", plot_events))


def write_plots(run, out, dpi):
    os.makedirs(out, exist_ok=True)
    written = []
    for name, make in PLOTS:
        fig = make(run)
        for ax in fig.axes:
            ax.grid(True, alpha=0.3)
        if fig.axes and not fig.axes[-1].get_xlabel():
            fig.axes[-1].set_xlabel("s since the first status")
        fig.tight_layout()
        path = os.path.join(out, name + ".png")
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written


class Parser(argparse.ArgumentParser):
    def error(self, message):  # status 1 for bad arguments, as every jaco2 command
        self.print_usage(sys.stderr)
        fail(message)


def main(argv):
    ap = Parser(
        prog=PROG, description=__doc__.split("\n\n", 1)[1].rsplit("\n\nExit status", 1)[0],
        epilog="Examples:\n  jaco2 plot build/runs/latest\n  jaco2 plot build/runs/latest --out /tmp/plots\n\n"
               "Exit status: 0 plots written, 1 bad arguments or RUN not a run folder, 2 nothing to plot.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", metavar="RUN", help="a make run folder (build/runs/<UTC time>, build/runs/latest)")
    ap.add_argument("-o", "--out", metavar="DIR", help="where the PNGs go (default RUN/plots)")
    ap.add_argument("--dpi", type=int, default=80, help="resolution of the PNGs (default 80)")
    args = ap.parse_args(argv)
    if args.dpi < 20 or args.dpi > 600:
        fail("--dpi %d: expected 20..600" % args.dpi)
    try:
        run = load_run(args.run)
    except NotARun as e:
        code = 2 if "holds no" in str(e) else 1
        fail(str(e), code)
    out = args.out or os.path.join(args.run, "plots")
    try:
        paths = write_plots(run, out, args.dpi)
    except OSError as e:
        fail("cannot write the plots into %s: %s (choose another --out DIR)" % (out, e))
    print("%s: %d statuses over %.1f s, %d events from %s" % (PROG, len(run["s"]), run["t"][-1],
                                                          len(run["events"]), args.run))
    for p in paths:
        print("  " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
