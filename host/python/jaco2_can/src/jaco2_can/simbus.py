"""``Jaco2SimBus``: python-can's view of the simulated bus (``jaco2-bus``).

One client connection on the bus's Unix ``SOCK_SEQPACKET`` socket, speaking
the protocol of ``firmware/can/simbus_proto.h`` (docs/simbus.md) as the C client
``firmware/can/canbus.c`` does: a hello, the welcome, then one frame per packet
both ways. Classic and CAN FD frames; receive filters are applied by the bus.

The client is **passive and real time only**: its hello says it takes no part
in a lockstep clock (``CANBUS_LS_NONE``), so it can never hold the bus's time
back, and it refuses a lockstep bus, whose virtual time has nothing to do with
the wall clock that python-can's users (SDO timeouts, can.player's pacing)
measure with.
"""
from __future__ import annotations

import errno
import logging
import os
import select
import socket
import stat
import threading
import time
from typing import Any, List, Optional, Tuple

import can
from can.typechecking import CanFilters

from . import proto

__all__ = ["Jaco2SimBus"]

LOG = logging.getLogger(__name__)
WELCOME_TIMEOUT_S = 5.0
CLOSE_TIMEOUT_S = 2.0  # shutdown(): at most this long for the bus to take the last frames
_FD_LENGTHS = frozenset(proto.fd_lengths())


def _path_of(channel: Any) -> str:
    """The socket path of a channel: PATH, or the project's spec sim:PATH."""
    if not isinstance(channel, str) or not channel:
        raise can.CanInitializationError(
            f"jaco2sim: channel {channel!r}: give the socket path the bus serves, "
            f"e.g. channel='/tmp/jaco2.bus' (build/bin/jaco2-bus /tmp/jaco2.bus)")
    path = channel[4:] if channel.startswith("sim:") else channel
    if not path or len(os.fsencode(path)) >= proto.PATH_MAX:
        raise can.CanInitializationError(
            f"jaco2sim: channel {channel!r}: a socket path of 1 to {proto.PATH_MAX - 1} bytes "
            f"is needed (Unix sockets allow no more)")
    return path


def _not_a_bus(path: str, why: str) -> can.CanInitializationError:
    return can.CanInitializationError(f"jaco2sim: {path}: {why}")


def _connect(path: str) -> socket.socket:
    """A connected socket to the bus at PATH, or an error saying what to do."""
    start = f"start the bus there: build/bin/jaco2-bus {path}"
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise _not_a_bus(path, f"no such socket: is jaco2-bus running there? ({start})") from None
    except OSError as e:
        raise _not_a_bus(path, f"{e.strerror}") from None
    if not stat.S_ISSOCK(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a socket"
        raise _not_a_bus(path, f"{kind}, not the socket of a jaco2-bus "
                               f"(channel is the path given to jaco2-bus)")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    try:
        sock.connect(path)
    except OSError as e:
        sock.close()
        hint = {
            errno.ECONNREFUSED: f"nobody serves it: a bus that is gone? {start}",
            errno.EPROTOTYPE: "a socket of another kind (jaco2-bus serves SOCK_SEQPACKET): "
                              "not a jaco2-bus",
        }.get(e.errno or 0, "")
        raise _not_a_bus(path, f"connect: {e.strerror}" + (f" ({hint})" if hint else "")) from None
    return sock


def _welcome(sock: socket.socket, path: str, name: str, recv_own: bool) -> "proto.Welcome":
    """Says hello as a passive node client; the bus's welcome."""
    hello = proto.Hello(version=proto.VERSION, role=int(proto.Role.NODE),
                        lockstep=int(proto.Lockstep.NONE), recv_own=int(recv_own),
                        name=name.encode())
    sock.sendall(proto.pack_msg(proto.MsgType.HELLO, proto.HELLO.pack(*hello)))
    deadline = time.monotonic() + WELCOME_TIMEOUT_S
    while True:
        left = deadline - time.monotonic()
        if left <= 0 or not select.select([sock], [], [], left)[0]:
            raise _not_a_bus(path, f"no welcome within {WELCOME_TIMEOUT_S:g} s: not a jaco2-bus, "
                                   f"or one too busy to answer")
        packet = sock.recv(proto.MSG_MAX)
        if not packet:
            raise _not_a_bus(path, "the bus closed the connection after the hello")
        if len(packet) < proto.HDR.size:
            raise _not_a_bus(path, f"a {len(packet)}-byte answer: not a jaco2-bus")
        hdr, body = proto.unpack_hdr(packet)
        if hdr.type == proto.MsgType.ERROR:
            raise _not_a_bus(path, f"the bus refused the connection: "
                                   f"{body.decode(errors='replace')}")
        if hdr.type == proto.MsgType.WELCOME and len(body) >= proto.WELCOME.size:
            return proto.Welcome._make(proto.WELCOME.unpack_from(body))


class Jaco2SimBus(can.BusABC):
    """A connection to the simulated bus served by ``jaco2-bus PATH``.

    :param channel: the bus's socket path (``/tmp/jaco2.bus``, or ``sim:/tmp/jaco2.bus``)
    :param can_filters: as python-can's; the bus applies up to CANBUS_FILTER_MAX
        of them itself (more are applied here)
    :param receive_own_messages: also receive the frames this client sends
    :param name: the client's name on the bus (``jaco2-bus ctl PATH clients``);
        default ``python-can-PID``
    :param fd: ask for CAN FD: refused with an error when the bus is classic
    :param bitrate, data_bitrate: checked against the bus's (set by ``jaco2-bus
        -b``/``-D``); a mismatch is an error, the bus has only one speed
    :raises can.CanInitializationError: the path is no bus, the bus refused, or
        it runs a lockstep clock
    """

    def __init__(self, channel: Any, can_filters: Optional[CanFilters] = None,
                 receive_own_messages: bool = False, name: Optional[str] = None,
                 fd: Optional[bool] = None, bitrate: Optional[int] = None,
                 data_bitrate: Optional[int] = None, **kwargs: Any) -> None:
        self._path = _path_of(channel)
        self.channel = channel
        self.channel_info = f"jaco2sim {self._path}"
        name = name or f"python-can-{os.getpid()}"
        if len(name.encode()) >= proto.NAME_MAX:
            raise _not_a_bus(self._path, f"client name {name!r} too long (at most "
                                         f"{proto.NAME_MAX - 1} bytes)")
        self._sock = _connect(self._path)
        try:
            self._welcome = _welcome(self._sock, self._path, name, receive_own_messages)
            self._check_welcome(fd, bitrate, data_bitrate)
        except (OSError, can.CanInitializationError) as e:
            self._sock.close()
            if isinstance(e, OSError):
                raise _not_a_bus(self._path, f"{e.strerror or e}") from None
            raise
        self._can_protocol = can.CanProtocol.CAN_FD if self._welcome.fd else can.CanProtocol.CAN_20
        self._bus_filters = False
        self._send_lock = threading.Lock()
        self.last_bus_error: Optional[str] = None
        #: this client's controller state as the bus last told it
        #: (SBP_ERRSTATE: state, tec, rec, bus_off_count); None until it has
        self.error_state: Optional["proto.Errstate"] = None
        super().__init__(channel, can_filters=can_filters, **kwargs)

    def _check_welcome(self, fd: Optional[bool], bitrate: Optional[int],
                       data_bitrate: Optional[int]) -> None:
        w, path = self._welcome, self._path
        if w.version != proto.VERSION:
            raise _not_a_bus(path, f"the bus speaks protocol version {w.version}, "
                                   f"this client {proto.VERSION}")
        if w.lockstep:
            raise _not_a_bus(path, "the bus runs a lockstep clock (jaco2-bus -l, jaco2-sim -c "
                                   "lockstep); this interface is real time only: start the bus "
                                   "without -l (jaco2-sim --clock real) to use python-can on it")
        if fd and not w.fd:
            raise _not_a_bus(path, "fd=True, but the bus carries classic CAN only (start it "
                                   "with -D DATA_BITRATE or -F for CAN FD)")
        if bitrate and int(bitrate) != w.bitrate:
            raise _not_a_bus(path, f"bitrate {bitrate} asked for, the bus runs {w.bitrate} bit/s "
                                   f"(set by jaco2-bus -b; leave bitrate out)")
        if data_bitrate and (not w.fd or int(data_bitrate) != w.dbitrate):
            runs = f"{w.dbitrate} bit/s" if w.fd else "classic CAN only"
            raise _not_a_bus(path, f"data bitrate {data_bitrate} asked for, the bus runs {runs} "
                                   f"(set by jaco2-bus -D; leave data_bitrate out)")

    # --- python-can's interface -----------------------------------------------------

    @property
    def state(self) -> can.BusState:
        """The controller state the bus told (read as frames are received):
        ACTIVE (also before the bus has said), PASSIVE, ERROR (bus-off)."""
        e = self.error_state
        if e is None or e.state == proto.ErrState.ACTIVE:
            return can.BusState.ACTIVE
        return can.BusState.PASSIVE if e.state == proto.ErrState.PASSIVE else can.BusState.ERROR

    def fileno(self) -> int:
        return self._sock.fileno()

    def send(self, msg: can.Message, timeout: Optional[float] = None) -> None:
        """Queues MSG on the bus; waits up to TIMEOUT s (None: forever) while the
        bus holds this client back (its transmit queue on the bus is full)."""
        packet = self._pack_frame(msg)
        with self._send_lock:
            if timeout is not None and not select.select([], [self._sock], [], timeout)[1]:
                raise can.CanOperationError(f"jaco2sim {self._path}: send: no room within "
                                            f"{timeout:g} s (the bus is not reading this client)")
            try:
                self._sock.send(packet)
            except OSError as e:
                raise can.CanOperationError(f"jaco2sim {self._path}: send: {e.strerror} "
                                            f"(has the bus stopped?)") from None

    def _recv_internal(self, timeout: Optional[float]) -> Tuple[Optional[can.Message], bool]:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                if not select.select([self._sock], [], [], left)[0]:
                    return None, False
                packet = self._sock.recv(proto.MSG_MAX + 1, socket.MSG_DONTWAIT)
            except BlockingIOError:
                continue
            except OSError as e:
                raise can.CanOperationError(f"jaco2sim {self._path}: recv: {e.strerror}") from None
            if not packet:
                raise can.CanOperationError(f"jaco2sim {self._path}: the bus went away "
                                            f"(jaco2-bus stopped)")
            msg = self._unpack(packet)
            if msg is not None:
                # python-can filters again: the bus filters from the moment it
                # takes a FILTER message, and what it delivered before (already
                # in the socket) must not pass for filtered (it cost a test a
                # heartbeat among its frames)
                return msg, False

    def _apply_filters(self, filters: Optional[CanFilters]) -> None:
        """Hands the filters to the bus (CAN_RAW_FILTER's meaning), which then
        sends only what passes; more than the bus takes are applied here."""
        if filters is not None and len(filters) > proto.FILTER_MAX:
            filters = None  # the bus delivers everything, python-can filters
        if filters is None and not self._bus_filters:
            return  # the bus delivers everything already
        raw = b"".join(proto.CAN_FILTER.pack(*f) for f in _kernel_filters(filters))
        with self._send_lock:
            self._sock.send(proto.pack_msg(proto.MsgType.FILTER, raw))
        self._bus_filters = filters is not None

    def shutdown(self) -> None:
        """Closes the connection once the bus has taken every frame sent.

        A Unix socket closed with frames still unread in it (the bus's
        deliveries, which a sender such as can.player never reads) resets the
        connection, and the bus then loses the frames this client sent last.
        So: end the sending side, read until the bus closes its side (it has
        read everything before it), then close."""
        super().shutdown()
        try:
            self._sock.shutdown(socket.SHUT_WR)
            deadline = time.monotonic() + CLOSE_TIMEOUT_S
            while (left := deadline - time.monotonic()) > 0 and \
                    select.select([self._sock], [], [], left)[0] and \
                    self._sock.recv(proto.MSG_MAX + 1):
                pass
        except OSError:
            pass  # the bus is gone already: nothing left to hand over
        self._sock.close()

    # --- frames ----------------------------------------------------------------------

    def _pack_frame(self, msg: can.Message) -> bytes:
        """The FRAME message of MSG, or a CanOperationError saying why not."""
        def refuse(why: str) -> can.CanOperationError:
            return can.CanOperationError(f"jaco2sim {self._path}: cannot send {msg}: {why}")

        if msg.is_error_frame:
            raise refuse("error frames cannot be sent")
        limit = proto.CAN_EFF_MASK if msg.is_extended_id else proto.CAN_SFF_MASK
        if not 0 <= msg.arbitration_id <= limit:
            raise refuse(f"identifier 0x{msg.arbitration_id:X} does not fit "
                         f"{'29' if msg.is_extended_id else '11'} bits")
        can_id = msg.arbitration_id | (proto.CAN_EFF_FLAG if msg.is_extended_id else 0)
        data = bytes(msg.data or b"")
        if msg.is_fd:
            if not self._welcome.fd:
                raise refuse("a CAN FD frame on a classic bus (start jaco2-bus with -D or -F)")
            if msg.is_remote_frame:
                raise refuse("CAN FD has no remote frames")
            if len(data) not in _FD_LENGTHS:
                raise refuse(f"{len(data)} data bytes: a CAN FD frame has "
                             f"{', '.join(map(str, sorted(_FD_LENGTHS)))}")
            flags = (proto.CANFD_BRS if msg.bitrate_switch else 0) | \
                    (proto.CANFD_ESI if msg.error_state_indicator else 0)
            frame = proto.FRAME_HEAD.pack(can_id, len(data), flags) + \
                data.ljust(proto.CANFD_MAX_DLEN, b"\0")
            return proto.pack_msg(proto.MsgType.FRAME, frame, flags=proto.F_FD)
        if msg.is_remote_frame:
            can_id |= proto.CAN_RTR_FLAG
            length, data = msg.dlc, b""
        else:
            length = len(data)
        if length > proto.CAN_MAX_DLEN:
            raise refuse(f"{length} data bytes: a classic frame has at most {proto.CAN_MAX_DLEN}")
        frame = proto.FRAME_HEAD.pack(can_id, length, 0) + data.ljust(proto.CAN_MAX_DLEN, b"\0")
        return proto.pack_msg(proto.MsgType.FRAME, frame)

    def _unpack(self, packet: bytes) -> Optional[can.Message]:
        """The frame of a message from the bus; None for any other message
        (a refused one is logged with the reason, as canbus.c keeps it)."""
        if len(packet) < proto.HDR.size:
            return self._refused(f"a message of {len(packet)} bytes, shorter than a header")
        hdr, body = proto.unpack_hdr(packet)
        if hdr.len != len(body):
            return self._refused(f"message of type {hdr.type} says {hdr.len} bytes follow its "
                                 f"header, {len(body)} came")
        if hdr.type == proto.MsgType.ERROR:
            self.last_bus_error = body.decode(errors="replace")
            LOG.warning("jaco2sim %s: the bus refused: %s", self._path, self.last_bus_error)
            return None
        if hdr.type == proto.MsgType.ERRSTATE:
            if len(body) != proto.ERRSTATE.size:
                return self._refused(f"controller state message of {len(body)} bytes, "
                                     f"expected {proto.ERRSTATE.size}")
            self.error_state = proto.Errstate._make(proto.ERRSTATE.unpack(body))
            return None
        if hdr.type != proto.MsgType.FRAME:
            return None  # welcome, tick, reply: nothing for python-can
        fd = bool(hdr.flags & proto.F_FD)
        size = proto.CANFD_MTU if fd else proto.CAN_MTU
        if len(body) != size:
            return self._refused(f"{'CAN FD' if fd else 'classic'} frame message of "
                                 f"{len(body)} bytes, expected {size}")
        can_id, length, flags = proto.FRAME_HEAD.unpack_from(body)
        if fd and (not self._welcome.fd or length not in _FD_LENGTHS):
            return self._refused(f"CAN FD frame with {length} data bytes" +
                                 ("" if self._welcome.fd else " on a classic bus"))
        if not fd and length > proto.CAN_MAX_DLEN:
            return self._refused(f"classic frame with {length} data bytes "
                                 f"(at most {proto.CAN_MAX_DLEN})")
        extended = bool(can_id & proto.CAN_EFF_FLAG)
        remote = bool(can_id & proto.CAN_RTR_FLAG) and not fd
        head = proto.FRAME_HEAD.size
        return can.Message(
            timestamp=hdr.time_ns / 1e9,
            arbitration_id=can_id & (proto.CAN_EFF_MASK if extended else proto.CAN_SFF_MASK),
            is_extended_id=extended, is_remote_frame=remote, is_fd=fd,
            bitrate_switch=fd and bool(flags & proto.CANFD_BRS),
            error_state_indicator=fd and bool(flags & proto.CANFD_ESI),
            dlc=length, data=b"" if remote else body[head:head + length],
            is_rx=hdr.from_ != self._welcome.client_id, channel=self.channel)

    def _refused(self, why: str) -> None:
        self.last_bus_error = f"malformed message from the bus refused: {why}"
        LOG.warning("jaco2sim %s: %s", self._path, self.last_bus_error)
        return None

    @staticmethod
    def _detect_available_configs() -> List[can.typechecking.AutoDetectedConfig]:
        return []


def _kernel_filters(filters: Optional[CanFilters]) -> List[Tuple[int, int]]:
    """python-can's filters as struct can_filter (can_id, can_mask) pairs:
    without "extended" a filter takes both formats; none at all, everything."""
    if not filters:
        return [(0, 0)]
    out = []
    for f in filters:
        can_id, mask = f["can_id"], f["can_mask"]
        if "extended" in f:
            mask |= proto.CAN_EFF_FLAG
            can_id |= proto.CAN_EFF_FLAG if f["extended"] else 0
        out.append((can_id & ~proto.CAN_INV_FILTER, mask))
    return out
