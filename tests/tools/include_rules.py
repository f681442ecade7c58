#!/usr/bin/env python3
"""Which part of the project may include or link which: the table RULES below,
checked on the sources and on the Makefile fragments.

    python3 tests/tools/include_rules.py [ROOT]

For each rule, every C/C++ file under the rule's folders is read:
  - a quoted #include is resolved to the project's headers: first beside the
    including file, else every header whose path ends with the name; it breaks
    the rule when all the headers it can be lie in a forbidden folder (a name
    found nowhere, a generated header, is not judged);
  - an angle #include breaks a rule that allows only the listed system headers
    when it is not one of them (OS headers: <unistd.h>, <sys/...>, <linux/...>).
Every Makefile fragment (*.mk) under the rule's folders is read too: outside
comments, naming a forbidden folder ("sim/..."), a library that a fragment of
a forbidden folder builds (libsimbus.a), or a variable that only such a
fragment defines ($(SIMBUS_LIB)) breaks the rule.

Each violation is printed as FILE:LINE: what, and why. Before the project, the
check runs on a small tree with one planted violation per kind and must find
each of them (so that a check that finds nothing has shown it can find
something). Closing line: "N passed, N failed" (one per rule, and the
self-test); exit status 0 only when nothing failed.
"""
import os
import re
import sys
import tempfile

# The C11 standard library: the only system headers of a part that may not
# use the operating system.
ISO_C = {
    "assert.h", "complex.h", "ctype.h", "errno.h", "fenv.h", "float.h", "inttypes.h",
    "iso646.h", "limits.h", "locale.h", "math.h", "setjmp.h", "signal.h", "stdalign.h",
    "stdarg.h", "stdatomic.h", "stdbool.h", "stddef.h", "stdint.h", "stdio.h", "stdlib.h",
    "stdnoreturn.h", "string.h", "tgmath.h", "threads.h", "time.h", "uchar.h", "wchar.h",
    "wctype.h",
}

# (folders the rule is about, folders they may not include or link,
#  system headers they may include: None = any)
# The layers (docs/architecture.md): each uses only those below it.
#   firmware/core, firmware/include   the control core and its HAL: nothing else
#   firmware/canopen                  the CANopen stack: the core
#   firmware/node                     the node loop: the stack and the core
#   firmware/can                      the CAN library (Linux): the firmware's frame type only
#   firmware/boards, sim              boards and the simulator: any firmware part, sim/
#   host                              the host: the CAN library and generated headers
BOARDS = "firmware/boards/"
RULES = [
    (["firmware/core/", "firmware/include/"],
     ["host/", "sim/", "firmware/canopen/", "firmware/node/", "firmware/can/", BOARDS], ISO_C),
    (["firmware/canopen/"], ["host/", "sim/", "firmware/node/", "firmware/can/", BOARDS], ISO_C),
    (["firmware/node/"], ["host/", "sim/", "firmware/can/", BOARDS], ISO_C),
    (["firmware/can/"], ["host/", "sim/", "firmware/core/", "firmware/canopen/", "firmware/node/",
                         BOARDS], None),
    (["firmware/boards/", "sim/"], ["host/"], None),
    (["host/"], ["sim/", "firmware/core/", "firmware/canopen/", "firmware/node/", BOARDS], None),
]

SOURCE_EXT = (".c", ".h", ".cpp", ".hpp", ".cc", ".hh")
HEADER_EXT = (".h", ".hpp", ".hh")
SKIP_DIRS = {".git", "build", "node_modules", "__pycache__"}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
VAR_DEF = re.compile(r'^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?::=|::=|\?=|=)')
LIB_NAME = re.compile(r'\blib[A-Za-z0-9_+-]+\.(?:a|so)\b')


def walk(root):
    """Every file of the tree, as a path relative to root with '/'."""
    out = []
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in SKIP_DIRS)
        for f in sorted(files):
            out.append(os.path.relpath(os.path.join(d, f), root).replace(os.sep, "/"))
    return out


def under(path, folders):
    return any(path.startswith(f) for f in folders)


def read_lines(root, rel):
    with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as fh:
        return fh.read().splitlines()


def resolve(name, including, headers):
    """The headers a quoted #include can be: beside the file, else by suffix."""
    beside = os.path.normpath(os.path.join(os.path.dirname(including), name)).replace(os.sep, "/")
    if beside in headers:
        return [beside]
    return [h for h in headers if h == name or h.endswith("/" + name)]


def fragment_names(root, files, folders):
    """The libraries that the fragments under `folders` build (a rule's
    target, by name or through a variable holding it), and the variables only
    they define (not the ones every fragment adds to, ALL_TARGETS ...)."""
    libs_of, targets, own, elsewhere = {}, [], set(), set()
    for f in files:
        if not (f.endswith(".mk") or os.path.basename(f) == "Makefile"):
            continue
        mine = under(f, folders)
        for line in read_lines(root, f):
            code = line.split("#", 1)[0]
            m = VAR_DEF.match(code)
            if m:
                (own if mine else elsewhere).add(m.group(1))
                if mine:
                    libs_of.setdefault(m.group(1), set()).update(LIB_NAME.findall(code))
            elif mine and not line.startswith("\t") and ":" in code:
                targets.append(code.split(":", 1)[0])
    libs = set()
    for t in targets:
        libs.update(LIB_NAME.findall(t))
        for v in re.findall(r'\$\(([A-Za-z0-9_]+)\)', t):
            libs.update(libs_of.get(v, ()))
    return libs, own - elsewhere


TEST_TARGET = re.compile(r'^\s*([^\t#=:][^=:]*?)\s*:(?!=)')


def test_rule_lines(lines):
    """The line numbers (from 1) of the rules that build a test program, a
    target under $(TBIN) (tests/ may use every part): the rule's line, its
    continuations and its recipe."""
    tbin_vars = {"TBIN"}
    for line in lines:
        m = VAR_DEF.match(line)
        if m and line.split("=", 1)[1].strip().startswith("$(TBIN)"):
            tbin_vars.add(m.group(1))
    out = set()
    in_rule = cont = False
    for n, line in enumerate(lines, 1):
        if cont or (in_rule and line.startswith("\t")):
            if in_rule:
                out.add(n)
        else:
            m = TEST_TARGET.match(line)
            in_rule = bool(m) and any("$(%s)" % v in m.group(1) for v in tbin_vars)
            if in_rule:
                out.add(n)
        cont = line.rstrip().endswith("\\")
    return out


def check(root):
    """Returns [(rule text, [violations])] for the tree at root."""
    files = walk(root)
    headers = {f for f in files if f.endswith(HEADER_EXT)}
    results = []
    for folders, forbidden, system in RULES:
        what = "%s may not include or link %s%s" % (
            " ".join(folders), " ".join(forbidden),
            "" if system is None else ", nor OS headers (only the C standard library's)")
        bad = []
        for f in files:
            if not under(f, folders):
                continue
            if f.endswith(SOURCE_EXT):
                for n, line in enumerate(read_lines(root, f), 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    kind, name = m.groups()
                    if kind == "<":
                        if system is not None and name not in system:
                            bad.append("%s:%d: includes <%s>, an OS header" % (f, n, name))
                        continue
                    cands = resolve(name, f, headers)
                    if cands and all(under(c, forbidden) for c in cands):
                        bad.append('%s:%d: includes "%s" = %s' % (f, n, name, " or ".join(cands)))
            elif f.endswith(".mk"):
                lines = read_lines(root, f)
                tests = test_rule_lines(lines)
                for fb in forbidden:
                    libs, variables = fragment_names(root, files, [fb])
                    for n, line in enumerate(lines, 1):
                        if n in tests:
                            continue
                        code = line.split("#", 1)[0]
                        hits = []
                        if re.search(r'(^|[\s=:(/-]I?)' + re.escape(fb), code):
                            hits.append("the folder " + fb)
                        hits += ["%s (built under %s)" % (lib, fb)
                                 for lib in sorted(libs) if re.search(r'\b' + re.escape(lib), code)]
                        hits += ["$(%s) (defined under %s)" % (v, fb)
                                 for v in sorted(variables) if "$(" + v + ")" in code]
                        for h in hits:
                            bad.append("%s:%d: names %s" % (f, n, h))
        results.append((what, bad))
    return results


PLANTED = {
    "host/a.cpp": '#include <vector>\n#include "x.h"\n',
    "host/rules.mk": "# a comment naming sim/ is fine\nA_LIBS := $(BUILD)/lib/libfake.a\nB := $(FAKE_LIB)\n",
    "sim/b/x.h": "/* only here */\n",
    "sim/b/rules.mk": "FAKE_LIB := $(BUILD)/lib/libfake.a\nX := $(BUILD)/lib/libused.a\n$(FAKE_LIB): x.o\n",
    "host/more.mk": "Y := $(BUILD)/lib/libused.a\n",
    "firmware/core/c.c": "#include <stdint.h>\n#include <unistd.h>\n",
    "firmware/can/d.c": '#include "k.hpp"\n#include "own.h"\n',
    "firmware/can/own.h": "\n",
    "host/k.hpp": "\n",
    "sim/c/rules.mk": "T := $(TBIN)/t\n$(T): t.c host/x.h \\\n  $(B_LIB)\n\t$(CC) -Ihost/kin $< -o $@\nY := host/no\n",
}
EXPECTED = [
    "host/a.cpp:2:", "host/rules.mk:2: names libfake.a", "host/rules.mk:3: names $(FAKE_LIB)",
    "firmware/core/c.c:2: includes <unistd.h>", "firmware/can/d.c:1:",
    "sim/c/rules.mk:5: names the folder host/",
]


def self_test():
    """The check on a planted tree: each planted violation found, nothing else."""
    with tempfile.TemporaryDirectory() as tmp:
        for rel, text in PLANTED.items():
            os.makedirs(os.path.dirname(os.path.join(tmp, rel)), exist_ok=True)
            with open(os.path.join(tmp, rel), "w", encoding="utf-8") as fh:
                fh.write(text)
        found = [v for _, bad in check(tmp) for v in bad]
    missing = [e for e in EXPECTED if not any(v.startswith(e) for v in found)]
    extra = [v for v in found if not any(v.startswith(e) for e in EXPECTED)]
    return missing, extra


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
    passed = failed = 0
    missing, extra = self_test()
    if missing or extra:
        failed += 1
        print("FAIL  self-test on a planted tree")
        for e in missing:
            print("      not found: " + e)
        for v in extra:
            print("      found, not planted: " + v)
    else:
        passed += 1
        print("ok    self-test: the %d planted violations found" % len(EXPECTED))
    for what, bad in check(root):
        if bad:
            failed += 1
            print("FAIL  " + what)
            for v in bad:
                print("      " + v)
        else:
            passed += 1
            print("ok    " + what)
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
