"""Recording a session in a child process, so that the session's own thread only hands its
rows over.

In process, a recording costs the session's thread the conversion of every row (numpy work
that holds the GIL, so a thread of its own does not help) besides rerun's threads; the
session ran about 1.3x as long saved as alone. :class:`ForkedRecorder` has a child process
make the recording instead: the session's thread, every :data:`BATCH_STEPS` steps, takes its
robots' new telemetry rows out as bytes (:meth:`robot.telemetry.Telemetry.drain`) and sends
them with the new log lines down a pipe (:mod:`workbench.recording.mirror`'s messages); the
child feeds them to an ordinary :class:`~workbench.recording.recorder.SessionRecorder`
attached to a mirror of the session, on the other core. Closing sends the rest and waits until
the child has closed the file and put it in place.

The child is forked once per process, at the first recording made this way
(:class:`RecordingServer`), and makes one recording after another. It imports rerun itself,
while the session runs: the session's process never imports it (``workbench run --save``
starts as fast as without). The session opens and locks the partial file (a bad name is
refused at once) and hands its descriptor over with the ``open`` message. Forked once, not
at each recording: a fork makes the memory both processes hold copy-on-write, and a process
that already freed and reuses much memory (a benchmark, a test run) would pay a page copy for
each page it writes again (0.06-0.07x of a session's time, measured). It ignores Ctrl-C (the
session closes the recording). If the session's process dies, the child closes the recording
with every row it was sent and leaves it under its partial name (``NAME.partial.rrd``, whole,
with its footer: the file asked for stays as it was, as :mod:`workbench.recording.files`
promises of a run that died).

Which sessions (:func:`why_not_forked`): saved to a file only (no viewer), not paced to the
wall clock, every robot keeping telemetry (simulated robots); the others are recorded in
process. ``WORKBENCH_RECORDER=inline`` records every session in process, ``=forked``
insists (an error names the reason where it cannot).
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from robot.telemetry import BLOCK_ROWS
from workbench.errors import RecordingError
from workbench.recording.geometry import draws_path
from workbench.recording.mirror import NO_LAYOUT_CHANGE, Batch, Entry, RobotStart, SessionStart
from workbench.recording.wire import MessageSocket, pair

if TYPE_CHECKING:
    from protocol.handle import RobotHandle
    from workbench.session import LogEntry, Session

BATCH_STEPS = BLOCK_ROWS
"""Steps between two batches sent to the child: what is left to convert at close is at most
this many rows a robot (about 2 ms for one robot), and a batch's fixed cost on the session's
thread (a drain and a pipe write, about 0.2 ms) is paid every 41 s of session time."""

REPLY_TIMEOUT_S = 120.0
"""How long the session waits for the child to open or close a recording (closing waits up
to 5 s for rerun's sinks; a child that says nothing for this long is taken for hung)."""

GONE_WAIT_S = 2.0
"""How long an error about a child that went away waits to say how it ended."""

RECORDER_ENV = "WORKBENCH_RECORDER"
"""Environment variable: ``auto`` (the default), ``inline`` (always in process) or
``forked`` (always in a child; an error where a session cannot be)."""
CHOICES = ("auto", "inline", "forked")

_SIGNALS = {getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
            if hasattr(signal, name)}


@dataclass(frozen=True)
class OpenJob:
    """Open a recording to ``save`` (a path), with rerun's ``recording_id`` and ``name``."""

    save: str
    recording_id: str | None = None
    name: str | None = None


# ---------------------------------------------------------------------- choosing


def recorder_choice() -> str:
    """``WORKBENCH_RECORDER`` (:data:`CHOICES`), checked."""
    choice = os.environ.get(RECORDER_ENV, "auto").strip().lower() or "auto"
    if choice not in CHOICES:
        raise RecordingError(f"{RECORDER_ENV}={choice!r}: not one of {', '.join(CHOICES)}")
    return choice


def why_not_forked(session: Session, *, viewer: bool) -> str | None:
    """Why ``session`` is recorded in process, or None when a child may record it: a viewer
    watches (``viewer``), it runs on the wall clock, a robot keeps no telemetry (a robot on a
    port: it is polled every step), or this platform cannot fork."""
    if viewer:
        return "a viewer watches the session"
    if session.realtime:
        return "the session runs on the wall clock"
    for robot_id, handle in sorted(session.handles.items()):
        if handle.telemetry() is None:
            return f"robot {robot_id} keeps no telemetry (it is polled)"
    if not hasattr(os, "fork"):
        return "this platform cannot fork a process"
    return None


# ---------------------------------------------------------------------- the child


class RecordingServer:
    """The child process that makes recordings, and the parent's end of its pipe.

    :meth:`shared` gives this process's one (forked at the first call, and again when it died
    or when this process is itself a fork of the one that made it). Messages
    (:mod:`workbench.recording.wire`) are ``(kind, payload)`` pairs: ``open``
    (:class:`OpenJob`, with the partial file's descriptor), ``attach``
    (:class:`~workbench.recording.mirror.SessionStart`), ``batch``
    (:class:`~workbench.recording.mirror.Batch`), ``close`` (a last ``Batch``). The child
    says one thing per recording (:mod:`workbench.recording.serving`): ``("ok", None)`` to
    its close, or ``("failed", message)`` as soon as something went wrong, which the parent
    reads before its next message.
    """

    _shared: ClassVar[RecordingServer | None] = None

    def __init__(self, pid: int, conn: MessageSocket) -> None:
        self.pid = pid
        self.conn = conn
        self.owner = os.getpid()
        self.exit_status: int | None = None

    @classmethod
    def shared(cls) -> RecordingServer:
        server = cls._shared
        if server is None or server.owner != os.getpid() or not server.alive():
            server = cls._shared = cls.fork()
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
        """Send one message, whole (with copies of ``fds``): the ending signals wait until
        it is written (a message cut in two would garble the socket)."""
        try:
            with _signals_held():
                self.conn.send((kind, payload), fds)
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

    def answer(self, timeout_s: float = REPLY_TIMEOUT_S) -> str | None:
        """Wait for the child's answer: None when it did what was asked, else its failure."""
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


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Within the block, the ending signals are held back by the OS (delivered after)."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def serve(conn: MessageSocket) -> int:
    """The child's loop: one recording after another, until the parent's end closes (then a
    recording under way is closed with what it was sent). Returns the exit status."""
    from workbench.recording.serving import Serving

    _detach(conn.fileno())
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


def _detach(keep_fd: int) -> None:
    """The forked child's own state: Ctrl-C is the parent's to handle (the parent closes the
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


# ---------------------------------------------------------------------- the session's side


class ForkedRecorder:
    """Records one session in the child (:class:`RecordingServer`): what
    :class:`~workbench.recording.recorder.SessionRecorder` does, with the same
    ``open``/``attach``/``close``, for the sessions :func:`why_not_forked` allows."""

    def __init__(self, server: RecordingServer, target: Path, *,
                 batch_steps: int = BATCH_STEPS) -> None:
        self.server = server
        self.target = target
        self.batch_steps = batch_steps
        self.session: Session | None = None
        self._robots: set[int] = set()
        self._with_path: set[int] = set()  # robots given a path line: no state needed
        self._entries: list[Entry] = []
        self._layout: Any = None
        self._closed = False
        self.whole = False
        """True once :meth:`close` ended without an error: the file in place."""

    @classmethod
    def open(cls, *, save: Path | str, recording_id: str | None = None,
             name: str | None = None, **options: Any) -> ForkedRecorder:
        """A recorder saving to ``save``; :class:`RecordingError` when the file cannot be
        written there. The partial file is opened and locked here (so a bad name is refused
        at once) and its descriptor handed to the child, which writes it; nothing waits for
        the child (it may still be importing rerun)."""
        from workbench.recording.files import AtomicRecordingFile

        file = AtomicRecordingFile.open(Path(save))
        try:
            server = RecordingServer.shared()
            server.send("open", OpenJob(str(save), recording_id, name), fds=[file.fileno()])
        except BaseException:
            file.discard()
            raise
        file.hand_over()
        return cls(server, Path(save), **options)

    def attach(self, session: Session) -> None:
        """Record ``session`` from now on (its robots must all keep telemetry)."""
        if self.session is not None:
            raise RecordingError("this recorder already records a session")
        reason = why_not_forked(session, viewer=False)
        if reason is not None:
            raise RecordingError(f"{self.target}: cannot record this session in a child "
                                 f"process: {reason}")
        self.session = session
        self._layout = session.layout
        robots = tuple(self._start(rid, handle) for rid, handle in
                       sorted(session.handles.items()))
        log = tuple(self._entry(entry) for entry in session.log)
        self.server.send("attach", SessionStart(session.now_s, session.layout, robots, log))
        session.listeners.append(self._on_entry)
        session.call_after(self.batch_steps, self._on_due)

    def _start(self, robot_id: int, handle: RobotHandle) -> RobotStart:
        if handle.telemetry() is None:
            raise RecordingError(f"{self.target}: robot {robot_id} joined without telemetry; "
                                 f"a session with such a robot is recorded in process")
        self._robots.add(robot_id)
        return RobotStart(robot_id, handle.body(), handle.latest())

    def _entry(self, entry: LogEntry) -> Entry:
        """The line, with its robot's state when the recorder needs it: a slow command
        before the robot's first path line (the recorder starts its paths there)."""
        command = entry.command
        session = self.session
        rid = entry.robot_id
        if (entry.kind != "command" or command is None or not command.slow
                or rid in self._with_path or session is None or rid not in session.handles):
            return Entry(entry)
        if draws_path(command):
            self._with_path.add(rid)
        return Entry(entry, session.handles[rid].latest())

    def _on_entry(self, entry: LogEntry) -> None:
        if not self._closed:
            self._entries.append(self._entry(entry))

    def _on_due(self, session: Session) -> None:
        self._send("batch")
        if not self._closed:
            session.call_after(self.batch_steps, self._on_due)

    def _batch(self) -> Batch:
        """What happened since the last batch (the robots' rows taken out of their
        telemetry)."""
        session = self.session
        assert session is not None
        joined = tuple(self._start(rid, handle) for rid, handle in
                       sorted(session.handles.items()) if rid not in self._robots)
        layout: Any = NO_LAYOUT_CHANGE
        if session.layout is not self._layout:
            layout = self._layout = session.layout
        drains = []
        for rid, handle in sorted(session.handles.items()):
            telemetry = handle.telemetry()
            assert telemetry is not None
            drains.append((rid, telemetry.drain()))
        entries, self._entries = tuple(self._entries), []
        return Batch(session.now_s, layout, joined, tuple(drains), entries)

    def _send(self, kind: str) -> None:
        """Send the batch of what happened since the last (``kind`` ``batch`` or
        ``close``), after a look for a failure the child reported."""
        with self._talking():
            failure = self.server.failure()
            if failure is not None:
                raise RecordingError(failure)
            self.server.send(kind, self._batch())

    @contextlib.contextmanager
    def _talking(self) -> Iterator[None]:
        """Within the block, a failure of the child (said, or its end) stops the recording
        and is raised naming the file and where what was recorded is."""
        try:
            yield
        except RecordingError as exc:
            self._stop()
            from workbench.recording.files import partial_path

            raise RecordingError(f"{self.target}: {exc} (what was recorded is in "
                                 f"{partial_path(self.target)})") from None

    def _stop(self) -> None:
        self._closed = True
        session = self.session
        if session is not None:
            session.cancel_calls(self._on_due)
            with contextlib.suppress(ValueError):
                session.listeners.remove(self._on_entry)

    def close(self) -> None:
        """Send what is left and wait until the child has closed the file and put it in
        place. Safe to call twice. A Ctrl-C or SIGTERM meanwhile waits until the file is in
        place (then raises KeyboardInterrupt)."""
        if self._closed:
            return
        from workbench.recording.signals import deferred_interrupts

        with deferred_interrupts():
            self._stop()
            if self.session is None:
                with self._talking():
                    self.server.send("close", None)
            else:
                self._send("close")
            with self._talking():
                failure = self.server.answer()
                if failure is not None:
                    raise RecordingError(failure)
        self.whole = True

    def __enter__(self) -> ForkedRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
