"""Messages between a session and its recording child: pickles whose big byte strings travel
beside them, not in them, queued so that the session never waits for a child that is busy.

A message is one frame on a stream socket: a header (the length of the rest, 8 bytes; the
number of out-of-band buffers, 4 bytes), the buffers' lengths (8 bytes each), the pickle
(protocol 5), then the buffers the pickle left out of band (``pickle.PickleBuffer``: a
robot's telemetry rows, :class:`robot.telemetry.TelemetryDrain`) as they are. So a batch's
rows go from the bytes the session made to the socket with no copy into the pickle (which
cost 0.2 ms a batch of 4,096 rows, more than writing them). A message may carry open file
descriptors too (``SCM_RIGHTS``, with its first byte): the recording's file, opened and locked
by the session, goes to the child that writes it.

:meth:`MessageSocket.post` queues a message and writes what the socket takes now: a child
still importing rerun (half a second) takes nothing, and a session that waited for it would
stall (0.38 s of a 0.35 s session, measured). The queue is written on at each post and
waited for by :meth:`MessageSocket.flush` (before an answer is awaited), and by ``post`` too
once it holds more than :data:`MAX_QUEUED_BYTES`.
"""

from __future__ import annotations

import array
import contextlib
import os
import pickle
import select
import socket
import struct
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

FRAME = struct.Struct("<QI")
"""Bytes after the header, out-of-band buffers."""
LENGTH = struct.Struct("<Q")
MAX_FDS = 4
"""File descriptors a message may carry (a recording's open file)."""
MAX_QUEUED_BYTES = 64 * 1024 * 1024
"""Bytes a sender queues at most before it waits for the other end (about 130 batches of
4,096 rows: minutes of a session's rows)."""
IOV_MAX = 64
"""Buffers handed to one ``sendmsg``."""


class MessageSocket:
    """One end of a socket pair that carries whole messages (:func:`pair`); its socket is
    non-blocking, every wait explicit (``poll``, with a deadline)."""

    def __init__(self, sock: socket.socket) -> None:
        sock.setblocking(False)
        self.sock = sock
        self._queue: deque[tuple[memoryview, list[int]]] = deque()  # parts, fds with them
        self._queued_bytes = 0

    def fileno(self) -> int:
        return self.sock.fileno()

    # ------------------------------------------------------------------ sending

    def post(self, message: Any, fds: Sequence[int] = (), timeout_s: float | None = None
             ) -> None:
        """Queue ``message``, with copies of the file descriptors ``fds`` (at most
        :data:`MAX_FDS`, sent with its first byte), and write what the socket takes now
        (all of it, waiting up to ``timeout_s``, when more than :data:`MAX_QUEUED_BYTES` are
        queued: ``TimeoutError`` then). Raises ``OSError`` (``BrokenPipeError``) when the
        other end is closed."""
        if len(fds) > MAX_FDS:
            raise ValueError(f"{len(fds)} file descriptors: a message carries at most {MAX_FDS}")
        buffers: list[pickle.PickleBuffer] = []
        data = pickle.dumps(message, protocol=5, buffer_callback=buffers.append)
        views = [buffer.raw() for buffer in buffers]
        lengths = b"".join(LENGTH.pack(len(view)) for view in views)
        rest = len(lengths) + len(data) + sum(len(view) for view in views)
        head = memoryview(FRAME.pack(rest, len(views)) + lengths + data)
        self._queue.append((head, [os.dup(fd) for fd in fds]))
        self._queue.extend((view, []) for view in views)
        self._queued_bytes += FRAME.size + rest
        self._write(timeout_s, whole=self._queued_bytes > MAX_QUEUED_BYTES)

    def send(self, message: Any, fds: Sequence[int] = (), timeout_s: float | None = None
             ) -> None:
        """:meth:`post` ``message`` and :meth:`flush`."""
        self.post(message, fds, timeout_s)
        self.flush(timeout_s)

    def flush(self, timeout_s: float | None = None) -> None:
        """Write everything queued, waiting up to ``timeout_s`` (None: as long as it takes);
        ``TimeoutError`` when the other end took too little in that time."""
        self._write(timeout_s, whole=True)

    @property
    def queued_bytes(self) -> int:
        """Bytes posted and not yet written."""
        return self._queued_bytes

    def _write(self, timeout_s: float | None, *, whole: bool) -> None:
        """Write from the queue: what the socket takes at once, or (``whole``) all of it,
        waiting up to ``timeout_s`` (None: as long as it takes)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while self._queue:
            parts = _sendable(self._queue)
            fds = self._queue[0][1]
            ancillary = [(socket.SOL_SOCKET, socket.SCM_RIGHTS, array.array("i", fds))] \
                if fds else []
            try:
                sent = self.sock.sendmsg(parts, ancillary)
            except BlockingIOError:
                if not whole:
                    return
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    raise TimeoutError("the other end took nothing in time") from None
                _poll(self.sock, select.POLLOUT, left)
                continue
            for fd in fds:  # sent with the first byte: the other end has its own copies
                os.close(fd)
            self._queue[0] = (self._queue[0][0], [])
            self._advance(sent)

    def _advance(self, sent: int) -> None:
        """Drop the ``sent`` bytes written from the front of the queue (and the empty parts
        there: an empty buffer, a drain of no rows, is no part of any write)."""
        self._queued_bytes -= sent
        while self._queue:
            part, _ = self._queue[0]
            if sent < len(part):
                if sent:
                    self._queue[0] = (part[sent:], [])
                return
            sent -= len(part)
            self._queue.popleft()

    # ------------------------------------------------------------------ receiving

    def ready(self) -> bool:
        """True when a message (or the end) can be read now."""
        return self.wait(0.0)

    def wait(self, timeout_s: float | None) -> bool:
        """Wait up to ``timeout_s`` (None: for ever) for a message (or the end); True when
        one came."""
        return _poll(self.sock, select.POLLIN, timeout_s)

    def receive(self) -> Any:
        """The next message, waiting for it (file descriptors sent with it are closed: see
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
            try:
                k, ancillary, _, _ = self.sock.recvmsg_into([view[got:]], room)
            except BlockingIOError:
                _poll(self.sock, select.POLLIN, None)
                continue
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
        for _, fds in self._queue:
            for fd in fds:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._queue.clear()
        self._queued_bytes = 0
        self.sock.close()


def _sendable(queue: deque[tuple[memoryview, list[int]]]) -> list[memoryview]:
    """Up to :data:`IOV_MAX` parts from the front of ``queue`` for one ``sendmsg``, stopping
    before a later part that carries file descriptors (they go with its first byte)."""
    out = []
    for i, (part, fds) in enumerate(queue):
        if i >= IOV_MAX or (i and fds):
            break
        out.append(part)
    return out


def _poll(sock: socket.socket, event: int, timeout_s: float | None) -> bool:
    """Wait up to ``timeout_s`` (None: for ever) for ``event`` (or the end) on ``sock``;
    True when it came. (``poll``, not ``select``: a process with many files open may give
    the socket a descriptor above select's 1,024.)"""
    poller = select.poll()
    poller.register(sock, event | select.POLLHUP | select.POLLERR)
    return bool(poller.poll(None if timeout_s is None else max(timeout_s, 0.0) * 1000.0))


def pair() -> tuple[MessageSocket, MessageSocket]:
    """Two connected ends (a Unix stream socket pair), each with room for a few batches
    (its send buffer as large as the system allows, up to 8 MB)."""
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    for sock in (a, b):
        with contextlib.suppress(OSError):  # the system's limit stands
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 8 << 20)
    return MessageSocket(a), MessageSocket(b)
