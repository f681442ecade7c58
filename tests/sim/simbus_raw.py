#!/usr/bin/env python3
"""Speaks the simulated bus's wire protocol (firmware/can/simbus_proto.h) by hand,
to check that the bus itself refuses what the client library would never
send: an oversize frame, a frame message of the wrong size, an unknown
message type, a short packet, a wrong protocol version.

    simbus_raw.py SOCKET_PATH      prints one line per check, exits 1 on a failure
"""
import os
import socket
import struct
import sys
import tempfile

HDR = struct.Struct("=BBHIQII")  # type flags len epoch time_ns from pad: 24 bytes
HELLO, WELCOME, FRAME, DONE, TICK, CTL, REPLY, ERROR = range(1, 9)
ERRSTATE = 10  # the bus's word on this client's controller state: not an answer


def msg(mtype, payload=b"", flags=0, length=None):
    return HDR.pack(mtype, flags, len(payload) if length is None else length, 0, 0, 0, 0) + payload


def hello(version=1, role=0, name=b"raw"):
    return msg(HELLO, struct.pack("=IIII32s", version, role, 0, 0, name))


def connect(path, version=1):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    s.settimeout(5)
    s.connect(path)
    s.send(hello(version))
    return s


def answer(s):
    while True:
        data = s.recv(9000)
        t, _f, n, *_ = HDR.unpack_from(data)
        if t != ERRSTATE:
            return t, data[HDR.size:HDR.size + n].decode(errors="replace")


def other_user_ctl(path):
    """As user nobody, with the socket open to everyone: a control client is
    refused by the bus itself. True when refused."""
    d = os.path.dirname(os.path.abspath(path))
    d_mode, s_mode = os.stat(d).st_mode & 0o777, os.stat(path).st_mode & 0o777
    os.chmod(d, d_mode | 0o005)
    os.chmod(path, 0o777)
    try:
        pid = os.fork()
        if pid == 0:
            try:
                os.setgid(65534)
                os.setuid(65534)
                c = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
                c.settimeout(5)
                c.connect(path)
                c.send(hello(role=1, name=b"intruder"))
                t, text = answer(c)
                os._exit(0 if t == ERROR and "is not the bus's user" in text else 1)
            except Exception as e:  # noqa: BLE001 -- any failure is a failed check
                print("other user:", e)
                os._exit(2)
        _, st = os.waitpid(pid, 0)
        return os.WIFEXITED(st) and os.WEXITSTATUS(st) == 0
    finally:
        os.chmod(path, s_mode)
        os.chmod(d, d_mode)


def main():
    path = sys.argv[1]
    fails = 0

    checks = [0]

    def check(name, cond, got):
        nonlocal fails
        checks[0] += 1
        print(("PASS " if cond else "FAIL ") + name + ("" if cond else f": got {got!r}"))
        fails += 0 if cond else 1

    s = connect(path)
    t, _ = answer(s)
    check("welcome after hello", t == WELCOME, t)
    # can_frame with len 9: can_id, len, pad, res0, len8_dlc, data[8]
    s.send(msg(FRAME, struct.pack("=IBBBB8s", 0x123, 9, 0, 0, 0, b"\0" * 8)))
    t, text = answer(s)
    check("oversize classic frame refused", t == ERROR and "9 data bytes" in text, text)
    s.send(msg(FRAME, struct.pack("=IBBBB64s", 0x123, 65, 0, 0, 0, b"\0" * 64), flags=1))
    t, text = answer(s)
    check("FD frame on a classic bus refused", t == ERROR and "without CAN FD" in text, text)
    s.send(msg(FRAME, b"\0" * 10))
    t, text = answer(s)
    check("frame message of 10 bytes refused", t == ERROR and "expected 16" in text, text)
    s.send(msg(99))
    t, text = answer(s)
    check("unknown message type refused", t == ERROR and "unknown message type 99" in text, text)
    s.send(b"\1\2\3")
    t, text = answer(s)
    check("short packet refused", t == ERROR and "malformed message of 3 bytes" in text, text)
    s.send(msg(CTL, b"stats", length=99))
    t, text = answer(s)
    check("length field disagreeing with the packet refused", t == ERROR and "message length 99" in text, text)
    # a node's connection cannot control the bus (quit, cut, drop ...)
    s.send(msg(CTL, b"quit"))
    t, text = answer(s)
    check("a control command from a node's connection refused",
          t == ERROR and "this connection is a node's" in text, text)
    s.send(msg(CTL, b"drop 100"))
    t, text = answer(s)
    check("... every one of them", t == ERROR and "control command refused" in text, text)
    s.close()
    # ... and the bus is still there, its faults untouched
    c = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    c.settimeout(5)
    c.connect(path)
    c.send(hello(role=1, name=b"ctl"))
    t, _ = answer(c)
    c.send(msg(CTL, b"stats"))
    t, text = answer(c)
    check("the bus runs on, nothing dropped, after the refused commands",
          t == REPLY and "dropped 0 " in text, text)
    c.close()
    if os.geteuid() == 0:
        check("control from another user refused", other_user_ctl(path), "accepted")
    else:
        print("SKIP control from another user (needs root to be another user)")

    s = connect(path, version=7)
    t, text = answer(s)
    check("wrong protocol version refused", t == ERROR and "protocol version 7" in text, text)
    s.close()

    s = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    s.settimeout(5)
    s.connect(path)
    s.send(msg(FRAME, b"\0" * 16))
    t, text = answer(s)
    check("a frame before hello refused", t == ERROR and "first message must be a hello" in text, text)
    s.close()
    print(f"{checks[0] - fails} passed, {fails} failed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
