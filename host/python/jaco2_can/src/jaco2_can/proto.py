"""The simulated bus's wire protocol, read from the C headers that define it.

``firmware/can/simbus_proto.h`` is the one definition of the protocol (message
types, flags, the header, hello and welcome layouts); ``firmware/can/canbus.h``
adds the client's limits and lockstep modes; ``<linux/can.h>`` the frame flags
and lengths both ends compile against. This module reads those headers when it
is imported, so the Python client can never disagree with the C one: nothing
is generated, nothing can go stale. The reader understands the small subset of
C these headers use (integer ``#define``s and expressions of them, ``enum``s
with values, ``struct``s of fixed-width integers and ``char`` arrays) and
fails with the header's name and line on anything else.

Layouts are native (both ends are on the same machine, as the header says);
the suite ``python_can`` compares every figure here with what the C compiler
makes of the same headers.
"""
from __future__ import annotations

import ast
import enum
import keyword
import os
import re
import struct
from collections import namedtuple
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

__all__ = ["CHeader", "HeaderError", "find_tree_header", "find_system_header"]


class HeaderError(RuntimeError):
    """A header could not be found or read; the message says which and why."""


# C type -> struct format code (native size and alignment, "@").
_CTYPES = {
    "uint8_t": "B", "int8_t": "b", "uint16_t": "H", "int16_t": "h",
    "uint32_t": "I", "int32_t": "i", "uint64_t": "Q", "int64_t": "q",
    "char": "s",
}
_COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
_DEFINE = re.compile(r"^[ \t]*#[ \t]*define[ \t]+([A-Za-z_]\w*)[ \t]+(.+?)[ \t]*$", re.M)
_ENUM = re.compile(r"\benum\s+(\w+)\s*\{([^}]*)\}\s*;")
_STRUCT = re.compile(r"\bstruct\s+(\w+)\s*\{([^}]*)\}\s*;")
_FIELD = re.compile(r"^(\w+)\s+(\w+)\s*(?:\[\s*(\w+)\s*\])?$")
_INT = re.compile(r"\b(0[xX][0-9a-fA-F]+|\d+)[uUlL]*\b")
_SIZEOF = re.compile(r"\bsizeof\s*\(\s*struct\s+(\w+)\s*\)")


class CHeader:
    """The integer constants, enums and structs of one C header.

    ``defines`` and ``enum(NAME)`` give values; ``struct(NAME)`` a
    :class:`struct.Struct` with the C layout and a namedtuple of its fields.
    Constants of other headers the expressions name come from ``known``.
    """

    def __init__(self, path: Path, known: Optional[Dict[str, int]] = None) -> None:
        self.path = Path(path)
        try:
            raw = self.path.read_text(encoding="utf-8")
        except OSError as e:
            raise HeaderError(f"{self.path}: cannot read it ({e.strerror})") from e
        # comments become blanks of the same line count, so lines stay right
        self._text = _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") + " ", raw)
        self._known: Dict[str, int] = dict(known or {})
        self._structs: Dict[str, Tuple[struct.Struct, type]] = {}
        #: struct name -> {C field name: byte offset}, for the structs read
        self.offsets: Dict[str, Dict[str, int]] = {}
        self.enums: Dict[str, Dict[str, int]] = {}
        for m in _ENUM.finditer(self._text):
            self.enums[m.group(1)] = self._enum_values(m)
        for values in self.enums.values():
            self._known.update(values)
        self.defines: Dict[str, int] = {}
        for m in _DEFINE.finditer(self._text):
            value = self._eval(m.group(2))
            if value is not None:
                self.defines[m.group(1)] = value
                self._known[m.group(1)] = value

    def _where(self, pos: int) -> str:
        return f"{self.path}:{self._text.count(chr(10), 0, pos) + 1}"

    def _enum_values(self, m: "re.Match[str]") -> Dict[str, int]:
        values: Dict[str, int] = {}
        nxt = 0
        for item in (s.strip() for s in m.group(2).split(",")):
            if not item:
                continue
            name, _, expr = (p.strip() for p in item.partition("="))
            if expr:
                v = self._eval(expr)
                if v is None:
                    raise HeaderError(f"{self._where(m.start())}: enum {m.group(1)}: "
                                      f"cannot evaluate '{expr}'")
                nxt = v
            values[name] = nxt
            nxt += 1
        return values

    def _eval(self, expr: str) -> Optional[int]:
        """An integer expression of literals, known names and sizeof(struct
        X) with + - * / ( ) | << >>; None when it is anything else."""
        def size(m: "re.Match[str]") -> str:
            try:
                return str(self.struct(m.group(1))[0].size)
            except HeaderError:
                return "?"  # a struct this reader does not take: not a value

        text = _SIZEOF.sub(size, expr)
        text = _INT.sub(lambda m: str(int(m.group(1), 0)), text)
        try:
            tree = ast.parse(text, mode="eval")
        except SyntaxError:
            return None
        ops: Dict[type, Callable[[int, int], int]] = {
            ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
            ast.Mult: lambda a, b: a * b, ast.FloorDiv: lambda a, b: a // b,
            ast.Div: lambda a, b: a // b, ast.BitOr: lambda a, b: a | b,
            ast.LShift: lambda a, b: a << b, ast.RShift: lambda a, b: a >> b,
        }

        def ev(node: ast.AST) -> int:
            if isinstance(node, ast.Expression):
                return ev(node.body)
            if isinstance(node, ast.Constant) and isinstance(node.value, int):
                return node.value
            if isinstance(node, ast.Name) and node.id in self._known:
                return self._known[node.id]
            if isinstance(node, ast.BinOp) and type(node.op) in ops:
                return ops[type(node.op)](ev(node.left), ev(node.right))
            raise ValueError(ast.dump(node))

        try:
            return ev(tree)
        except (ValueError, ZeroDivisionError):
            return None

    def struct(self, name: str) -> Tuple[struct.Struct, type]:
        """(layout, namedtuple of the fields) of ``struct NAME``; an array
        of char is one ``bytes`` field, other arrays are refused."""
        if name in self._structs:
            return self._structs[name]
        m = next((m for m in _STRUCT.finditer(self._text) if m.group(1) == name), None)
        if m is None:
            raise HeaderError(f"{self.path}: no struct {name}")
        fmt, fields, align = "@", [], "x"
        offsets: Dict[str, int] = {}
        for decl in (d.strip() for d in m.group(2).split(";")):
            if not decl:
                continue
            f = _FIELD.match(" ".join(decl.split()))
            code = _CTYPES.get(f.group(1)) if f else None
            if f is None or code is None or (f.group(3) and code != "s") or \
                    (code == "s" and not f.group(3)):
                raise HeaderError(f"{self._where(m.start())}: struct {name}: cannot read "
                                  f"the field '{decl}' (fixed-width integers and char "
                                  f"arrays only)")
            offsets[f.group(2)] = struct.calcsize(fmt + "0" + code)
            if code == "s":
                n = self._eval(f.group(3))
                if n is None:
                    raise HeaderError(f"{self._where(m.start())}: struct {name}: array "
                                      f"size '{f.group(3)}' unknown")
                fmt += f"{n}s"
            else:
                fmt += code
                if struct.calcsize("@" + code) > struct.calcsize("@" + align):
                    align = code
            # a C name that is a Python keyword (from) gets a trailing _
            fields.append(f.group(2) + "_" * keyword.iskeyword(f.group(2)))
        # C pads the end of a struct to its alignment; "0<code>" does that
        layout = struct.Struct(fmt + "0" + align)
        self._structs[name] = (layout, namedtuple(name, fields))
        self.offsets[name] = offsets
        return self._structs[name]

    def enum(self, name: str) -> Dict[str, int]:
        """The members of ``enum NAME`` with their values."""
        if name not in self.enums:
            raise HeaderError(f"{self.path}: no enum {name}")
        return self.enums[name]

    def define(self, name: str) -> int:
        """The value of the integer macro NAME."""
        if name not in self.defines:
            raise HeaderError(f"{self.path}: no integer #define {name}")
        return self.defines[name]


def find_tree_header(rel: str, start: Path) -> Path:
    """The project's header REL (e.g. firmware/can/simbus_proto.h), found in
    the first folder above START that has it."""
    for d in [start, *start.parents]:
        if (d / rel).is_file():
            return d / rel
    raise HeaderError(
        f"{rel} not found above {start}: jaco2_can reads the protocol from the project's "
        f"tree, so it must be installed from it in editable mode "
        f"(pip install -e host/python/jaco2_can, which tests/requirements.txt does)")


def find_system_header(rel: str) -> Path:
    """A system header (linux/can.h) where the C compiler finds it."""
    dirs = [d for d in os.environ.get("C_INCLUDE_PATH", "").split(":") if d]
    dirs += ["/usr/local/include", "/usr/include"]
    for d in dirs:
        if (Path(d) / rel).is_file():
            return Path(d) / rel
    raise HeaderError(f"<{rel}> not found in {', '.join(dirs)}: install the kernel headers "
                      f"(Debian: apt-get install linux-libc-dev)")


def _prefixed_enum(values: Dict[str, int], prefix: str, name: str) -> enum.IntEnum:
    """An IntEnum of the members of a C enum, without their common prefix."""
    return enum.IntEnum(name, {k[len(prefix):]: v for k, v in values.items()
                               if k.startswith(prefix)})


_HERE = Path(__file__).resolve().parent
LINUX_CAN = CHeader(find_system_header("linux/can.h"))
CANBUS_H = CHeader(find_tree_header("firmware/can/canbus.h", _HERE))
PROTO_H = CHeader(find_tree_header("firmware/can/simbus_proto.h", _HERE), CANBUS_H.defines)

# --- the kernel's frame (<linux/can.h>) ------------------------------------------
CAN_EFF_FLAG = LINUX_CAN.define("CAN_EFF_FLAG")
CAN_RTR_FLAG = LINUX_CAN.define("CAN_RTR_FLAG")
CAN_ERR_FLAG = LINUX_CAN.define("CAN_ERR_FLAG")
CAN_SFF_MASK = LINUX_CAN.define("CAN_SFF_MASK")
CAN_EFF_MASK = LINUX_CAN.define("CAN_EFF_MASK")
CAN_INV_FILTER = LINUX_CAN.define("CAN_INV_FILTER")
CAN_MAX_DLEN = LINUX_CAN.define("CAN_MAX_DLEN")
CANFD_MAX_DLEN = LINUX_CAN.define("CANFD_MAX_DLEN")
CANFD_BRS = LINUX_CAN.define("CANFD_BRS")
CANFD_ESI = LINUX_CAN.define("CANFD_ESI")
#: can_id, len, flags (FD; padding in a classic frame), two reserved bytes:
#: the head that struct can_frame and struct canfd_frame share (kernel ABI;
#: their structs use unions and attributes this reader does not take, so the
#: head is written here and checked against the compiler by the suite).
FRAME_HEAD = struct.Struct("=IBBxx")
CAN_MTU = FRAME_HEAD.size + CAN_MAX_DLEN
CANFD_MTU = FRAME_HEAD.size + CANFD_MAX_DLEN
#: struct can_filter: can_id, can_mask (kernel ABI, checked likewise).
CAN_FILTER = struct.Struct("=II")

# --- the client's limits (firmware/can/canbus.h) --------------------------------
NAME_MAX = CANBUS_H.define("CANBUS_NAME_MAX")      # client name, NUL included
PATH_MAX = CANBUS_H.define("CANBUS_PATH_MAX")      # socket path, NUL included
FILTER_MAX = CANBUS_H.define("CANBUS_FILTER_MAX")
Lockstep = _prefixed_enum(CANBUS_H.enum("canbus_lockstep"), "CANBUS_LS_", "Lockstep")

# --- the protocol (firmware/can/simbus_proto.h) ----------------------------------
VERSION = PROTO_H.define("SBP_VERSION")
MsgType = _prefixed_enum(PROTO_H.enum("sbp_type"), "SBP_", "MsgType")
Role = _prefixed_enum(PROTO_H.enum("sbp_role"), "SBP_ROLE_", "Role")
F_FD = PROTO_H.define("SBP_F_FD")
TEXT_MAX = PROTO_H.define("SBP_TEXT_MAX")
MSG_MAX = PROTO_H.define("SBP_MSG_MAX")
HDR, Hdr = PROTO_H.struct("sbp_hdr")
HELLO, Hello = PROTO_H.struct("sbp_hello")
WELCOME, Welcome = PROTO_H.struct("sbp_welcome")
ERRSTATE, Errstate = PROTO_H.struct("sbp_errstate")
ErrState = _prefixed_enum(PROTO_H.enum("sbp_err_state"), "SBP_ERR_", "ErrState")


def pack_msg(mtype: int, payload: bytes = b"", flags: int = 0, epoch: int = 0,
             time_ns: int = 0) -> bytes:
    """One message: the header (its ``len`` the payload's) and the payload."""
    fields = {f: 0 for f in Hdr._fields}
    fields.update(type=int(mtype), flags=flags, len=len(payload), epoch=epoch, time_ns=time_ns)
    return HDR.pack(*Hdr(**fields)) + payload


def unpack_hdr(packet: bytes) -> Tuple["Hdr", bytes]:
    """(header, payload) of a packet of at least a header's size."""
    return Hdr._make(HDR.unpack_from(packet)), packet[HDR.size:]


def fd_lengths() -> List[int]:
    """The data lengths a CAN FD frame can have (0-8, 12, 16 ... 64): those
    of its 16 DLC codes (ISO 11898-1), as python-can counts them."""
    from can.util import dlc2len
    return sorted({dlc2len(d) for d in range(16)})
