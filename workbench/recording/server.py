"""The recording children of :mod:`workbench.recording.forked`: forked processes that make
recordings from the messages a session sends them, and the session's end of their sockets.

A child is forked once and serves one recording after another (:meth:`RecordingServer.idle`
gives one that is free: a process recording two sessions at once has two). Forked without
rerun: the child imports it while the session runs. Forked once, not at each recording: a
fork makes the memory both processes hold copy-on-write, and a process that already freed and
reuses much memory (a benchmark, a test run) would pay a page copy for each page it writes
again (0.06-0.07x of a session's time, measured).

The child closes every file descriptor it inherited but its socket (a serial port, a test
runner's pipes), points stdin, stdout and stderr at /dev/null (what goes wrong is said
through the socket) and ignores Ctrl-C (the terminal sends it to the whole process group; the
session closes the recording). A process forked from the session's (a process pool) closes
its copies of the children's sockets, so that a child sees its session's end when the
session's process dies, whoever else lives on.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from workbench.errors import RecordingError
from workbench.recording.wire import MessageSocket, pair

ANSWER_TIMEOUT_S = 120.0
"""How long the session waits for the child to close a recording, or to take a message
(closing waits up to 5 s for rerun's sinks; a child that says nothing, or takes nothing, for
this long is taken for hung, and stopped)."""

GONE_WAIT_S = 2.0
"""How long an error about a child that went away waits to say how it ended."""

_SIGNALS = {getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
            if hasattr(signal, name)}


@dataclass(frozen=True)
class OpenJob:
    """Open a recording to ``save`` (a path; its partial file's descriptor comes with the
    message), with rerun's ``recording_id`` and ``name``."""

    save: str
    recording_id: str | None = None
    name: str | None = None


class RecordingServer:
    """One recording child, and the session's end of its socket.

    Messages (:mod:`workbench.recording.wire`) are ``(kind, payload)`` pairs: ``open``
    (:class:`OpenJob`, with the partial file's descriptor), ``attach``
    (:class:`~workbench.recording.mirror.SessionStart`), ``batch``
    (:class:`~workbench.recording.mirror.Batch`), ``close`` (a last ``Batch``), ``abandon``
    (the session gave the recording up: kept as far as it goes, unanswered). The child
    says one thing per recording (:mod:`workbench.recording.serving`): ``("ok", None)`` to
    its close, or ``("failed", message)`` as soon as something went wrong, which the session
    reads before its next message.
    """

    _children: ClassVar[list[RecordingServer]] = []
    """This process's children (those forked here: :meth:`_forget_in_fork`)."""

    def __init__(self, pid: int, conn: MessageSocket) -> None:
        self.pid = pid
        self.conn = conn
        self.busy = False
        """A recording is under way (from ``open`` to its end)."""
        self.exit_status: int | None = None

    @classmethod
    def idle(cls) -> RecordingServer:
        """A child of this process with no recording under way (forked when there is none;
        those that ended are let go)."""
        for server in list(cls._children):
            if not server.alive():
                cls._children.remove(server)
                server.conn.close()
            elif not server.busy:
                return server
        server = cls.fork()
        cls._children.append(server)
        return server

    @classmethod
    def fork(cls) -> RecordingServer:
        """A new child. rerun is not imported here for it: the child imports it (about
        0.5 s) while the session runs, and the session's process never needs it."""
        parent_end, child_end = pair()
        pid = os.fork()
        if pid == 0:  # the child
            code = 1
            try:
                parent_end.close()
                code = serve(child_end)
            finally:
                os._exit(code)
        child_end.close()
        return cls(pid, parent_end)

    @classmethod
    def _forget_in_fork(cls) -> None:
        """In a process forked from this one: the children are not its own (its copies of
        their sockets closed, so that a child sees the end when its session's process
        dies)."""
        for server in cls._children:
            with contextlib.suppress(OSError):
                server.conn.close()
        cls._children = []

    def alive(self) -> bool:
        """The child has not ended (reaped here when it has)."""
        if self.exit_status is not None:
            return False
        try:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
        except ChildProcessError:
            self.exit_status = -1
            return False
        if pid == 0:
            return True
        self.exit_status = status
        return False

    def gone(self) -> RecordingError:
        """The error of a child that went away (how it ended, once it has: a process takes
        a moment to end after its socket closes)."""
        deadline = time.monotonic() + GONE_WAIT_S
        while self.alive() and time.monotonic() < deadline:
            time.sleep(0.005)
        status = self.exit_status
        how = ""
        if status is not None and status >= 0:
            if os.WIFSIGNALED(status):
                how = f" (killed by signal {os.WTERMSIG(status)})"
            elif os.WIFEXITED(status):
                how = f" (exit status {os.WEXITSTATUS(status)})"
        return RecordingError(f"the recording process {self.pid} ended{how}")

    def send(self, kind: str, payload: Any, fds: Sequence[int] = ()) -> None:
        """Post one message (with copies of ``fds``): queued, and written as far as the
        child takes it now (:meth:`MessageSocket.post`). The ending signals wait meanwhile
        (the queue must know what was written)."""
        with self._writing(ANSWER_TIMEOUT_S):
            self.conn.post((kind, payload), fds, ANSWER_TIMEOUT_S)

    def flush(self, timeout_s: float = ANSWER_TIMEOUT_S) -> None:
        """Wait until the child has taken every message posted."""
        with self._writing(timeout_s):
            self.conn.flush(timeout_s)

    @contextlib.contextmanager
    def _writing(self, timeout_s: float) -> Iterator[None]:
        """Within the block, the ending signals wait (the queue must know what was
        written); a child that took nothing for ``timeout_s`` is stopped, and one that went
        away said so, as :class:`RecordingError`."""
        try:
            with _signals_held():
                yield
        except TimeoutError:
            self.kill()
            raise RecordingError(f"the recording process {self.pid} took nothing for "
                                 f"{timeout_s:g} s (stopped)") from None
        except OSError:
            raise self.gone() from None

    def failure(self) -> str | None:
        """A failure the child reported while making batches, if any (does not wait).
        Raises :meth:`gone` when the child ended (asked of the process, not only of the
        socket: the end of a killed process's socket is seen some time after it ended)."""
        try:
            if not self.conn.ready():
                if not self.alive():
                    raise self.gone()
                return None
            kind, message = self.conn.receive()
        except (EOFError, OSError):
            raise self.gone() from None
        return message if kind == "failed" else None

    def answer(self, timeout_s: float = ANSWER_TIMEOUT_S) -> str | None:
        """Wait for the child to take what was posted and answer: None when it did what was
        asked, else its failure."""
        self.flush(timeout_s)
        try:
            if not self.conn.wait(timeout_s):
                self.kill()
                raise RecordingError(f"the recording process {self.pid} did not answer in "
                                     f"{timeout_s:g} s (stopped)")
            kind, message = self.conn.receive()
        except (EOFError, OSError):
            raise self.gone() from None
        return None if kind == "ok" else str(message)

    def kill(self) -> None:
        with contextlib.suppress(OSError):
            os.kill(self.pid, signal.SIGKILL)
        with contextlib.suppress(ChildProcessError):
            os.waitpid(self.pid, 0)
        self.exit_status = -1


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=RecordingServer._forget_in_fork)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Within the block, the ending signals are held back by the OS (delivered after)."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def serve(conn: MessageSocket) -> int:
    """The child's loop: one recording after another, until the session's end closes (then a
    recording under way is closed with what it was sent). Returns the exit status."""
    from workbench.recording.serving import Serving

    _detach(conn.fileno())
    _without_pandas()
    import rerun  # noqa: F401  (now, while the session runs: the first recording needs it)

    serving = Serving()
    while True:
        try:
            (kind, payload), fds = conn.receive_with_fds()
        except (EOFError, OSError):
            serving.abandon()
            return 0
        answer = serving.handle(kind, payload, fds)
        if answer is not None:
            try:
                conn.send(answer)
            except OSError:
                serving.abandon()
                return 0


class _NoPandas:
    """A finder that says pandas is not installed (:func:`_without_pandas`)."""

    @staticmethod
    def find_spec(name: str, path: object = None, target: object = None) -> None:
        if name == "pandas" or name.startswith("pandas."):
            raise ModuleNotFoundError(f"No module named {name!r} (kept out of the recording "
                                      "process)", name=name)


def _without_pandas() -> None:
    """Keep pandas out of the child, unless the session's process had it already: pyarrow
    imports it the first time it converts a numpy array (to ask whether it is a
    categorical), 0.2 s of the child's start that the first recording waits for; told pandas
    is not installed, pyarrow converts without asking. Nothing a recording does needs pandas
    (tests/test_recording_forked.py compares a recording made so with one made in
    process)."""
    if "pandas" not in sys.modules:
        sys.meta_path.insert(0, _NoPandas)


def _detach(keep_fd: int) -> None:
    """The forked child's own state: Ctrl-C is the session's to handle (it closes the
    recording), SIGTERM ends it; no file of the parent held open (its serial ports, its
    recordings, a test runner's pipes), stdin, stdout and stderr to /dev/null (what goes
    wrong is said through the socket)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_SETMASK, set())
    os.closerange(3, keep_fd)
    os.closerange(keep_fd + 1, _max_fd())
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):  # the parent's terminal, or a test runner's capture, is not ours
        os.dup2(null, fd)
    if null > 2:
        os.close(null)


def _max_fd() -> int:
    try:
        return int(os.sysconf("SC_OPEN_MAX"))
    except (ValueError, OSError):  # pragma: no cover - every POSIX system has it
        return 4096
