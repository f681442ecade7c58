#!/usr/bin/env python3
"""The fuzzing ledger (tests/fuzz/ledger.tsv): one line per harness per run of
`tests/fuzz/run.sh --ledger`, and the cumulative figures made from it
(tests/fuzz/README.md, "The ledger").

  ledger.py check LEDGER                   every line well formed (exit 2 naming the first bad one)
  ledger.py append LEDGER FIELD...         one line of the COLUMNS' fields, checked, under a lock
  ledger.py total LEDGER NAME [FIXED]      "EXECS OPEN GOAL" of NAME: the counted executions, the
                                           open findings, "yes" or the share of the goal reached
  ledger.py summary LEDGER [FIXED]         a table: every harness of the ledger
  ledger.py digest DIR                     the digest of a corpus directory (its files' contents)

FIXED is the directory of past findings (default tests/fuzz/findings): a finding of the ledger is
fixed once a file of the same contents is in FIXED/NAME (`make test` replays it there).

How the total is counted: the executions of a harness's lines in order, as long as each line's
corpus_start is the corpus_end of the harness's line before it (the run started from the corpus the
runs before it left); a line that started from another corpus starts the count again from itself.
A finding resets nothing: it is listed (open) until fixed. The goal: GOAL_EXECS executions counted
and no open finding.
"""
import fcntl
import hashlib
import os
import re
import sys

GOAL_EXECS = 50_000_000
COLUMNS = ("date", "commit", "harness", "source", "execs", "cpu_s", "findings", "edges",
           "features", "corpus_start", "corpus_end", "corpus_files", "finding_ids")
HEADER = "\t".join(COLUMNS)

_WHOLE = (re.compile(r"^(0|[1-9][0-9]*)$"), "a whole number")
_HEX12 = (re.compile(r"^[0-9a-f]{12}$"), "12 hex digits")
FORMS = {
    "date": (re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ$"), "a UTC time like 2026-12-18T17:40:00Z"),
    "commit": (re.compile(r"^[0-9a-f]{7,40}\+?$"), "a commit's hex digits (+: a changed tree)"),
    "harness": (re.compile(r"^[a-z0-9_]+$"), "a harness name"),
    "source": _HEX12,
    "execs": _WHOLE,
    "cpu_s": (re.compile(r"^(0|[1-9][0-9]*)(\.[0-9]+)?$"), "a number of seconds"),
    "findings": _WHOLE,
    "edges": _WHOLE,
    "features": _WHOLE,
    "corpus_start": _HEX12,
    "corpus_end": _HEX12,
    "corpus_files": _WHOLE,
    "finding_ids": (re.compile(r"^(-|[0-9a-f]{40}(,[0-9a-f]{40})*)$"),
                    "'-' or the findings' SHA-1s, comma-separated"),
}


class LedgerError(Exception):
    pass


def parse_line(fields, where):
    """The fields of one line as a dict, or LedgerError naming WHERE and the problem."""
    if len(fields) != len(COLUMNS):
        raise LedgerError(f"{where}: {len(fields)} fields, a line has {len(COLUMNS)} ({HEADER})")
    row = dict(zip(COLUMNS, fields))
    for col in COLUMNS:
        form, what = FORMS[col]
        if not form.match(row[col]):
            raise LedgerError(f"{where}: {col} '{row[col]}' is not {what}")
    ids = [] if row["finding_ids"] == "-" else row["finding_ids"].split(",")
    if len(ids) != int(row["findings"]):
        raise LedgerError(f"{where}: findings {row['findings']} but {len(ids)} finding_ids")
    if len(set(ids)) != len(ids):
        raise LedgerError(f"{where}: a finding listed twice in finding_ids")
    row["ids"] = ids
    row["where"] = where
    return row


def read(path):
    """Every line of the ledger (a missing ledger has none)."""
    if not os.path.exists(path):
        return []
    rows = []
    seen_header = False
    with open(path, encoding="utf-8") as f:
        for no, line in enumerate(f, 1):
            line = line.rstrip("\n")
            where = f"{path}:{no}"
            if not line.strip() or line.startswith("#"):
                continue
            if not seen_header:
                if line != HEADER:
                    raise LedgerError(f"{where}: the first line that is not a comment must be the "
                                      f"header: {HEADER}")
                seen_header = True
                continue
            rows.append(parse_line(line.split("\t"), where))
    return rows


def totals(rows, name, fixed_dir):
    """(counted executions, the line the count starts at or None, open finding ids, lines) of NAME."""
    mine = [r for r in rows if r["harness"] == name]
    counted, since, prev_end = 0, None, None
    for r in mine:
        if prev_end is not None and r["corpus_start"] != prev_end:
            counted, since = 0, r["where"]
        counted += int(r["execs"])
        prev_end = r["corpus_end"]
    found = []
    for r in mine:
        found += [i for i in r["ids"] if i not in found]
    fixed = set()
    d = os.path.join(fixed_dir, name)
    if os.path.isdir(d):
        for f in sorted(os.listdir(d)):
            p = os.path.join(d, f)
            if os.path.isfile(p):
                with open(p, "rb") as fh:
                    fixed.add(hashlib.sha1(fh.read()).hexdigest())
    return counted, since, [i for i in found if i not in fixed], mine


def goal(counted, open_ids):
    if counted >= GOAL_EXECS and not open_ids:
        return "yes"
    if open_ids:
        return "no"
    return f"{100 * counted / GOAL_EXECS:.1f}%"


def digest(d):
    """12 hex digits of SHA-1 over the sorted SHA-1s of the files' contents (names do not count)."""
    sums = []
    for root, _, files in os.walk(d):
        for f in files:
            with open(os.path.join(root, f), "rb") as fh:
                sums.append(hashlib.sha1(fh.read()).hexdigest())
    return hashlib.sha1("".join(s + "\n" for s in sorted(sums)).encode()).hexdigest()[:12]


def append(path, fields):
    row = parse_line(fields, "the new line")
    with open(path, "a+", encoding="utf-8") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        f.seek(0)
        existing = f.read()
        read(path)  # the lines already there are well formed
        if not existing.strip():
            f.write("# tests/fuzz/ledger.tsv: written by tests/fuzz/run.sh --ledger "
                    "(tests/fuzz/README.md, \"The ledger\")\n" + HEADER + "\n")
        elif not existing.endswith("\n"):
            f.write("\n")
        f.write("\t".join(row[c] for c in COLUMNS) + "\n")


def human(n):
    return f"{n:,}".replace(",", " ")


def main(argv):
    usage = __doc__.split("\n\n")[1]
    if len(argv) < 2:
        print(usage, file=sys.stderr)
        return 2
    cmd, args = argv[1], argv[2:]
    try:
        if cmd == "check" and len(args) == 1:
            rows = read(args[0])
            print(f"{args[0]}: {len(rows)} lines, well formed")
        elif cmd == "append" and len(args) == 1 + len(COLUMNS):
            append(args[0], args[1:])
        elif cmd == "total" and len(args) in (2, 3):
            fixed = args[2] if len(args) == 3 else "tests/fuzz/findings"
            counted, _, open_ids, _ = totals(read(args[0]), args[1], fixed)
            print(counted, len(open_ids), goal(counted, open_ids))
        elif cmd == "summary" and len(args) in (1, 2):
            fixed = args[1] if len(args) == 2 else "tests/fuzz/findings"
            rows = read(args[0])
            print(f"{'harness':<9} {'runs':>5} {'counted execs':>15} {'cpu h':>7} {'open':>5} "
                  f"{'goal':>6}  counted from")
            for name in sorted({r["harness"] for r in rows}):
                counted, since, open_ids, mine = totals(rows, name, fixed)
                cpu = sum(float(r["cpu_s"]) for r in mine) / 3600
                print(f"{name:<9} {len(mine):>5} {human(counted):>15} {cpu:>7.2f} {len(open_ids):>5} "
                      f"{goal(counted, open_ids):>6}  {since or 'the first line'}")
                for i in open_ids:
                    print(f"    open finding {i} (build/fuzz/findings/{name}/)")
        elif cmd == "digest" and len(args) == 1:
            if not os.path.isdir(args[0]):
                raise LedgerError(f"{args[0]}: no such directory")
            print(digest(args[0]))
        else:
            print(f"ledger: unknown command or wrong arguments: {' '.join(argv[1:])}\n{usage}",
                  file=sys.stderr)
            return 2
    except LedgerError as e:
        print(f"ledger: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
