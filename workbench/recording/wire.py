"""Messages between a session and its recording child: pickles whose big byte strings travel
beside them, not in them.

A message is one frame on a stream socket: a header (the length of the rest, 8 bytes; the
number of out-of-band buffers, 4 bytes), the buffers' lengths (8 bytes each), the pickle
(protocol 5), then the buffers the pickle left out of band (``pickle.PickleBuffer``: a
robot's telemetry rows, :class:`robot.telemetry.TelemetryDrain`) as they are. So a batch's
rows go from the bytes the session made to the socket with no copy into the pickle (which
cost 0.2 ms a batch of 4,096 rows, more than writing them).
"""

from __future__ import annotations

import contextlib
import pickle
import select
import socket
import struct
from typing import Any

FRAME = struct.Struct("<QI")
"""Bytes after the header, out-of-band buffers."""
LENGTH = struct.Struct("<Q")


class MessageSocket:
    """One end of a socket pair that carries whole messages (:func:`pair`)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, message: Any) -> None:
        """Write ``message`` whole (blocking until the other end has room). Raises
        ``OSError`` (``BrokenPipeError``) when the other end is closed."""
        buffers: list[pickle.PickleBuffer] = []
        data = pickle.dumps(message, protocol=5, buffer_callback=buffers.append)
        views = [buffer.raw() for buffer in buffers]
        lengths = b"".join(LENGTH.pack(len(view)) for view in views)
        rest = len(lengths) + len(data) + sum(len(view) for view in views)
        parts = [memoryview(FRAME.pack(rest, len(views)) + lengths + data), *views]
        sent = self.sock.sendmsg(parts)  # one call, the whole message as a rule
        for part in parts:
            if sent >= len(part):
                sent -= len(part)
                continue
            self.sock.sendall(part[sent:])  # what a short write left
            sent = 0

    def ready(self) -> bool:
        """True when a message (or the end) can be read now."""
        readable, _, _ = select.select([self.sock], [], [], 0)
        return bool(readable)

    def wait(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a message (or the end); True when one came."""
        readable, _, _ = select.select([self.sock], [], [], timeout_s)
        return bool(readable)

    def receive(self) -> Any:
        """The next message. Raises ``EOFError`` when the other end closed (before or
        within a message)."""
        rest, count = FRAME.unpack(self._exactly(FRAME.size))
        body = self._exactly(rest)
        view = memoryview(body)
        lengths = [LENGTH.unpack_from(body, i * LENGTH.size)[0] for i in range(count)]
        end = len(body) - sum(lengths)
        data = view[count * LENGTH.size:end]
        buffers = []
        for length in lengths:
            buffers.append(view[end:end + length])
            end += length
        return pickle.loads(data, buffers=buffers)

    def _exactly(self, n: int) -> bytearray:
        out = bytearray(n)
        view = memoryview(out)
        got = 0
        while got < n:
            k = self.sock.recv_into(view[got:])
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
