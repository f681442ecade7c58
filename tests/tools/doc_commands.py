#!/usr/bin/env python3
"""Suite "doc_commands": every command README.md and docs/*.md show is run by
a test, and every file, program and make target they name exists.

What it reads (nothing is listed by hand here):
  - Fenced blocks. Each has a language: ```sh for lines a user types,
    ```text for output and diagrams (```c, ```python ... for code). A ```sh
    block is preceded by a marker line that says who runs it:
      <!-- run: here -->        this suite, line by line (below);
      <!-- run: vcan -->        line by line inside one guest of the vcan
                                runner (tests/vcan/run.sh), for lines on
                                vcan0: suite doc_commands_vcan (--vcan), a
                                heavy suite of its own, so that the rest of
                                this one, which mostly waits, runs beside
                                other suites;
      <!-- run: suite NAME -->  the suite NAME of tests/suites.txt, whose
                                scripts read this document's blocks (they
                                must name the document);
      <!-- run: long -->        jobs longer than make test itself (make test,
                                make bench, make soak, ...): each make target
                                must exist (`make -n`) and each script be an
                                executable file of the tree;
      <!-- tour: NAME -->       README's first ten minutes (suite readme_tour).
  - Inline code spans outside fences: a path under build/, tests/, firmware/,
    host/, sim/ or docs/ without a placeholder must exist (a file of the tree,
    or a built file: this suite runs after make all); `make TARGET` must name
    a target.

A line run "here" or in the guest runs with bash from the project root, with
/tmp moved to a folder of its own: a line ending in `&` is started in the
background (it must still be running 1 s later, or have exited 0); a line
whose comment says "Ctrl-C" runs on an 80x24 pseudo-terminal, must still run
after 5 s, and must end (0, or by the SIGINT) when Ctrl-C is typed; every other line must exit 0 within 180 s. What a block
started is stopped when the block ends. Prints "N passed, N failed".

  python3 tests/tools/doc_commands.py TMPDIR          all but the vcan blocks
  python3 tests/tools/doc_commands.py TMPDIR --vcan   the vcan blocks, in a guest
  (both through tests/tools/test_doc_commands.sh [--vcan])
"""
import fcntl
import glob
import os
import pty
import re
import select
import shlex
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
os.chdir(ROOT)
TMP = sys.argv[1] if len(sys.argv) > 1 else "/tmp/doc_commands"
GUEST = "--guest" in sys.argv  # inside the vcan guest: run the blocks of the file given
VCAN = "--vcan" in sys.argv  # suite doc_commands_vcan: start that guest, nothing else
VCAN_SUITE = "doc_commands_vcan"
DOCS = ["README.md"] + sorted(glob.glob("docs/*.md"))
MARK = re.compile(r"<!-- (run: (?:here|vcan|long|suite [\w-]+)|tour: \w+)\b[^>]*-->")
PLACEHOLDER = re.compile(r"<|>|\{|\}|\*|…|\.\.\.|\||\[|^build/$")
# A name in capitals (NAME, FILE) in a path that does not exist is a placeholder.
CAPITALS = re.compile(r"[A-Z][A-Z0-9_]{2,}")
# What a run makes, named by the docs, absent in a fresh tree before it: make run's run
# folders, make bench's programs and table, make faults' table, make test's times (written
# when its suites end).
RUN_MADE = ("build/runs/", "build/bench/", "build/faults/", "build/test-logs/make_test.txt")
# LCM: the default URL (ttl=0), inside the network namespace tests/tools/netns.sh made
# A line that runs tests/run_suites.sh writes its logs here, not into the build/test-logs
# of the make test this suite may be part of (whose suites run beside it with -j).
ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=0", TERM="xterm", COLUMNS="80", LINES="24",
           TEST_LOGS=os.path.join(TMP, "test-logs"))
results = {"pass": 0, "fail": 0}


def check(name, cond, detail=""):
    results["pass" if cond else "fail"] += 1
    print(("ok   " if cond else "FAIL ") + name, flush=True)
    if not cond and detail:
        print("     | " + "\n     | ".join(detail.strip().splitlines()[-12:]), flush=True)


def blocks(path):
    """[(line, language, marker, [(line, text)])] of the document's fences."""
    found, fence, marker, prev = [], None, None, ""
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        s = line.strip()
        if s.startswith("```"):
            if fence is None:
                m = MARK.search(prev)
                fence = (n, s[3:].strip(), m.group(1) if m else None, [])
            else:
                found.append(fence)
                fence = None
        elif fence is not None:
            fence[3].append((n, line.rstrip("\n")))
        if s:
            prev = s
    return found


def commands(lines):
    """Lines of a sh block joined over backslash continuations, comments kept."""
    out, held, at = [], "", 0
    for n, t in lines:
        t = t.strip()
        if held:
            t, n, held = held + " " + t, at, ""
        if t.endswith("\\"):
            held, at = t[:-1].rstrip(), n
            continue
        if t and not t.startswith("#"):
            out.append((n, t))
    return out


def local(text):
    return re.sub(r"(?<![\w/])/tmp/", TMP.rstrip("/") + "/", text)


def typed_ctrl_c(cmd, wait=5.0):
    """cmd on an 80x24 pseudo-terminal; after `wait` s Ctrl-C is typed. Good
    when it still ran then and ended (0, or by the SIGINT) within 20 s."""
    pid, fd = pty.fork()
    if pid == 0:
        # a user's terminal: SIGINT not ignored (a suite started in the background by a
        # non-interactive shell inherits it ignored, and Python programs keep it so)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.execvpe("bash", ["bash", "-c", cmd], ENV)
    fcntl.ioctl(fd, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    out, status = b"", None

    def read(seconds):
        nonlocal out, status
        end = time.time() + seconds
        while time.time() < end and status is None:
            if select.select([fd], [], [], 0.1)[0]:
                try:
                    out += os.read(fd, 65536)
                except OSError:
                    pass
            done, st = os.waitpid(pid, os.WNOHANG)
            if done:
                status = st
    read(wait)
    alive = status is None
    if alive:
        os.write(fd, b"\x03")
        read(20.0)
    hung = status is None
    if hung:
        os.kill(pid, signal.SIGKILL)
        status = os.waitpid(pid, 0)[1]
    os.close(fd)
    text = out.decode(errors="replace")
    ended = os.WIFEXITED(status) and os.WEXITSTATUS(status) in (0, 130) or \
        os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGINT
    if not alive:
        return False, f"ended before Ctrl-C (status {status})\n{text}"
    if hung:
        return False, f"did not end within 20 s of Ctrl-C (killed)\n{text}"
    return ended, f"after Ctrl-C: status {status}\n{text}"


def run_lines(where, cmds):
    """Run a block's commands as the module text says; returns [(name, ok, detail)]."""
    got, started = [], []
    for n, t in cmds:
        name = f"{where}:{n}: {t[:90]}"
        t0 = time.time()
        code, _, comment = t.partition(" #")
        code = code.strip()
        interrupt = "ctrl-c" in comment.lower()
        try:
            if code.endswith("&"):
                # its output into a file: a pipe nobody reads would stop it once full
                log = tempfile.TemporaryFile()
                p = subprocess.Popen(["bash", "-c", local(code[:-1])], env=ENV, start_new_session=True,
                                     stdout=log, stderr=subprocess.STDOUT)
                started.append(p)
                time.sleep(1.0)
                rc = p.poll()
                log.seek(0)
                got.append((name, rc in (None, 0), "" if rc in (None, 0) else log.read().decode(errors="replace")))
            elif interrupt:
                good, detail = typed_ctrl_c(local(code))
                if not good and "did not end" in detail:
                    # once more: a loaded machine can leave a program deaf to Ctrl-C
                    # for a while; a line that hangs fails twice
                    good, again = typed_ctrl_c(local(code))
                    detail = detail + "\n(run once more)\n" + again
                    name += "  (run twice: the first did not end on Ctrl-C)"
                got.append((name, good, detail))
            else:  # output into a file: what the line leaves running must not hold a pipe open
                with tempfile.TemporaryFile() as log:
                    p = subprocess.Popen(["bash", "-c", local(code)], env=ENV, start_new_session=True,
                                         stdout=log, stderr=subprocess.STDOUT)
                    started.append(p)
                    try:
                        rc = p.wait(timeout=180)
                    except subprocess.TimeoutExpired:
                        rc = "none: still running after 180 s"
                    log.seek(0)
                    got.append((name, rc == 0, f"exit {rc}\n{log.read().decode(errors='replace')}"))
        except OSError as e:
            got.append((name, False, str(e)))
        spent = time.time() - t0
        if spent > 5:
            got[-1] = (got[-1][0] + f"  ({spent:.0f} s)",) + got[-1][1:]
    for p in started:  # each line ran in a session of its own: stop what it left
        try:
            os.killpg(p.pid, signal.SIGTERM)
        except (ProcessLookupError, PermissionError):
            pass
    for p in started:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
    time.sleep(0.5)  # the group's other members end after its leader
    for p in started:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    return got


def suite_scripts(name):
    """Files of the tree that suite NAME's command line names."""
    for line in open("tests/suites.txt"):
        f = line.split()
        if f and f[0] == name:
            return [w for w in f[1:] if os.path.isfile(w)]
    return None


def check_suite(where, doc, name):
    scripts = suite_scripts(name)
    if scripts is None:
        check(f"{where}: run by suite {name}", False, f"tests/suites.txt has no suite {name}")
        return
    seen, names = set(), []
    pending = list(scripts)
    while pending:  # the suite's scripts and the project files they name (up to 13 files)
        f = pending.pop()
        if f in seen or len(seen) > 12:
            continue
        seen.add(f)
        text = open(f, encoding="utf-8", errors="replace").read()
        names.append(text)
        for m in re.findall(r"(tests/[\w/.-]+\.(?:py|sh))", text):
            if os.path.isfile(m):
                pending.append(m)
    glob_all = doc.startswith("docs/") and any('glob.glob("docs/*.md")' in t for t in names)
    check(f"{where}: run by suite {name} (its scripts read {doc})", any(doc in t for t in names) or glob_all,
          f"no script of suite {name} names {doc}: {', '.join(sorted(seen))}")


def check_long(where, cmds):
    for n, t in cmds:
        code = t.partition(" #")[0].strip()
        code = re.sub(r"^(\w+=\S+\s+)+", "", code)
        w = shlex.split(code)
        if w[0] == "make":
            targets = [x for x in w[1:] if not x.startswith("-") and "=" not in x]
            p = subprocess.run(["make", "-n"] + targets, capture_output=True, text=True, timeout=120)
            check(f"{where}:{n}: `{code}` names make targets", p.returncode == 0, p.stderr)
        else:
            f = w[1] if w[0] in ("bash", "python3") else w[0]
            check(f"{where}:{n}: `{code}` is a script of the tree",
                  os.path.isfile(f) and (w[0] in ("bash", "python3") or os.access(f, os.X_OK)),
                  f"{f}: not an executable file")


def check_spans(doc):
    text = re.sub(r"```.*?```", "", open(doc, encoding="utf-8").read(), flags=re.S)
    tracked = set(subprocess.run(["git", "ls-files"], capture_output=True, text=True).stdout.split())
    dirs = {os.path.dirname(f) for f in tracked}
    while True:
        more = {os.path.dirname(d) for d in dirs} - dirs
        if not more:
            break
        dirs |= more
    bad, targets, named = [], set(), 0
    for m in re.finditer(r"`([^`\n]+)`", text):
        s = m.group(1).strip()
        mk = re.match(r"^(?:\w+=\S+\s+)*make ([a-z][\w-]*)$", s)
        if mk:
            targets.add(mk.group(1))
            continue
        first = s.split()[0] if s.split() else ""
        if not re.match(r"^(build|tests|firmware|host|sim|docs)/", first) or PLACEHOLDER.search(first):
            continue
        if first.endswith(":"):
            continue
        path = first.rstrip("/.,")
        named += 1
        exists = path in tracked or path in dirs or os.path.exists(path)
        if not exists and not CAPITALS.search(path) and not (path.rstrip("/") + "/").startswith(RUN_MADE):
            bad.append(path)
    check(f"{doc}: the {named} paths it names exist", not bad, "missing: " + ", ".join(sorted(set(bad))))
    if targets:
        p = subprocess.run(["make", "-n"] + sorted(targets), capture_output=True, text=True, timeout=300)
        check(f"{doc}: make targets it names ({' '.join(sorted(targets))})", p.returncode == 0, p.stderr)


def run_guest(vcan):
    """The vcan blocks, all in one guest of the vcan runner."""
    p = subprocess.run(["tests/vcan/run.sh", "--timeout", "600", "--", "python3", "tests/tools/doc_commands.py",
                        "/tmp/doc_commands", "--guest"], capture_output=True, text=True, timeout=900)
    print(p.stdout, end="")
    check(f"the {vcan} vcan blocks in one vcan guest", p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:])


def main():
    os.makedirs(TMP, exist_ok=True)
    if GUEST:  # one vcan guest runs every `run: vcan` block
        for doc in DOCS:
            for n, lang, marker, lines in blocks(doc):
                if marker == "run: vcan":
                    for name, good, detail in run_lines(doc, commands(lines)):
                        check(name, good, detail)
        print(f"doc_commands (vcan guest): {results['pass']} passed, {results['fail']} failed")
        sys.exit(1 if results["fail"] else 0)
    if VCAN:
        vcan = sum(1 for doc in DOCS for _, _, marker, _ in blocks(doc) if marker == "run: vcan")
        check(f"the docs have vcan blocks (<!-- run: vcan -->) for suite {VCAN_SUITE} to run", vcan > 0)
        if vcan:
            run_guest(vcan)
        print(f"doc_commands (vcan): {results['pass']} passed, {results['fail']} failed")
        sys.exit(1 if results["fail"] else 0)
    vcan = 0
    for doc in DOCS:
        for n, lang, marker, lines in blocks(doc):
            where = f"{doc}:{n}"  # the fence's line; a command is named by its own line
            if not lang:
                check(f"{where}: fence has a language (```sh for commands, ```text for output)", False)
                continue
            if lang not in ("sh", "bash"):
                continue
            cmds = commands(lines)
            if marker is None:
                check(f"{where}: a ```sh block says who runs it (<!-- run: here|vcan|long|suite NAME -->)",
                      False)
            elif marker.startswith("tour:"):
                check(f"{where}: README's tour block, run by suite readme_tour",
                      doc == "README.md" and "readme_tour" in open("tests/suites.txt").read())
            elif marker == "run: here":
                for name, good, detail in run_lines(doc, cmds):
                    check(name, good, detail)
            elif marker == "run: vcan":
                vcan += 1
            elif marker == "run: long":
                check_long(where, cmds)
            else:
                check_suite(where, doc, marker.split()[2])
        check_spans(doc)
    if vcan:
        check(f"the {vcan} vcan blocks: run by suite {VCAN_SUITE} (tests/suites.txt)",
              suite_scripts(VCAN_SUITE) is not None, f"tests/suites.txt has no suite {VCAN_SUITE}")
    print(f"doc_commands: {results['pass']} passed, {results['fail']} failed")
    sys.exit(1 if results["fail"] else 0)


if __name__ == "__main__":
    main()
