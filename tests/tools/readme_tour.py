"""The README's "first ten minutes", run as written (suite readme_tour).

The blocks after the README's `<!-- tour: NAME -->` markers, in order:
  run      one command: `make run` on a named simulated bus, started here
           under a pseudo-terminal as a first terminal would run it;
  while    shell lines run one by one while it runs (a second terminal);
  canopen  a python-canopen script run with the project's venv;
  after    shell lines run after Ctrl-C has been typed into the first.
Two paths are moved into this run's own folder (the bus socket, the run
folder); nothing else is changed. Each line must succeed and print what it
is there to show. Run inside a network namespace of its own (LCM ttl=0).
Prints "N passed, N failed".

  python3 tests/tools/readme_tour.py TMPDIR
"""
import json
import os
import pty
import re
import select
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TMP = sys.argv[1]
BUS, RUNS = "/tmp/jaco2-tour.bus", "build/runs/latest"
results = {"pass": 0, "fail": 0}


def check(name, cond, detail=""):
    results["pass" if cond else "fail"] += 1
    print(("ok   " if cond else "FAIL ") + name)
    if not cond and detail:
        print("     | " + "\n     | ".join(detail.strip().splitlines()[-15:]))


def blocks():
    """{name: text} of every fenced block after a tour marker."""
    text = open(os.path.join(ROOT, "README.md")).read()
    found = {}
    for m in re.finditer(r"<!-- tour: (\w+) -->\n```\w*\n(.*?)```", text, re.S):
        found[m.group(1)] = m.group(2)
    return found


def local(s):
    """The README's paths moved into this run's folder."""
    return s.replace(BUS, os.path.join(TMP, "tour.bus")).replace(RUNS, os.path.join(TMP, "run"))


def sh(line, timeout=600):
    p = subprocess.run(["bash", "-c", local(line)], cwd=ROOT, capture_output=True, text=True,
                       timeout=timeout)
    return p.returncode, p.stdout + p.stderr


class FirstTerminal:
    """`make run` under a pseudo-terminal; Ctrl-C typed as a user would."""

    def __init__(self, cmd):
        env = dict(os.environ, RUN_DIR=os.path.join(TMP, "run"))
        self.pid, self.fd = pty.fork()
        if self.pid == 0:
            os.chdir(ROOT)
            os.execvpe("bash", ["bash", "-c", local(cmd)], env)
        self.out = b""

    def read(self, seconds):
        end = time.time() + seconds
        while time.time() < end:
            if not select.select([self.fd], [], [], 0.2)[0]:
                continue
            try:
                chunk = os.read(self.fd, 65536)
            except OSError:
                return False
            if not chunk:
                return False
            self.out += chunk
        return True

    def ctrl_c(self, seconds=60):
        """Types Ctrl-C; the command's exit status (None: still running after seconds)."""
        os.write(self.fd, b"\x03")
        end = time.time() + seconds
        while time.time() < end:
            self.read(0.5)  # the closing lines (also after the pty's end: returns at once)
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                return os.waitstatus_to_exitcode(status)
            time.sleep(0.1)
        os.kill(self.pid, 9)
        os.waitpid(self.pid, 0)
        return None

    def text(self):
        return self.out.decode("utf-8", "replace")


def wait_for_arm(term, seconds=240):
    """Until the daemon says all nine drives are enabled (jaco2 status)."""
    end = time.time() + seconds
    while time.time() < end:
        if not term.read(1.0):
            return False  # the first terminal's command ended
        rc, out = sh("build/bin/jaco2 status", timeout=30)
        if rc == 0:
            try:
                if json.loads(out[out.index("{"):]).get("drives_enabled") == 9:
                    return True
            except ValueError:
                pass
    return False


WHILE_CHECKS = [  # (what a line starts with, what its output must hold)
    ("build/bin/jaco2 joint", r'"event": "done"'),
    ("build/bin/jaco2 status", r'"drives_enabled": 9'),
    ("build/bin/jaco2 sdo read", r"Position actual value = \d+"),
    ("build/bin/jaco2 scan", r"9 nodes answered"),
    ("timeout -s INT 2 build/venv/bin/python -m can.logger", r"(Timestamp: .*ID: .*\n.*){20}"),
]


def main():
    b = blocks()
    for name in ("run", "while", "canopen", "after"):
        check(f"README has the tour block '{name}'", name in b)
    if results["fail"]:
        return
    run_cmd = b["run"].strip()
    check("the run block is one command", "\n" not in run_cmd, run_cmd)
    term = FirstTerminal(run_cmd)
    up = wait_for_arm(term)
    check(f"first terminal: `{run_cmd}` brings the arm up (9 drives enabled)", up, term.text())
    if up:
        lines = [ln for ln in b["while"].splitlines() if ln.strip()]
        for line in lines:
            rc, out = sh(line)
            # timeout ends a command that runs until Ctrl-C: its own status is 124
            ok_rc = rc == 0 or (line.startswith("timeout ") and rc == 124)
            want = next((w for start, w in WHILE_CHECKS if line.startswith(start)), None)
            check(f"second terminal: `{line}` (exit {rc})",
                  ok_rc and want is not None and re.search(want, out) is not None, out)
        check("every line of the while block is checked", len(lines) == len(WHILE_CHECKS))
        p = subprocess.run([os.path.join(ROOT, "build/venv/bin/python"), "-c", local(b["canopen"])],
                           cwd=ROOT, capture_output=True, text=True, timeout=120)
        got = p.stdout.splitlines()
        check("python-canopen: the node's name and its position in deg",
              p.returncode == 0 and len(got) == 2 and got[0].strip() != ""
              and re.fullmatch(r"Position actual value 1[45]\d(\.\d+)? deg", got[1]) is not None,
              p.stdout + p.stderr)
    status = term.ctrl_c()
    text = term.text()
    check(f"Ctrl-C in the first terminal: make exits 0 (status {status}), the run folder named",
          status == 0 and "Run folder: " in text and "make: ***" not in text, text)
    after = [ln for ln in b["after"].splitlines() if ln.strip()]
    rc, out = sh(after[0])
    pngs = [f for f in os.listdir(os.path.join(TMP, "run", "plots"))
            if f.endswith(".png")] if os.path.isdir(os.path.join(TMP, "run", "plots")) else []
    check(f"`{after[0]}` writes the plots ({len(pngs)} PNGs)", rc == 0 and len(pngs) >= 5, out)
    rc, out = sh(after[1])
    decoded = [ln for ln in out.splitlines() if "TPDO1_node2" in ln and " deg" in ln]
    check(f"`{after[1]}` decodes joint 2's TPDO1 in deg", rc == 0 and len(decoded) == 3, out)
    check("every line of the after block is run", len(after) == 2)


if __name__ == "__main__":
    try:
        main()
    finally:
        print("%d passed, %d failed" % (results["pass"], results["fail"]))
    sys.exit(1 if results["fail"] else 0)
