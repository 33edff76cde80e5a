"""A python-can interface over a UNIX SOCK_SEQPACKET socket of 16-byte ``struct can_frame``.

For machines without kernel CAN (``socket(AF_CAN)`` fails with errno 97, no vcan): the
harness creates a socketpair, hands one end to the firmware process as an inherited fd
(``--can fd:N``) and wraps the other in ``SocketPairBus``. A record is one or more (up to
BATCH_MAX) Linux ``struct can_frame``: ``send`` writes one frame a record, as CAN_RAW does;
``send_batch`` a scan's frames in one record, which the firmware reads in one call.
Registered as the ``socketpair`` interface (``can.interface`` entry point), so
``python -m can.logger -i socketpair -c fd:N`` and any python-can code work with it.
"""

from __future__ import annotations

import collections
import os
import select
import socket
import struct
import subprocess
import time

import can

CAN_FRAME = struct.Struct("=IB3x8s")  # can_id, can_dlc, pad, data: 16 bytes
CAN_EFF_FLAG = 0x80000000
CAN_RTR_FLAG = 0x40000000
CAN_ERR_FLAG = 0x20000000
CAN_EFF_MASK = 0x1FFFFFFF


BATCH_MAX = 64  # frames in one record at most (the firmware's read buffer)


def _fd_from_channel(channel) -> int:
    if isinstance(channel, int):
        return channel
    text = str(channel)
    if text.startswith("fd:"):
        text = text[3:]
    try:
        return int(text)
    except ValueError:
        raise can.CanInitializationError(f"socketpair channel must be fd:N or a file descriptor, not {channel!r}") from None


def pack_frame(msg: can.Message) -> bytes:
    """The 16-byte ``struct can_frame`` of a classic CAN frame; anything else is refused."""
    if msg.is_fd or len(msg.data) > 8 or (msg.dlc is not None and not 0 <= msg.dlc <= 8):
        raise can.CanOperationError(f"a classic CAN frame carries 0-8 bytes, not {len(msg.data)} (dlc {msg.dlc}): "
                                    "the socketpair has no CAN FD")
    can_id = msg.arbitration_id | (CAN_EFF_FLAG if msg.is_extended_id else 0) | (CAN_RTR_FLAG if msg.is_remote_frame else 0)
    data = bytes(msg.data)
    return CAN_FRAME.pack(can_id, msg.dlc if msg.dlc is not None else len(data), data.ljust(8, b"\0"))


def unpack_frame(record: bytes) -> can.Message:
    can_id, dlc, data = CAN_FRAME.unpack(record)
    return can.Message(timestamp=time.time(), arbitration_id=can_id & CAN_EFF_MASK, is_extended_id=bool(can_id & CAN_EFF_FLAG),
                       is_remote_frame=bool(can_id & CAN_RTR_FLAG), is_error_frame=bool(can_id & CAN_ERR_FLAG),
                       dlc=dlc, data=data[:min(dlc, 8)])


class SocketPairBus(can.BusABC):
    """``channel``: ``fd:N``, an fd number, or a connected SOCK_SEQPACKET ``socket.socket``."""

    def __init__(self, channel=None, sock: socket.socket | None = None, **kwargs):
        if sock is None:
            if channel is None:
                raise can.CanInitializationError("socketpair needs channel='fd:N' or sock=")
            if isinstance(channel, socket.socket):
                sock, channel = channel, f"fd:{channel.fileno()}"
            else:
                fd = _fd_from_channel(channel)
                try:
                    sock = socket.socket(fileno=fd)
                except OSError as e:
                    raise can.CanInitializationError(f"fd {fd} is not a socket: {e.strerror}") from e
        if sock.type != socket.SOCK_SEQPACKET:
            raise can.CanInitializationError(f"{channel or sock}: the socketpair bus needs a SOCK_SEQPACKET socket, "
                                             f"not {socket.SocketKind(sock.type).name} (records, not a byte stream)")
        self._sock = sock
        self.channel_info = f"socketpair {channel or 'fd:%d' % sock.fileno()}"
        self._closed = False
        self._pending: collections.deque[can.Message] = collections.deque()  # the rest of a batch record
        super().__init__(channel=channel or f"fd:{sock.fileno()}", **kwargs)

    def _recv_internal(self, timeout: float | None):
        if self._closed:
            raise can.CanOperationError("bus is shut down")
        if self._pending:
            return self._pending.popleft(), False
        try:
            ready, _, _ = select.select([self._sock], [], [], timeout)
            if not ready:
                return None, False
            record = self._sock.recv(BATCH_MAX * CAN_FRAME.size + 1)
        except OSError as e:
            raise can.CanOperationError(f"socketpair receive failed: {e.strerror}", e.errno) from e
        if not record:
            raise can.CanOperationError("the other end of the socketpair closed it")
        size = CAN_FRAME.size
        if len(record) % size:
            raise can.CanOperationError(f"record of {len(record)} bytes is not a whole number of struct can_frame")
        self._pending.extend(unpack_frame(record[k:k + size]) for k in range(size, len(record), size))
        return unpack_frame(record[:size]), False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        record = pack_frame(msg)  # raises CanOperationError for a frame this bus cannot carry
        try:
            if timeout is not None:
                _, ready, _ = select.select([], [self._sock], [], timeout)
                if not ready:
                    raise can.CanOperationError("socketpair send timed out")
            self._sock.send(record)
        except OSError as e:
            raise can.CanOperationError(f"socketpair send failed: {e.strerror}", e.errno) from e

    def send_batch(self, frames: list[tuple[int, bytes]]) -> None:
        """Classic 11-bit data frames (identifier, 0-8 bytes), in order, as one record of up to
        BATCH_MAX struct can_frame: a scan's 43 frames in one system call and one wake-up of the
        firmware instead of 43 (most of the harness's cost per step)."""
        if self._closed:
            raise can.CanOperationError("bus is shut down")
        if any(len(d) > 8 or i > 0x7FF for i, d in frames):
            raise can.CanOperationError("send_batch carries classic 11-bit frames of 0-8 bytes")
        try:
            for start in range(0, len(frames), BATCH_MAX):
                self._sock.send(b"".join(CAN_FRAME.pack(i, len(d), d) for i, d in frames[start:start + BATCH_MAX]))
        except OSError as e:
            raise can.CanOperationError(f"socketpair send failed: {e.strerror}", e.errno) from e

    def fileno(self) -> int:
        return self._sock.fileno()

    def shutdown(self) -> None:
        if self._closed:
            return
        self._closed = True
        super().shutdown()
        self._sock.close()

    @staticmethod
    def _detect_available_configs():
        return []  # a socketpair exists only between two processes that made it


def spawn_firmware(binary: str, extra_env: dict | None = None) -> tuple[subprocess.Popen, SocketPairBus]:
    """Start the firmware on one end of a new socketpair; return it and a bus on the other end."""
    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    env = dict(os.environ, **(extra_env or {}))
    try:
        proc = subprocess.Popen([binary, "--can", f"fd:{theirs.fileno()}"], pass_fds=[theirs.fileno()],
                                stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    finally:
        theirs.close()
    return proc, SocketPairBus(sock=ours)
