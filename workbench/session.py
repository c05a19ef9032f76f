"""A session: the robots of one workbench run, the clock, the command log, and the execution
of command streams in program order through :class:`protocol.dispatch.Dispatcher` (the rule
lives there: a fast command waits for *its* robot's earlier slow commands, so LOGON 1 ...
LOGON 2 ... programs move both robots at once).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from protocol.dispatch import Dispatcher
from protocol.handle import RobotHandle, RobotState
from robot.commands import Command, Get, GGet, Logon
from robot.errors import CommandRefused
from robot.status import PoseReport, status_names, unpack_status_word
from robot.units import pose_text
from workbench.errors import WorkbenchError


class UnknownRobot(WorkbenchError):
    """A command names a robot that is not in the session."""


class SessionTimeout(WorkbenchError):
    """The robots did not finish within the session's time limit."""


@dataclass(frozen=True, slots=True)
class LogEntry:
    """One line of the command log: when, which robot, what (a command, reply or error)."""

    time_s: float
    robot_id: int
    kind: str  # "command", "reply", "error", "status"
    text: str
    command: Command | None = None  # the command itself, for kinds "command" and "reply"
    report: PoseReport | None = None  # the robot's answer, for kind "reply" (GET, GGET)


LOG_KEPT = 1000
"""Command-log lines a session keeps (the newest; listeners see every line as it is made):
a program that polls GET for an hour must not fill the memory with its log."""

Listener = Callable[[LogEntry], None]
StepHook = Callable[["Session"], None]


class Session:
    """Robots by id, one clock, and a log of every command and reply.

    ``realtime`` paces the clock to the wall clock (needed when any robot is real or behind a
    port); otherwise simulated time runs as fast as the machine allows. A paced clock is
    honest: when the work of a step (or a blocking exchange with a robot on a port) took
    longer than the step, the clock jumps to the wall clock's time rather than falling behind
    it for good. ``log`` keeps the newest :data:`LOG_KEPT` lines. ``clock`` (seconds, only
    differences matter) and ``sleep`` are the wall clock a paced session follows.
    """

    def __init__(self, handles: dict[int, RobotHandle], *, period_s: float = 0.01,
                 realtime: bool = False, max_s: float = 3600.0, layout: Any = None,
                 factory: Callable[[int], RobotHandle] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.handles = dict(handles)
        self.clock = clock
        self.sleep = sleep
        self.factory = factory  # makes a robot a command names that is not yet in the session
        self.layout = layout  # a workbench.layout Layout, or None for open floor
        self.period_s = period_s
        self.realtime = realtime
        self.max_s = max_s
        self.now_s = 0.0
        self.log: deque[LogEntry] = deque(maxlen=LOG_KEPT)
        self.listeners: list[Listener] = []
        self.step_hooks: list[StepHook] = []  # called after every step (e.g. a recorder)
        self.steps = 0
        """Steps taken (:meth:`step`)."""
        self._due: list[tuple[int, StepHook]] = []  # (step, hook) of call_after, by step
        self._next_due = math.inf  # the step of the first of them
        self._wall0 = clock()

    # ------------------------------------------------------------------ log

    def note(self, robot_id: int, kind: str, text: str, command: Command | None = None,
             report: PoseReport | None = None) -> None:
        """Add a line to the command log and tell the listeners."""
        entry = LogEntry(self.now_s, robot_id, kind, text, command, report)
        self.log.append(entry)
        for listener in self.listeners:
            listener(entry)

    # ------------------------------------------------------------------ time

    def step(self) -> None:
        """Advance the clock by one period and let every robot catch up."""
        self.now_s += self.period_s
        if self.realtime:
            delay = self._wall0 + self.now_s - self.clock()
            if delay > 0:
                self.sleep(delay)
            elif delay < -self.period_s:  # behind the wall clock: catch up at once
                self.now_s += self.period_s * math.floor(-delay / self.period_s)
        if self.now_s > self.max_s + 1e-9:
            raise SessionTimeout(
                f"the robots were still busy after {self.max_s:g} s of session time "
                "(a program that never ENDs runs until stopped; --max-s sets the limit)")
        for handle in self.handles.values():
            handle.service(self.now_s)
        for hook in self.step_hooks:
            hook(self)
        self.steps += 1
        if self.steps >= self._next_due:
            self._call_due()

    def call_after(self, steps: int, hook: StepHook) -> None:
        """Call ``hook(session)`` once, after ``steps`` more steps (at least one): for a hook
        that has nothing to do at most steps (a recorder sending a batch every so many), a
        step hook's call costs more than the step's count (0.15 us a step, 4% of a simulated
        robot's step)."""
        self._due.append((self.steps + max(steps, 1), hook))
        self._due.sort(key=lambda due: due[0])
        self._next_due = self._due[0][0]

    def cancel_calls(self, hook: StepHook) -> None:
        """Forget the calls of ``hook`` that :meth:`call_after` asked for."""
        self._due = [due for due in self._due if due[1] != hook]
        self._next_due = self._due[0][0] if self._due else math.inf

    def _call_due(self) -> None:
        while self._due and self._due[0][0] <= self.steps:
            _, hook = self._due.pop(0)
            self._next_due = self._due[0][0] if self._due else math.inf
            hook(self)

    def resync_clock(self) -> None:
        """Re-anchor realtime pacing so that ``now_s`` is the present wall-clock instant: after
        a pause (the console's SIMULATION mode freezes the real session), or for a session that
        starts at a later ``now_s``. Without it a paced session would rush to catch up."""
        self._wall0 = self.clock() - self.now_s

    def wait_idle(self, robot_ids: Iterable[int] | None = None) -> None:
        """Advance time until the given robots (default: all) are idle."""
        ids = list(self.handles) if robot_ids is None else list(robot_ids)
        while not all(self.handles[i].is_idle() for i in ids):
            self.step()

    # ------------------------------------------------------------------ commands

    def handle(self, robot_id: int, command: Command | None = None) -> RobotHandle:
        """The robot with this id, or :class:`UnknownRobot`. In a session that simulates
        every robot it is told of (a ``factory``), a LOGON of a robot not yet in it adds it;
        any other command naming such a robot (``HOLD 9``) is refused, so that a typing
        slip does not add a robot the person never logged on."""
        try:
            return self.handles[robot_id]
        except KeyError:
            pass
        if self.factory is not None and isinstance(command, Logon):
            self.handles[robot_id] = handle = self.factory(robot_id)
            handle.service(self.now_s)
            return handle
        known = ", ".join(str(i) for i in sorted(self.handles)) or "none"
        what = f"{command.mnemonic} {robot_id}: " if command is not None else ""
        fix = (f"LOGON {robot_id} first" if self.factory is not None
               else f"add it with --robot {robot_id}=sim or --robot {robot_id}=serial:URL")
        raise UnknownRobot(f"{what}robot {robot_id} is not in this session (robots: {known});"
                           f" {fix}")

    def issue(self, robot_id: int, command: Command) -> PoseReport | None:
        """Hand one command to its robot now, logged: a slow one to the outbox, a fast one
        acts (GET/GGET return the report). Program order is the caller's (a dispatcher's)."""
        handle = self.handle(robot_id, command)
        self.note(robot_id, "command", describe(command), command)
        if command.slow:
            handle.queue_slow(command)
            return None
        try:
            report = handle.send_fast(command)
        except CommandRefused as exc:
            self.note(robot_id, "error", str(exc))
            raise
        if report is not None and isinstance(command, Get | GGet):
            self.note(robot_id, "reply", describe_report(command, report), command, report)
        return report

    def dispatcher(self, stream: Iterable[tuple[int, Command]]) -> Dispatcher:
        """A dispatcher issuing ``stream`` to this session's robots in program order."""
        return Dispatcher(stream, self.handles.get, self.issue)

    def send(self, robot_id: int, command: Command, *, in_program: bool = True
             ) -> PoseReport | None:
        """Send one command. In a program it first waits its turn (program order); typed at
        the console it acts at once."""
        if not in_program:
            return self.issue(robot_id, command)
        reports: list[PoseReport] = []
        dispatcher = Dispatcher([(robot_id, command)], self.handles.get, self.issue,
                                on_report=lambda _rid, report: reports.append(report))
        while not dispatcher.pump():
            self.step()
        return reports[0] if reports else None

    def execute(self, stream: Iterable[tuple[int, Command]]) -> None:
        """Carry out a stream of (robot id, command) in program order, then wait until every
        robot is idle."""
        dispatcher = self.dispatcher(stream)
        while not dispatcher.pump():
            self.step()
        self.wait_idle()

    def states(self) -> dict[int, RobotState]:
        """Every robot's latest state."""
        return {i: h.latest() for i, h in sorted(self.handles.items())}

    def close(self) -> None:
        """Release every robot's link."""
        for handle in self.handles.values():
            handle.close()

    def add_robot(self, robot_id: int, handle: RobotHandle) -> None:
        """Add a robot to the session (the console's LOGON of a robot not yet known)."""
        if robot_id in self.handles:
            raise WorkbenchError(f"robot {robot_id} is already in the session")
        self.handles[robot_id] = handle


def describe(command: Command) -> str:
    """A command as the language writes it (cm, degrees, mm/s), for logs."""
    return command.spec.describe(command)


def describe_report(command: Command, report: PoseReport) -> str:
    """A GET/GGET reply in cm and degrees with the status flags."""
    flags, count = unpack_status_word(report.status_word)
    pose = (report.x_mm, report.y_mm, report.theta_rad)
    return (f"{command.mnemonic}: {pose_text(pose)} "
            f"status={' '.join(status_names(flags))} accepted={count}")
