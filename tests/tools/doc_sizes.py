#!/usr/bin/env python3
"""The Cortex-M4F sizes that README.md and docs/*.md give: measured on the
build (build/arm/, `make firmware-arm-build`), never written by hand.

A figure in a document is a marked span on one line,

    <!-- size NAME FORMAT -->TEXT<!-- /size -->

where NAME is a figure of FIGURES below and FORMAT one of FORMATS: `n` (9 769),
`bytes` (9 769 bytes), `B` (9 769 B), `KB` (9.8 KB: thousands of bytes, one
decimal), `KiB` (16 KiB; one decimal unless whole), `static-ram` (no static RAM / 24 bytes of static RAM). TEXT is what
the build measures, in that format.

  tests/tools/doc_sizes.py --check    suite doc_sizes: every span equals the
                                      build's figure (a figure that differs is
                                      named with its document, line and the
                                      command that rewrites it); every figure is
                                      in some document; prints "N passed, N failed"
  tests/tools/doc_sizes.py --update   rewrites the spans (`make doc-sizes`)
  tests/tools/doc_sizes.py --list     the figures (`make firmware-arm` prints them)

The compiler is Debian 12's arm-none-eabi-gcc, so the figures are the same on
every machine with it: compared exactly.
"""
import glob
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
os.chdir(ROOT)
ARM = "build/arm"
DOCS = ["README.md"] + sorted(glob.glob("docs/*.md"))
REGEN = "make doc-sizes"
SPAN = re.compile(r"<!-- size (\S+) (\S+) -->(.*?)<!-- /size -->")
OPEN = re.compile(r"<!-- size\b")


def objects(sources, folder):
    """The Cortex-M4F objects of these sources (build/arm/obj/NAME.o ...)."""
    return [f"{folder}/{os.path.splitext(os.path.basename(s))[0]}.o" for s in sources]


def size(paths):
    """(flash, static RAM) of objects or images: text + data, data + bss."""
    missing = [p for p in paths if not os.path.isfile(p)]
    if missing:
        raise SystemExit(f"doc_sizes: {', '.join(missing)} missing: run make firmware-arm-build")
    out = subprocess.run(["arm-none-eabi-size"] + paths, capture_output=True, text=True, check=True).stdout
    text = data = bss = 0
    for line in out.splitlines()[1:]:
        t, d, b = (int(x) for x in line.split()[:3])
        text, data, bss = text + t, data + d, bss + b
    return text + data, data + bss


def sizeof(symbol):
    """Size of an object of the probe (tests/tools/arm_sizeof.c): a type's sizeof."""
    probe = f"{ARM}/probe/arm_sizeof.o"
    size([probe])
    out = subprocess.run(["arm-none-eabi-nm", "-S", probe], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) == 4 and f[3] == symbol:
            return int(f[1], 16)
    raise SystemExit(f"doc_sizes: no {symbol} in {probe}")


def section(elf, name):
    """Size of one section of an image (arm-none-eabi-size -A)."""
    size([elf])
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) == 3 and f[0] == name:
            return int(f[1])
    raise SystemExit(f"doc_sizes: no section {name} in {elf}")


def stack_frames(objs):
    """{function: bytes} from the -fstack-usage files beside the objects."""
    frames = {}
    for o in objs:
        su = o[:-2] + ".su"
        if not os.path.isfile(su):
            raise SystemExit(f"doc_sizes: {su} missing: run make firmware-arm-build")
        for line in open(su):
            where, n, kind = line.rstrip("\n").split("\t")
            if kind != "static":
                raise SystemExit(f"doc_sizes: {where} has a {kind} stack frame ({su})")
            frames[where.rsplit(":", 1)[1]] = int(n)
    return frames


def measure():
    """{NAME: (bytes, what it is)}: every figure the documents may name."""
    core = objects(glob.glob("firmware/core/*.c"), f"{ARM}/obj")
    frames = stack_frames(core)
    tick = frames.pop("fw_actuator_tick")
    node_elf, stm32_elf = f"{ARM}/fw-mps2-an386-node.elf", f"{ARM}/fw-stm32g474-node.elf"
    node_loop = objects(["node_loop.c", "canq.c"], f"{ARM}/obj")
    return {
        "core.flash": (size(core)[0], "flash of the core's objects (firmware/core, -Os)"),
        "core.ram": (size(core)[1], "static RAM of the core's objects"),
        "node_loop.o": (size(node_loop[:1])[0], f"flash of {node_loop[0]}"),
        "canq.o": (size(node_loop[1:])[0], f"flash of {node_loop[1]}"),
        "node_loop.ram": (size(node_loop)[1], "static RAM of node_loop.o and canq.o"),
        "fw_actuator_t": (sizeof("doc_sizeof_fw_actuator_t"), "sizeof(fw_actuator_t) on the Cortex-M4F"),
        "fw_actuator_cfg_t": (sizeof("doc_sizeof_fw_actuator_cfg_t"), "sizeof(fw_actuator_cfg_t) on the Cortex-M4F"),
        "fw_actuator_tick.stack": (tick, "stack frame of fw_actuator_tick (-fstack-usage)"),
        "core.stack.others": (max(frames.values()), "largest stack frame of the core's other functions"),
        "node_image.flash": (size([node_elf])[0], f"flash of {node_elf}"),
        "node_image.ram": (size([node_elf])[1], f"RAM of {node_elf} (with its stack)"),
        "node_image.stack": (section(node_elf, ".stack"), f"the stack of {node_elf} (its linker script)"),
        "hal_check.o": (size([f"{ARM}/board/hal_check.o"])[0], f"flash of {ARM}/board/hal_check.o"),
        "stm32_image.flash": (size([stm32_elf])[0], f"flash of {stm32_elf}"),
        "stm32_image.ram": (size([stm32_elf])[1], f"RAM of {stm32_elf} (with its stack)"),
        "stm32_image.stack": (section(stm32_elf, ".stack"), f"the stack of {stm32_elf} (its linker script)"),
    }


def grouped(n):
    return f"{n:,}".replace(",", " ")


FORMATS = {
    "n": grouped,
    "bytes": lambda n: f"{grouped(n)} bytes",
    "B": lambda n: f"{grouped(n)} B",
    "KB": lambda n: f"{n / 1000:.1f} KB",
    "KiB": lambda n: f"{n // 1024} KiB" if n % 1024 == 0 else f"{n / 1024:.1f} KiB",
    "static-ram": lambda n: "no static RAM" if n == 0 else f"{grouped(n)} bytes of static RAM",
}


def spans(doc, text):
    """[(line, name, format, text, match in text)] of a document; a marker
    without its end on the same line raises ValueError."""
    for n, line in enumerate(text.splitlines(), 1):
        if len(OPEN.findall(line)) != len(SPAN.findall(line)):
            raise ValueError(f"{doc}:{n}: a '<!-- size' marker without its '<!-- /size -->' on the same line")
    return [(text.count("\n", 0, m.start()) + 1, m.group(1), m.group(2), m.group(3), m)
            for m in SPAN.finditer(text)]


def compare(doc, text, figures):
    """[problem] of one document's spans against the figures."""
    problems = []
    try:
        found = spans(doc, text)
    except ValueError as e:
        return [str(e)]
    for n, name, fmt, shown, _ in found:
        if name not in figures:
            problems.append(f"{doc}:{n}: no figure named {name} (tests/tools/doc_sizes.py: {', '.join(figures)})")
        elif fmt not in FORMATS:
            problems.append(f"{doc}:{n}: {name}: no format {fmt} ({', '.join(FORMATS)})")
        else:
            want = FORMATS[fmt](figures[name][0])
            if shown != want:
                problems.append(f"{doc}:{n}: {name} reads '{shown}', the build measures '{want}' "
                                f"({figures[name][1]}); run: {REGEN}")
    return problems


def update(text, figures):
    """The document with every known span rewritten."""
    def one(m):
        name, fmt = m.group(1), m.group(2)
        if name not in figures or fmt not in FORMATS:
            return m.group(0)
        return f"<!-- size {name} {fmt} -->{FORMATS[fmt](figures[name][0])}<!-- /size -->"
    return SPAN.sub(one, text)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "--check"
    figures = measure()
    if mode == "--list":
        for name, (value, what) in figures.items():
            print(f"  {name:24} {grouped(value):>8}  {what}")
        return 0
    texts = {doc: open(doc, encoding="utf-8").read() for doc in DOCS}
    if mode == "--update":
        for doc, text in texts.items():
            new = update(text, figures)
            if new != text:
                with open(doc, "w", encoding="utf-8") as f:
                    f.write(new)
                print(f"doc_sizes: {doc} rewritten")
        problems = [p for doc, text in texts.items() for p in compare(doc, update(text, figures), figures)]
        for p in problems:
            print("doc_sizes: " + p, file=sys.stderr)
        return 1 if problems else 0
    if mode != "--check":
        print("usage: tests/tools/doc_sizes.py [--check | --update | --list]", file=sys.stderr)
        return 1
    results = {"pass": 0, "fail": 0}

    def check(name, good, detail=()):
        results["pass" if good else "fail"] += 1
        print(("ok   " if good else "FAIL ") + name)
        for d in (() if good else detail):
            print("     | " + d)

    used = set()
    for doc, text in texts.items():
        problems = compare(doc, text, figures)
        found = [] if problems and "without its" in problems[0] else spans(doc, text)
        used |= {name for _, name, _, _, _ in found}
        if found or problems:
            check(f"{doc}: its {len(found)} Cortex-M4F figures are the build's", not problems, problems)
    unused = sorted(set(figures) - used)
    check(f"every figure of the build ({len(figures)}) is in a document", not unused,
          [f"{name}, measured but in no document" for name in unused])
    # The check can fail: a changed figure, an unknown name and a marker left open are named.
    doc, text = next((d, t) for d, t in texts.items() if spans(d, t))
    n, name, fmt, shown, m = spans(doc, text)[0]
    wrong = text[:m.start(3)] + shown + "0" + text[m.end(3):]
    got = compare(doc, wrong, figures)
    check(f"a changed figure ({doc}:{n}, {name}) is named with the command that rewrites it",
          len(got) == 1 and f"{doc}:{n}: {name} reads '{shown}0'" in got[0] and REGEN in got[0], got)
    got = compare(doc, text[:m.start(1)] + "no.such" + text[m.end(1):], figures)
    check("an unknown figure's name is refused and named", len(got) == 1 and "no figure named no.such" in got[0], got)
    got = compare(doc, text[:m.end(3)] + text[m.end(0):], figures)
    check("a marker left open is refused", len(got) == 1 and "without its" in got[0], got)
    print(f"doc_sizes: {results['pass']} passed, {results['fail']} failed")
    return 1 if results["fail"] else 0


if __name__ == "__main__":
    sys.exit(main())
