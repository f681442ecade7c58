#!/usr/bin/env python3
"""No file but the arm's one source holds a seed number.

What it does: takes the distinctive figures from firmware/od/jaco2_arm.py
itself (the lengths, the masses of 0.57 kg and more, the position limits of
joints 2 and 3 and the finger travel in mm, um and mdeg, the speed caps in mdeg/s, the
fingers' 30 mm/s in mdeg/s and the seed's rounded 10 800 deg/s, the current
caps in mA on a line that says mA, A, cap or current), spells each one the
ways code and docs write it (310000, 310000.0, 310000u, 310 000; 0.41,
0.4100), and looks for them in every file git knows of (tracked or new, not
ignored). It fails, naming file:line and the figure, for any hit outside the
source, the files generated from it (docs/arm.md, docs/protocol.md, the EDS and DCF
files) and the seed itself.

What it does not catch: figures too common to tell from other numbers (the
+-10 000 deg limits, 50 deg = 50000 mdeg, 19 deg, 180 deg, 36 or 48 deg/s
and 6 or 8 rpm, 1.5 A, the mass of 0.60 kg, 80 degC), a seed number spelt
another way (a product such as 2 * 0.2073, 3.6e4, a hexadecimal constant),
and values derived from the seed's (the forward kinematics of a pose, d4b).
ALLOWED below names the files that may quote some figures, each with its
reason (a test's expected value computed by hand, sample data, a
coincidence, the record of the decisions); a line may carry
`seed-value: <reason>` for the same purpose, and the lines between the
bench-table markers (MEASURED) are measured figures, not quoted ones.

Prints one line per hit and "N passed, N failed"; exit status 0 when clean.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "firmware", "od"))
import jaco2_arm as arm  # noqa: E402

SOURCE = "firmware/od/jaco2_arm.py"
# Generated from the source (and shipped), or the seed itself.
PRODUCTS = ("docs/arm.md", "docs/protocol.md", "firmware/od/eds/", "firmware/od/dcf/")
SKIP_EXT = (".png", ".jpg", ".svg", ".pdf", ".gz", ".jar", ".log")
MARKER = "seed-value:"
# Measured figures a program writes between these markers (make bench's
# table, tests/bench/run.sh --doc): counts of SYNCs and frames, never a
# seed value, whatever number they happen to be (18 900 SYNCs, the finger's
# travel in um).
MEASURED = ("<!-- bench-table begin -->", "<!-- bench-table end -->")
# Files that quote the seed's figures for a stated reason, and which figures
# (prefixes of the "what" of figures()) they may quote.
ALLOWED = {
    "docs/decisions.md": (("",), "the record of the decisions on the seed's figures quotes them"),
    "docs/kinematics.md": (("",), "derivations and worked examples by hand (the table of record: docs/arm.md)"),
    "docs/simulation.md": (("length", "mass"), "the simulator's DH and mass tables add frames and positions"),
    "tests/host/test_cli.sh": (("length",), "forward kinematics of a pose computed by hand"),
    "tests/host/test_cli_args.cpp": (("length",), "JSON of a pose's forward kinematics, by hand"),
    "tests/host/test_kin.cpp": (("length",), "forward kinematics of a pose computed by hand"),
    "tests/host/lcm_sample.cpp": (("length", "finger travel"), "sample message data"),
    "tests/host/test_lcmtypes.py": (("length", "finger travel"), "sample message data"),
    "tests/host/test_telemetry.cpp": (("finger travel",), "expected finger openings computed by hand"),
    "tests/unit/test_fw_thermal.c": (("length",), "a derating factor of 0.41, not a length"),
    "tests/sim/test_bus_bits.c": (("small speed",), "48 000 ns of a frame's bits, not a speed"),
}


def int_pattern(v):
    """310000 as 310000, 310000.0, 310000u, 310 000 (not inside a longer number)."""
    plain = str(abs(v))
    spaced = f"{abs(v):,}".replace(",", "[ \u202f\u2009]")
    body = f"(?:{plain}|{spaced})" if spaced != plain else plain
    return rf"(?<![\w.]){body}(?:\.0+)?[uUlLf]*(?![\w.]*\d)"


def dec_pattern(text):
    """0.4100 as 0.41, 0.410, 0.4100 (not inside a longer number)."""
    t = text.rstrip("0")
    return rf"(?<![\w.]){re.escape(t)}0*(?![\d])"


def figures():
    """(compiled regex, line filter or None, what) for every distinctive figure."""
    out = []
    for name, (v, line, what) in arm.SEED_LENGTHS_M.items():
        out.append((dec_pattern(v), None, f"length {name} (seed line {line})"))
    for name, v in arm.SEED_MASSES_KG:
        if float(v) < 0.59 or float(v) > 0.61:     # 0.60 is too common to tell
            out.append((dec_pattern(v), None, f"mass {name}"))
    for n in (2, 3, 7):
        for x in (arm.POS_MIN_MDEG[n], arm.POS_MAX_MDEG[n]):
            if abs(x) > 100000:                     # 50 000 and 19 000 are too common
                out.append((int_pattern(x), None, f"position limit of node {n} (mdeg)"))
    out.append((dec_pattern(arm.SEED_FINGER_TRAVEL_MM), None, "finger travel (mm)"))
    out.append((int_pattern(arm.FINGER_TRAVEL_UM), None, "finger travel (um)"))
    out.append((int_pattern(int(arm.FINGER_30MM_S_MDEG_S)), None, "the fingers' 30 mm/s in mdeg/s"))
    out.append((int_pattern(arm.SPEED_CAP_MDEG_S["finger"]), None, "finger speed cap (mdeg/s)"))
    out.append((int_pattern(arm.SPEED_CAP_MDEG_S["finger"] // 1000), None, "finger speed cap (deg/s)"))
    out.append((int_pattern(10800), None, "the seed's rounded finger speed 10 800 deg/s (not used)"))
    for k in ("big", "small"):
        out.append((int_pattern(arm.SPEED_CAP_MDEG_S[k]), None, f"{k} speed cap (mdeg/s)"))
    # 1500 mA written as a current: "1500 mA", or on a line about a cap or a current
    current_line = re.compile(r"(?<![\w.])1[456]00(?:\.0*)?[uf]?\s*mA\b|[Cc]ap\b|_cap|[Cc]urrent")
    for k in arm.KINDS:
        out.append((int_pattern(arm.CURRENT_CAP_MA[k]), current_line, f"{k} current cap (mA)"))
    return [(re.compile(p), f, w) for p, f, w in out]


def files():
    r = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                       cwd=ROOT, capture_output=True, text=True, check=True)
    for path in sorted(set(r.stdout.split("\n"))):
        if not path or path == SOURCE or path.startswith(PRODUCTS) or path.endswith(SKIP_EXT):
            continue
        if path == "tests/od/check_seed_values.py" or not os.path.isfile(os.path.join(ROOT, path)):
            continue
        yield path


def main():
    figs = figures()
    hits = 0
    checked = 0
    for path in files():
        try:
            with open(os.path.join(ROOT, path), encoding="utf-8") as f:
                lines = f.read().split("\n")
        except (UnicodeDecodeError, OSError):
            continue
        checked += 1
        measured = False
        for no, line in enumerate(lines, 1):
            if MEASURED[0] in line or MEASURED[1] in line:
                measured = MEASURED[0] in line
                continue
            if MARKER in line or measured:
                continue
            allowed = ALLOWED.get(path, ((), ""))[0]
            for rx, only, what in figs:
                if what.startswith(allowed):
                    continue
                if rx.search(line) and (only is None or only.search(line)):
                    hits += 1
                    print(f"FAIL {path}:{no}: {what}: {line.strip()[:120]}")
                    break
    # The check can fail: a seed number in a file of its own is found.
    cap_line = f".current_cap_mA = {arm.CURRENT_CAP_MA['small']},"
    probe = [rx for rx, _f, _w in figs if rx.search(f"x = {arm.SEED_LENGTHS_M['D3'][0]};")]
    probe_mA = [rx for rx, f, _w in figs if rx.search(cap_line) and f is not None and f.search(cap_line)]
    ok_probe = len(probe) == 1 and len(probe_mA) == 1
    print(f"{'ok  ' if ok_probe else 'FAIL'} the check finds a seed length and a current cap in a line of code")
    print(f"{'ok  ' if hits == 0 else 'FAIL'} {checked} files, {len(figs)} figures: "
          f"{hits} seed value(s) outside {SOURCE} and what it generates")
    failed = (hits != 0) + (not ok_probe)
    print(f"{2 - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
