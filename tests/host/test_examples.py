#!/usr/bin/env python3
"""Suite "host_examples": every `jaco2 ...` command the project shows is run,
so that no example rots.

Where the commands come from (found here, never listed by hand):
  - the "Examples:" block of `jaco2 --help` and of `jaco2 CMD --help` for
    every subcommand of `jaco2 --help`;
  - README.md and docs/*.md: every line of a fenced block that starts with
    `jaco2 ` or `build/bin/jaco2 `, and every inline `jaco2 ...` span.

How each runs, on the simulated arm (build/bin/jaco2-sim, a sim bus of its
own in a temporary directory; this script runs in a network namespace of its
own, tests/host/test_examples.sh, so that LCM stays inside):
  - `jaco2 telemetry` without a bus gets the arm's (its default is
    socketcan:vcan0, which this machine may not have);
  - a span that is only a name (`jaco2 recover`), or holds a placeholder
    (NODE, COMMAND, `...`, `|`, `[`), or reads a recording (RECORDING below),
    is checked to name a subcommand (`jaco2 CMD --help` exits 0); output
    redirections are dropped; a span that is output (`jaco2 joint:
    refused ...`) is skipped;
  - every bus in a command (sim:/tmp/jaco2-bus.sock, sim:PATH, socketcan:vcan0
    ...) becomes the simulated arm's bus: the same command on another bus;
    `--duration N` is cut to 3 s and `--hold N` to 1 s;
  - a command that names a bus, or does not touch the arm, runs with no
    daemon (the arm's commands are then the master themselves); one that
    gives no bus runs beside `jaco2 telemetry --accept-commands` on the arm,
    as the docs show it (make run); `--clock lockstep` runs on a lockstep
    simulated arm of its own (jaco2-sim -c lockstep -H 1);
  - a command that runs until Ctrl-C (telemetry without --duration, monitor
    without --once, up as the master without --hold) must still be running
    after 4 s and stop on SIGINT; every other command must exit 0, except the
    few that the docs show refused (EXPECT below);
  - a command that fails is run once more after `jaco2 recover` (a loaded
    machine can stall a master or an SDO server; the line says so): an
    example that rotted fails both times.
Prints "N passed, N failed".
"""
import glob
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
os.chdir(ROOT)
J = "build/bin/jaco2"
# the optimised simulator when built (less load on a shared machine)
SIM = "build/opt/bin/jaco2-sim" if os.access("build/opt/bin/jaco2-sim", os.X_OK) else "build/bin/jaco2-sim"
# A loaded machine can stall a master's cycle or an SDO server for hundreds of
# ms; the arm then holds (quick stop) as it must. A command that fails is run
# once more after `jaco2 recover` (the line says so): an example that rotted
# fails both times.
# the project's LCM URL, LCM's default (ttl=0), inside the suite's namespace
ENV = {k: v for k, v in dict(os.environ, ASAN_OPTIONS="detect_leaks=0").items() if k != "LCM_DEFAULT_URL"}
# Commands the docs show refused, and the exit status they show.
EXPECT = {"jaco2 joint 2 320": 2}
# Commands that read a recording (an LCM log, a make run folder) are checked
# to name a subcommand here; the suites that make the recording run them as
# written: readme_tour (jaco2 plot build/runs/latest), plot, monitor_tui
# (--replay of a log it records).
RECORDING = re.compile(r"/tmp/arm\.lcm|build/runs/latest")
PLACEHOLDER = re.compile(r"\.\.\.|…|\||\[|\b[A-Z][A-Z0-9_:]{2,}\b")
BUS = re.compile(r"(sim:[^\s'\"]+|socketcan:[A-Za-z0-9_]+)")

passed = failed = 0


def ok(name):
    global passed
    passed += 1
    print(f"ok   {name}", flush=True)


def bad(name, detail=""):
    global failed
    failed += 1
    if len(detail) > 1500:
        detail = detail[:300] + " [...] " + detail[-1200:]
    print(f"FAIL {name}" + (f": {detail}" if detail else ""), flush=True)


def help_examples():
    """(source, command) of every Examples: block of the help texts."""
    out = subprocess.run([J, "--help"], capture_output=True, text=True, env=ENV).stdout
    cmds = sorted(set(re.findall(r"^  ([a-z][a-z-]*) ", out, re.M)))
    texts = [("jaco2 --help", out)]
    for c in cmds:
        texts.append((f"jaco2 {c} --help",
                      subprocess.run([J, c, "--help"], capture_output=True, text=True, env=ENV).stdout))
    found = []
    for src, text in texts:
        block = False
        for line in text.splitlines():
            if re.match(r"^[Ee]xamples:", line):
                block = True
                continue
            if block and not line.strip():
                block = False
            m = re.match(r"^\s+(jaco2 .*)$", line) if block else None
            if m:
                found.append((src, m.group(1)))
    return cmds, found


def doc_commands():
    """(source, command, fenced) of README.md and docs/*.md. Inline code may
    run over a line break: the text outside fences is read a paragraph at a
    time."""
    found = []
    for f in ["README.md"] + sorted(glob.glob("docs/*.md")):
        fence = False
        para, start = [], 0

        def spans():
            text = " ".join(para)
            for m in re.finditer(r"`([^`]*)`", text):
                if re.match(r"(build/bin/)?jaco2 ", m.group(1)):
                    found.append((f"{f}:{start}", m.group(1), False))

        held, held_at = "", 0  # a fenced line continued with a backslash
        for n, line in enumerate(open(f, encoding="utf-8"), 1):
            if line.lstrip().startswith("```"):
                spans()
                para = []
                fence = not fence
                continue
            if fence:
                t = re.sub(r"^\$ ", "", line.strip())
                if held:
                    t, n, held = held + " " + t, held_at, ""
                if t.endswith("\\"):
                    held, held_at = t[:-1].rstrip(), n
                    continue
                if re.match(r"(build/bin/)?jaco2 ", t):
                    found.append((f"{f}:{n}", t, True))
            elif line.strip():
                if not para:
                    start = n
                para.append(line.strip())
            else:
                spans()
                para = []
        spans()
    return found


def strip_comment(cmd):
    return re.sub(r"\s+#.*$", "", cmd).strip()


def normal(cmd):
    """The command as jaco2 ... with its words, comment, output
    redirections (`>/dev/null`, `2>&1`) and a trailing `&` (a daemon a doc
    block starts in the background: run here as any command) dropped."""
    cmd = strip_comment(cmd)
    cmd = re.sub(r"\s+(?:[12]?>\s*/dev/null|2>&1)(?=\s|$)", "", cmd)
    cmd = re.sub(r"\s+&$", "", cmd)
    return re.sub(r"^build/bin/jaco2 ", "jaco2 ", cmd)


def runs_forever(words):
    sub = words[1] if len(words) > 1 else ""
    if sub == "telemetry":
        return not any(w.startswith("--duration") or w == "-d" for w in words)
    if sub == "monitor":
        return not any(w in ("--once", "--default-lcm-url") or w.startswith("--duration") for w in words)
    if sub == "up":
        return not any(w.startswith("--hold") or w.startswith("-H") for w in words)
    return False


def adapt(words, bus):
    """The bus rewritten, durations cut."""
    out = []
    i = 0
    while i < len(words):
        w = BUS.sub(bus, words[i])
        if w in ("--duration", "-d", "--hold", "-H") and i + 1 < len(words):
            out += [w, "3" if w in ("--duration", "-d") else "1"]
            i += 2
            continue
        m = re.match(r"^(--duration|--hold)=", w)
        if m:
            w = m.group(1) + ("=3" if m.group(1) == "--duration" else "=1")
        out.append(w)
        i += 1
    return out


class Arm:
    """jaco2-sim on a sim bus of its own (lockstep: waiting for one host)."""

    def __init__(self, tmp, name, lockstep=False):
        self.bus = f"sim:{tmp}/{name}"
        args = [SIM, "--bus", self.bus] + (["-c", "lockstep", "-H", "1"] if lockstep else [])
        self.log = open(f"{tmp}/{name}.log", "w")
        self.p = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT, env=ENV)
        if not lockstep:
            for _ in range(150):
                r = subprocess.run([J, "sdo", "read", "9", "0x1000", "--bus", self.bus, "--sdo-timeout", "100"],
                                   capture_output=True, env=ENV)
                if r.returncode == 0:
                    break
                time.sleep(0.2)
        else:
            for _ in range(150):
                if os.path.exists(self.bus[4:]):
                    break
                time.sleep(0.1)

    def stop(self):
        self.p.send_signal(signal.SIGTERM)
        try:
            self.p.wait(20)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
        self.log.close()


def recover(bus):
    """`jaco2 recover` on the bus (through the daemon when one runs there)."""
    try:
        subprocess.run([J, "recover", "--bus", bus], capture_output=True, env=ENV, timeout=120)
    except subprocess.TimeoutExpired:
        pass


def run_one(src, cmd, words, bus, retry=True):
    argv = [J] + adapt(words, bus)[1:]
    name = f"{src}: {cmd}"
    forever = runs_forever(words)
    want = EXPECT.get(cmd, 0)
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV,
                         start_new_session=True)
    try:
        out, _ = p.communicate(timeout=4 if forever else 180)
        if (forever or p.returncode != want) and retry:
            print(f"     (failed once, exit {p.returncode}: {out.strip().splitlines()[-1:]}; "
                  f"again after jaco2 recover)", flush=True)
            recover(bus)
            run_one(src, cmd, words, bus, retry=False)
        elif forever:
            bad(name, f"ended (exit {p.returncode}) before Ctrl-C: {out}")
        elif p.returncode != want:
            bad(name, f"exit {p.returncode}, want {want}: {out}")
        else:
            ok(name)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGINT)
        try:
            out, _ = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, _ = p.communicate()
        if forever and p.returncode in (0, 130, -signal.SIGINT):
            ok(name + "  (ran until Ctrl-C)")
        elif retry:
            print(f"     (did not end, exit {p.returncode}; again after jaco2 recover)", flush=True)
            recover(bus)
            run_one(src, cmd, words, bus, retry=False)
        else:
            bad(name, f"did not end (exit {p.returncode} after SIGINT): {out}")


def main():
    cmds, examples = help_examples()
    shown = [(s, c, True) for s, c in examples] + doc_commands()
    seen = set()
    runnable = []  # (src, cmd, words)
    for src, raw, full in shown:
        cmd = normal(raw)
        words = shlex.split(cmd)
        sub = words[1] if len(words) > 1 else ""
        if sub.endswith(":"):
            continue  # output of a command (`jaco2 joint: refused ...`), not a command
        if PLACEHOLDER.search(BUS.sub("sim:X", cmd)) or (not full and len(words) == 2) or \
                RECORDING.search(cmd):
            if ("name", sub) in seen:
                continue
            seen.add(("name", sub))
            subs = sub.split("|")  # `jaco2 up|move|joint ...`: each one
            good = all(c in cmds or c in ("help", "--help", "-h") for c in subs) and all(
                subprocess.run([J] + ([c, "--help"] if c in cmds else [c]), capture_output=True,
                               env=ENV).returncode == 0 for c in subs)
            if good:
                ok(f"{src}: `{cmd}` names a subcommand")
            else:
                bad(f"{src}: `{cmd}`", f"jaco2 {sub} is no subcommand ({', '.join(cmds)})")
            continue
        if cmd in seen:
            continue
        seen.add(cmd)
        if sub == "telemetry" and not BUS.search(cmd):
            words = words + ["--bus", "sim:X"]  # its default is socketcan:vcan0
        runnable.append((src, cmd, words))

    tmp = tempfile.mkdtemp(prefix="host_examples.")
    arm = Arm(tmp, "bus")
    try:
        # 1. no daemon: what names a bus, and what touches no arm
        daemon_side = []
        for src, cmd, words in runnable:
            if "lockstep" in words or "--clock=lockstep" in words:
                continue
            if BUS.search(" ".join(words)) or words[1] in ("fk", "gravity", "accel", "help", "--help", "sdo", "scan"):
                run_one(src, cmd, words, arm.bus)
            else:
                daemon_side.append((src, cmd, words))
        # 2. beside the daemon of make run
        log = open(f"{tmp}/daemon.log", "w")
        d = subprocess.Popen([J, "telemetry", "--bus", arm.bus, "--accept-commands",
                              "--heartbeat-timeout", "2000", "--host-watch", "3000"],
                             stdout=log, stderr=subprocess.STDOUT, env=ENV)
        for _ in range(60):  # `jaco2 up` beside a daemon: are its drives all enabled?
            try:
                if subprocess.run([J, "up"], capture_output=True, env=ENV, timeout=30).returncode == 0:
                    break
            except subprocess.TimeoutExpired:
                pass
            time.sleep(0.5)
        else:
            bad("the daemon beside which the commands run came up", open(f"{tmp}/daemon.log").read())
        for src, cmd, words in daemon_side:
            run_one(src, cmd, words, arm.bus)
        d.send_signal(signal.SIGINT)
        d.wait(60)
        log.close()
        # 3. --clock lockstep: a lockstep arm each
        for src, cmd, words in runnable:
            if "lockstep" in words or "--clock=lockstep" in words:
                ls = Arm(tmp, f"ls{len(cmd)}", lockstep=True)
                run_one(src, cmd, words, ls.bus)
                ls.stop()
    finally:
        arm.stop()
        subprocess.run(["rm", "-rf", tmp])
    print(f"@@ host_examples: {len(runnable)} commands run, {len(seen) - len(runnable)} names checked")
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
