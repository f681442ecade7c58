#!/usr/bin/env python3
"""Suite fuzz_ledger: tests/fuzz/ledger.py, the fuzzing ledger's parsing and arithmetic (the
executions counted along a harness's chain of corpora, the open findings, the goal), its answers
to bad lines (each naming the file and line), its appends, and the checked-in ledger
tests/fuzz/ledger.tsv well formed. Prints "N passed, N failed"."""
import hashlib
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import ledger  # noqa: E402

passed = failed = 0


def check(name, cond, detail=""):
    global passed, failed
    if cond:
        passed += 1
        print(f"ok   {name}")
    else:
        failed += 1
        print(f"FAIL {name}" + (f": {detail}" if detail else ""))


def line(harness="node", execs=1000, start="a" * 12, end="b" * 12, ids=(), **kw):
    f = {"date": "2026-12-18T17:40:00Z", "commit": "e650b90abcde", "harness": harness,
         "source": "0123456789ab", "execs": str(execs), "cpu_s": "12.5", "findings": str(len(ids)),
         "edges": "1160", "features": "5673", "corpus_start": start, "corpus_end": end,
         "corpus_files": "1167", "finding_ids": ",".join(ids) or "-"}
    f.update(kw)
    return "\t".join(f[c] for c in ledger.COLUMNS)


def write(d, name, lines, header=True):
    p = os.path.join(d, name)
    with open(p, "w", encoding="utf-8") as f:
        f.write("# a comment\n")
        if header:
            f.write(ledger.HEADER + "\n")
        for ln in lines:
            f.write(ln + "\n")
    return p


def error_of(fn):
    try:
        fn()
    except ledger.LedgerError as e:
        return str(e)
    return None


def cli(*args):
    r = subprocess.run([sys.executable, os.path.join(HERE, "ledger.py"), *args],
                       capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


H = {c: c[0] * 12 for c in "abcdefgh"}
crash = b"a crashing input"
crash_id = hashlib.sha1(crash).hexdigest()
other_id = hashlib.sha1(b"another").hexdigest()

with tempfile.TemporaryDirectory() as T:
    fixed = os.path.join(T, "findings")
    os.makedirs(os.path.join(fixed, "node"))

    # the chain: three runs, each from the corpus the one before left
    p = write(T, "chain.tsv", [line(execs=10, start=H["a"], end=H["b"]),
                               line(harness="sbc", execs=7, start=H["e"], end=H["f"]),
                               line(execs=20, start=H["b"], end=H["c"]),
                               line(execs=30, start=H["c"], end=H["c"])])
    rows = ledger.read(p)
    counted, since, open_ids, mine = ledger.totals(rows, "node", fixed)
    check("a chain of three runs adds up", (counted, since, len(mine)) == (60, None, 3),
          f"{counted} {since} {len(mine)}")
    check("another harness's lines count apart", ledger.totals(rows, "sbc", fixed)[0] == 7)
    check("a harness without lines has none", ledger.totals(rows, "pose", fixed)[0] == 0)

    # a run that started from another corpus starts the count again
    p = write(T, "broken.tsv", [line(execs=10, start=H["a"], end=H["b"]),
                                line(execs=20, start=H["d"], end=H["e"]),
                                line(execs=40, start=H["e"], end=H["e"])])
    counted, since, _, _ = ledger.totals(ledger.read(p), "node", fixed)
    check("a run from another corpus counts from itself", counted == 60, str(counted))
    check("... and the count names the line", since == f"{p}:4", str(since))

    # findings: no reset, open until the same contents are in FIXED/NAME
    p = write(T, "found.tsv", [line(execs=10, start=H["a"], end=H["b"], ids=[crash_id, other_id]),
                               line(execs=5, start=H["b"], end=H["b"], ids=[crash_id])])
    counted, _, open_ids, _ = ledger.totals(ledger.read(p), "node", fixed)
    check("a finding resets nothing", counted == 15, str(counted))
    check("findings are listed once each", open_ids == [crash_id, other_id], str(open_ids))
    with open(os.path.join(fixed, "node", "named-for-the-defect"), "wb") as f:
        f.write(crash)
    open_ids = ledger.totals(ledger.read(p), "node", fixed)[2]
    check("a finding kept in findings/NAME is fixed", open_ids == [other_id], str(open_ids))

    # the goal
    check("goal: 50 M and no open finding", ledger.goal(50_000_000, []) == "yes")
    check("goal: short of 50 M, the share", ledger.goal(12_500_000, []) == "25.0%")
    check("goal: an open finding", ledger.goal(60_000_000, [crash_id]) == "no")
    rc, out, _ = cli("total", write(T, "goal.tsv", [line(execs=30_000_000, end=H["b"]),
                                                   line(execs=20_000_000, start=H["b"])]), "node", fixed)
    check("ledger.py total: counted, open, goal", (rc, out) == (0, "50000000 0 yes\n"), f"{rc} {out!r}")
    rc, out, _ = cli("total", os.path.join(T, "missing.tsv"), "node", fixed)
    check("ledger.py total: no ledger yet", (rc, out) == (0, "0 0 0.0%\n"), f"{rc} {out!r}")

    # bad lines: each named, file and line
    bad = {
        "a field missing": (line().rsplit("\t", 1)[0], "12 fields, a line has 13"),
        "execs not a number": (line(execs="12k"), "execs '12k' is not a whole number"),
        "a negative number": (line(edges="-1"), "edges '-1' is not a whole number"),
        "a local time": (line(date="2026-12-18 17:40"), "date '2026-12-18 17:40' is not a UTC time"),
        "a short digest": (line(start="abc"), "corpus_start 'abc' is not 12 hex digits"),
        "findings and ids disagree": (line(findings="2", finding_ids=crash_id),
                                      "findings 2 but 1 finding_ids"),
        "a finding twice": (line(ids=[crash_id, crash_id]), "a finding listed twice"),
    }
    for what, (text, msg) in bad.items():
        p = write(T, "bad.tsv", [line(), text])
        err = error_of(lambda: ledger.read(p))
        check(f"bad line, {what}: named", err is not None and err.startswith(f"{p}:4: ") and msg in err,
              str(err))
    p = write(T, "nohead.tsv", [line()], header=False)
    err = error_of(lambda: ledger.read(p))
    check("a ledger without its header", err is not None and err.startswith(f"{p}:2: "), str(err))
    p = write(T, "bad.tsv", [line(), line(cpu_s="1,5")])
    rc, _, err = cli("check", p)
    check("ledger.py check: exit 2, the line named", rc == 2 and f"{p}:4: cpu_s '1,5'" in err, f"{rc} {err}")

    # appends: the header first, a bad line refused, a bad ledger refused
    p = os.path.join(T, "new.tsv")
    ledger.append(p, line(execs=3).split("\t"))
    ledger.append(p, line(execs=4).split("\t"))
    rows = ledger.read(p)
    check("append: header, then the lines", [r["execs"] for r in rows] == ["3", "4"], str(rows))
    err = error_of(lambda: ledger.append(p, line(execs="x").split("\t")))
    check("append: a bad line refused", err is not None and "the new line: execs 'x'" in err, str(err))
    check("append: nothing written when refused", len(ledger.read(p)) == 2)
    p = write(T, "bad.tsv", [line(execs="x")])
    err = error_of(lambda: ledger.append(p, line().split("\t")))
    check("append: refused on a bad ledger", err is not None and f"{p}:3: " in err, str(err))

    # the digest: contents, not names
    a, b = os.path.join(T, "ca"), os.path.join(T, "cb")
    for d, names in ((a, ("x", "y")), (b, ("1", "2"))):
        os.makedirs(d)
        for nm, data in zip(names, (b"one", b"two")):
            with open(os.path.join(d, nm), "wb") as f:
                f.write(data)
    check("digest: the same contents, other names", ledger.digest(a) == ledger.digest(b))
    with open(os.path.join(b, "3"), "wb") as f:
        f.write(b"three")
    check("digest: a file added", ledger.digest(a) != ledger.digest(b))

checked_in = os.path.join(HERE, "ledger.tsv")
err = error_of(lambda: ledger.read(checked_in))
check("tests/fuzz/ledger.tsv well formed", err is None, str(err))

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
