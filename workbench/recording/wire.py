"""Messages between a session and its recording child: pickles whose big byte strings travel
beside them, not in them.

A message is one frame on a stream socket: a header (the length of the rest, 8 bytes; the
number of out-of-band buffers, 4 bytes), the buffers' lengths (8 bytes each), the pickle
(protocol 5), then the buffers the pickle left out of band (``pickle.PickleBuffer``: a
robot's telemetry rows, :class:`robot.telemetry.TelemetryDrain`) as they are. So a batch's
rows go from the bytes the session made to the socket with no copy into the pickle (which
cost 0.2 ms a batch of 4,096 rows, more than writing them). A message may carry open file
descriptors too (``SCM_RIGHTS``, with its first byte): the recording's file, opened and locked
by the session, goes to the child that writes it.
"""

from __future__ import annotations

import array
import contextlib
import os
import pickle
import select
import socket
import struct
from collections.abc import Sequence
from typing import Any

FRAME = struct.Struct("<QI")
"""Bytes after the header, out-of-band buffers."""
LENGTH = struct.Struct("<Q")
MAX_FDS = 4
"""File descriptors a message may carry (a recording's open file)."""


class MessageSocket:
    """One end of a socket pair that carries whole messages (:func:`pair`)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, message: Any, fds: Sequence[int] = ()) -> None:
        """Write ``message`` whole (blocking until the other end has room), with copies of
        the file descriptors ``fds`` (at most :data:`MAX_FDS`, sent with its first byte).
        Raises ``OSError`` (``BrokenPipeError``) when the other end is closed."""
        if len(fds) > MAX_FDS:
            raise ValueError(f"{len(fds)} file descriptors: a message carries at most {MAX_FDS}")
        buffers: list[pickle.PickleBuffer] = []
        data = pickle.dumps(message, protocol=5, buffer_callback=buffers.append)
        views = [buffer.raw() for buffer in buffers]
        lengths = b"".join(LENGTH.pack(len(view)) for view in views)
        rest = len(lengths) + len(data) + sum(len(view) for view in views)
        parts = [memoryview(FRAME.pack(rest, len(views)) + lengths + data), *views]
        ancillary = [(socket.SOL_SOCKET, socket.SCM_RIGHTS, array.array("i", fds))] if fds \
            else []
        sent = self.sock.sendmsg(parts, ancillary)  # one call, the whole message as a rule
        for part in parts:
            if sent >= len(part):
                sent -= len(part)
                continue
            self.sock.sendall(part[sent:])  # what a short write left
            sent = 0

    def ready(self) -> bool:
        """True when a message (or the end) can be read now."""
        return self.wait(0.0)

    def wait(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a message (or the end); True when one came. (``poll``,
        not ``select``: a process with many files open may give the socket a descriptor
        above select's 1,024.)"""
        poller = select.poll()
        poller.register(self.sock, select.POLLIN | select.POLLHUP | select.POLLERR)
        return bool(poller.poll(max(timeout_s, 0.0) * 1000.0))

    def receive(self) -> Any:
        """The next message (file descriptors sent with it are closed: see
        :meth:`receive_with_fds`). Raises ``EOFError`` when the other end closed (before or
        within a message)."""
        message, fds = self.receive_with_fds()
        for fd in fds:
            os.close(fd)
        return message

    def receive_with_fds(self) -> tuple[Any, list[int]]:
        """The next message and the file descriptors that came with it (the caller's to
        close)."""
        fds: list[int] = []
        try:
            rest, count = FRAME.unpack(self._exactly(FRAME.size, fds))
            body = self._exactly(rest, fds)
        except BaseException:
            for fd in fds:
                os.close(fd)
            raise
        view = memoryview(body)
        lengths = [LENGTH.unpack_from(body, i * LENGTH.size)[0] for i in range(count)]
        end = len(body) - sum(lengths)
        data = view[count * LENGTH.size:end]
        buffers = []
        for length in lengths:
            buffers.append(view[end:end + length])
            end += length
        return pickle.loads(data, buffers=buffers), fds

    def _exactly(self, n: int, fds: list[int]) -> bytearray:
        """``n`` bytes, not one more (the next message's file descriptors come with its
        first byte); file descriptors that come with them are added to ``fds``."""
        out = bytearray(n)
        view = memoryview(out)
        got = 0
        room = socket.CMSG_SPACE(MAX_FDS * array.array("i").itemsize)
        while got < n:
            k, ancillary, _, _ = self.sock.recvmsg_into([view[got:]], room)
            for level, kind, data in ancillary:
                if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
                    got_fds = array.array("i")
                    got_fds.frombytes(data[:len(data) - len(data) % got_fds.itemsize])
                    fds.extend(got_fds)
            if k == 0:
                raise EOFError("the other end closed")
            got += k
        return out

    def close(self) -> None:
        self.sock.close()


def pair() -> tuple[MessageSocket, MessageSocket]:
    """Two connected ends (a Unix stream socket pair), each with room for a few batches
    (its send buffer as large as the system allows, up to 8 MB)."""
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    for sock in (a, b):
        with contextlib.suppress(OSError):  # the system's limit stands
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 8 << 20)
    return MessageSocket(a), MessageSocket(b)
