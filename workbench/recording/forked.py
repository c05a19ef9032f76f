"""Recording a session in a child process, so that the session's own thread only hands its
rows over.

In process, a recording costs the session's thread the conversion of every row (numpy work
that holds the GIL, so a thread of its own does not help) besides rerun's threads; the
session ran about 1.3x as long saved as alone. :class:`ForkedRecorder` has a child process
make the recording instead: the session's thread, every :data:`BATCH_STEPS` steps, takes its
robots' new telemetry rows out as bytes (:meth:`robot.telemetry.Telemetry.drain`) and sends
them with the new log lines down a socket (:mod:`workbench.recording.mirror`'s messages); the
child feeds them to an ordinary :class:`~workbench.recording.recorder.SessionRecorder`
attached to a mirror of the session, on the other core. Closing sends the rest and waits until
the child has closed the file and put it in place.

The child (:mod:`workbench.recording.server`) is forked once and makes one recording after
another; it imports rerun itself while the session runs, so the session's process never
imports it (``workbench run --save`` starts as fast as without). The session opens and locks
the partial file (a bad name is refused at once) and hands its descriptor over with the
``open`` message. If the session's process dies, the child closes the recording with every
row it was sent and leaves it under its partial name (``NAME.partial.rrd``, whole, with its
footer: the file asked for stays as it was, as :mod:`workbench.recording.files` promises of a
run that died).

Which sessions (:func:`why_not_forked`): saved to a file only (no viewer), not paced to the
wall clock, every robot keeping telemetry (simulated robots); the others are recorded in
process. ``WORKBENCH_RECORDER=inline`` records every session in process, ``=forked``
insists (an error names the reason where it cannot).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robot.telemetry import BLOCK_ROWS
from workbench.errors import RecordingError
from workbench.recording.geometry import draws_path
from workbench.recording.mirror import NO_LAYOUT_CHANGE, Batch, Entry, RobotStart, SessionStart
from workbench.recording.server import OpenJob, RecordingServer

if TYPE_CHECKING:
    from protocol.handle import RobotHandle
    from workbench.session import LogEntry, Session

BATCH_STEPS = BLOCK_ROWS
"""Steps between two batches sent to the child: what is left to convert at close is at most
this many rows a robot (about 2 ms for one robot), and a batch's fixed cost on the session's
thread (a drain and a socket write, about 0.2 ms) is paid every 41 s of session time."""

RECORDER_ENV = "WORKBENCH_RECORDER"
"""Environment variable: ``auto`` (the default), ``inline`` (always in process) or
``forked`` (always in a child; an error where a session cannot be)."""
CHOICES = ("auto", "inline", "forked")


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


def forked_recorder_for(save: Path, session: Session, *, viewer: bool,
                        name: str | None = None) -> ForkedRecorder | None:
    """A :class:`ForkedRecorder` saving ``session`` to ``save`` when ``WORKBENCH_RECORDER``
    and the session allow one (:func:`why_not_forked`), else None (record it in process);
    :class:`RecordingError` when ``WORKBENCH_RECORDER=forked`` insists where it cannot be."""
    choice = recorder_choice()
    if choice == "inline":
        return None
    reason = why_not_forked(session, viewer=viewer)
    if reason is None:
        return ForkedRecorder.open(save=save, name=name)
    if choice == "forked":
        raise RecordingError(f"{save}: cannot record this session in a child process "
                             f"({RECORDER_ENV}=forked): {reason}")
    return None


def fork_ahead() -> None:
    """Fork a recording child now, unless ``WORKBENCH_RECORDER=inline`` or one is idle
    already: a command that will likely record its session in one (``run --save`` of
    simulated robots) calls this as it starts, so that the child imports rerun while the
    command imports and builds the rest (about 0.2 s sooner than at :meth:`ForkedRecorder.
    open`; a child that ends up unused just ends with the command)."""
    if recorder_choice() != "inline" and hasattr(os, "fork"):
        RecordingServer.idle()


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
            server = RecordingServer.idle()
            server.send("open", OpenJob(str(save), recording_id, name), fds=[file.fileno()])
        except RecordingError as exc:
            file.discard()
            raise RecordingError(f"{save}: {exc}") from None
        except BaseException:
            file.discard()
            raise
        file.hand_over()
        server.busy = True  # until this recording ends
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
        with self._talking():
            robots = tuple(self._start(rid, handle) for rid, handle in
                           sorted(session.handles.items()))
            log = tuple(self._entry(entry) for entry in session.log)
            self.server.send("attach", SessionStart(session.now_s, session.layout, robots,
                                                    log))
        session.listeners.append(self._on_entry)
        session.call_after(self.batch_steps, self._on_due)

    def _start(self, robot_id: int, handle: RobotHandle) -> RobotStart:
        if handle.telemetry() is None:  # a session with one is recorded in process
            raise RecordingError(f"robot {robot_id} joined without telemetry, which a "
                                 "recording in a child process cannot follow")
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
            if self.server.alive():  # drop the recording there too, if it has not already
                with contextlib.suppress(RecordingError):
                    self.server.send("abandon", None)
            self.server.busy = False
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
        self.server.busy = False
        self.whole = True

    def __enter__(self) -> ForkedRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
