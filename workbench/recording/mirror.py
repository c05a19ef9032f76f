"""What a recording made in another process sees of a session: the messages that carry it,
and the session they rebuild there.

A session whose recording is made in a child process (:mod:`workbench.recording.forked`)
tells the child what a :class:`~workbench.recording.recorder.SessionRecorder` asks of a
session: at the start a :class:`SessionStart` (the layout, every robot as a
:class:`RobotStart`, the log so far), then every so many steps a :class:`Batch` (the robots'
telemetry rows since the last one as :class:`~robot.telemetry.TelemetryDrain`, the log
lines, the robots that joined, a new layout). The child applies them to a
:class:`MirrorSession`, to which an ordinary ``SessionRecorder`` is attached: the very
recorder of a session recorded in process, so both make the same recording.

Every message is picklable (frozen dataclasses of numbers, bytes, the workbench's own
dataclasses).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robot.telemetry import Telemetry, TelemetryDrain

if TYPE_CHECKING:
    from protocol.handle import Body, RobotState
    from workbench.session import LogEntry

NO_LAYOUT_CHANGE = "unchanged"
"""A batch's ``layout`` when the session's layout is the one sent before."""


@dataclass(frozen=True)
class RobotStart:
    """One robot as the recording first sees it: its id, body (None: not known), whether it
    keeps telemetry (only robots that do are recorded in another process) and its state."""

    robot_id: int
    body: Body | None
    state: RobotState


@dataclass(frozen=True)
class Entry:
    """A log line and, for a slow command, the state of its robot when it was logged (the
    recorder starts a robot's reference paths at its estimated pose then)."""

    entry: LogEntry
    state: RobotState | None = None


@dataclass(frozen=True)
class SessionStart:
    """The session when the recorder is attached: ``now_s``, its layout, its robots and the
    log lines it keeps."""

    now_s: float
    layout: Any
    robots: tuple[RobotStart, ...]
    log: tuple[Entry, ...]


@dataclass(frozen=True)
class Batch:
    """What happened since the last message: the session's time, its layout (or
    :data:`NO_LAYOUT_CHANGE`), the robots that joined, each robot's telemetry rows, the log
    lines (in order)."""

    now_s: float
    layout: Any = NO_LAYOUT_CHANGE
    joined: tuple[RobotStart, ...] = ()
    drains: tuple[tuple[int, TelemetryDrain], ...] = ()
    entries: tuple[Entry, ...] = ()


class MirrorHandle:
    """A robot as the mirror knows it: the telemetry fed by drains, its body, and its state
    as last told (a robot's state matters to the recorder only where it looks at it)."""

    def __init__(self, start: RobotStart) -> None:
        self.robot_id = start.robot_id
        self._body = start.body
        self.state = start.state
        self._telemetry = Telemetry()

    def telemetry(self) -> Telemetry:
        return self._telemetry

    def body(self) -> Body | None:
        return self._body

    def latest(self) -> RobotState:
        return self.state


@dataclass
class MirrorSession:
    """The part of a :class:`~workbench.session.Session` a recorder uses, rebuilt from
    messages: never live, and its "steps" are the batches (each calls the hooks that
    :meth:`call_after` asked for: a recorder not watched live sends a batch then)."""

    now_s: float = 0.0
    layout: Any = None
    realtime: bool = False
    handles: dict[int, MirrorHandle] = field(default_factory=dict)
    log: list[LogEntry] = field(default_factory=list)
    listeners: list[Callable[[LogEntry], None]] = field(default_factory=list)
    step_hooks: list[Callable[[MirrorSession], None]] = field(default_factory=list)
    _due: list[Callable[[MirrorSession], None]] = field(default_factory=list)

    @classmethod
    def of(cls, start: SessionStart) -> MirrorSession:
        """The mirror of the session ``start`` describes (before the recorder attaches)."""
        mirror = cls(now_s=start.now_s, layout=start.layout)
        for robot in start.robots:
            mirror.handles[robot.robot_id] = MirrorHandle(robot)
        mirror.log = [line.entry for line in start.log]
        return mirror

    def call_after(self, steps: int, hook: Callable[[MirrorSession], None]) -> None:
        self._due.append(hook)

    def cancel_calls(self, hook: Callable[[MirrorSession], None]) -> None:
        self._due = [due for due in self._due if due != hook]

    def apply(self, batch: Batch, *, step: bool = True) -> None:
        """What ``batch`` tells, in the order it happened: robots joined, telemetry, log
        lines (each told to the listeners with its robot's state then); then (``step``) the
        hooks due: a batch of the recording. (The last batch is not a step: closing the
        recorder sends it, in one flush rather than two.)"""
        self.now_s = batch.now_s
        if not (isinstance(batch.layout, str) and batch.layout == NO_LAYOUT_CHANGE):
            self.layout = batch.layout
        for robot in batch.joined:
            self.handles[robot.robot_id] = MirrorHandle(robot)
        for robot_id, drain in batch.drains:
            self.handles[robot_id].telemetry().absorb(drain)
        for line in batch.entries:
            handle = self.handles.get(line.entry.robot_id)
            if handle is not None and line.state is not None:
                handle.state = line.state
            for listener in list(self.listeners):
                listener(line.entry)
        if not step:
            return
        due, self._due = self._due, []
        for hook in due:
            hook(self)
        for hook in list(self.step_hooks):
            hook(self)
