"""jaco2_can.proto reads the protocol from the C headers: every figure it
gives is compared here with what the C compiler makes of the same headers."""
from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Dict

import pytest

from conftest import ROOT
from jaco2_can import proto


def python_figures() -> Dict[str, int]:
    """Every figure the client uses, keyed by the C expression that gives it."""
    fig: Dict[str, int] = {}
    for header, prefix in ((proto.PROTO_H, ""), (proto.CANBUS_H, "")):
        for enum_values in header.enums.values():
            fig.update(enum_values)
        for name, value in header.defines.items():
            fig[prefix + name] = value
        for struct_name, offsets in header.offsets.items():
            fig[f"sizeof(struct {struct_name})"] = header.struct(struct_name)[0].size
            for field, off in offsets.items():
                fig[f"offsetof(struct {struct_name}, {field})"] = off
    for name in ("CAN_EFF_FLAG", "CAN_RTR_FLAG", "CAN_ERR_FLAG", "CAN_SFF_MASK", "CAN_EFF_MASK",
                 "CAN_INV_FILTER", "CAN_MAX_DLEN", "CANFD_MAX_DLEN", "CANFD_BRS", "CANFD_ESI",
                 "CAN_MTU", "CANFD_MTU"):
        fig[name] = getattr(proto, name)
    head = proto.FRAME_HEAD.size
    fig.update({
        "offsetof(struct can_frame, len)": 4, "offsetof(struct can_frame, data)": head,
        "offsetof(struct canfd_frame, len)": 4, "offsetof(struct canfd_frame, flags)": 5,
        "offsetof(struct canfd_frame, data)": head,
        "sizeof(struct can_filter)": proto.CAN_FILTER.size,
        "offsetof(struct can_filter, can_mask)": proto.CAN_FILTER.size // 2,
    })
    return fig


@pytest.fixture(scope="module")
def c_figures(tmp_path_factory) -> Dict[str, int]:
    """The same expressions, evaluated by the C compiler."""
    exprs = list(python_figures())
    d: Path = tmp_path_factory.mktemp("probe")
    src = d / "probe.c"
    src.write_text("#include <stddef.h>\n#include <stdio.h>\n#include \"canbus.h\"\n"
                   "#include \"simbus_proto.h\"\nint main(void)\n{\n" +
                   "".join(f'    printf("%s %llu\\n", "{e}", (unsigned long long)({e}));\n'
                           for e in exprs) + "    return 0;\n}\n")
    exe = d / "probe"
    subprocess.run(["cc", "-std=gnu11", "-Wall", "-Werror", f"-I{ROOT / 'firmware/can'}",
                    str(src), "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return {line.rsplit(" ", 1)[0]: int(line.rsplit(" ", 1)[1]) for line in out.splitlines()}


def test_every_figure_matches_the_compiler(c_figures: Dict[str, int]) -> None:
    py = python_figures()
    assert len(py) > 50
    assert {k: v for k, v in py.items() if c_figures[k] != v} == {}


def test_the_figures_the_client_needs_are_read() -> None:
    assert proto.HDR.size == 24          # simbus_proto.h's static assert
    assert proto.MSG_MAX == proto.HDR.size + proto.TEXT_MAX
    assert {t.name for t in proto.MsgType} >= {"HELLO", "WELCOME", "FRAME", "ERROR", "FILTER"}
    assert proto.Lockstep.NONE == 0 and proto.Hdr._fields[5] == "from_"


def test_a_header_it_cannot_read_is_named(tmp_path: Path) -> None:
    h = tmp_path / "x.h"
    h.write_text("#define N 4\n\nstruct s {\n    uint32_t a;\n    float b;\n};\n")
    header = proto.CHeader(h)
    assert header.define("N") == 4
    with pytest.raises(proto.HeaderError) as e:
        header.struct("s")
    assert f"{h}:3" in str(e.value) and "float b" in str(e.value)
    with pytest.raises(proto.HeaderError) as e:
        header.define("M")
    assert "no integer #define M" in str(e.value)
