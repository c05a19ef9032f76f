"""A robot behind a serial port (or any pyserial URL): the robot handle
(:class:`protocol.handle.RobotHandle`) over one :class:`protocol.link.MasterLink`.

A worker thread per robot owns the link, so a slow or dead port never stalls the session or
the other robots: it carries out fast commands handed to it by :meth:`SerialRobot.send_fast`
(the caller waits for that one answer), feeds the robot's FIFO from the outbox as room
appears (:class:`protocol.feeder.Feeder`: asks for the room, sends RUN batches, verifies by the
accepted-command count, never loses or doubles a command), and polls the pose with GGET at
``poll_hz`` (GET every ``path_every`` polls) for display. When the robot is seen idle it reads
the full-precision true and estimated pose with the emulator's Y query, when the robot has one.
After a link fault the robot is ERROR with the fault's message (what failed, which port). A
queued command the robot refuses (CAN) is reported as ERROR with the reason; it and the
commands behind it wait on the PC until a LOGON is accepted, as with an in-process robot.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from typing import TYPE_CHECKING

from protocol.errors import LinkFault, NotSupported, ProtocolError
from protocol.feeder import Feeder
from protocol.handle import NAN_POSE, Body, RobotHandle, RobotState
from protocol.link import LinkConfig, MasterLink, RobotStatus
from robot import commands as c
from robot.commands import Command
from robot.errors import CommandRefused
from robot.frames import Pose
from robot.status import PoseReport, Status

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from robot.sonar import Obstacles
    from robot.telemetry import Telemetry

STILL_S = 0.2
"""Seconds the polled pose must stay unchanged for the robot to count as at rest."""


class SerialRobot:
    """One robot on one port. Build with :meth:`open` (opens the port) or from a link."""

    kind = "serial"
    paced = True

    def __init__(self, robot_id: int, link: MasterLink, *, poll_hz: float = 10.0,
                 path_every: int = 5, max_batch: int = 16, feed_period_s: float = 0.01,
                 answer_timeout_s: float = 30.0) -> None:
        if poll_hz <= 0 or path_every < 1 or feed_period_s <= 0:
            raise ValueError("poll_hz, path_every and feed_period_s must be positive")
        self.robot_id = robot_id
        self.link = link
        self.poll_hz = poll_hz
        self.path_every = path_every
        self.feed_period_s = feed_period_s
        self.answer_timeout_s = answer_timeout_s
        self.feeder = Feeder(link, max_batch=max_batch)
        self._outbox = self.feeder.outbox  # appended here, popped by the worker only
        self._requests: queue.SimpleQueue[tuple[Command, Future[PoseReport | None]]] = (
            queue.SimpleQueue())
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._estimated: Pose = NAN_POSE
        self._path: Pose = NAN_POSE
        self._refusal: str | None = None  # why the robot refused the first queued command
        self._still_since = math.inf  # when the polled pose last changed (monotonic s)
        self._true: Pose | None = None
        self._status = 0
        self._error: str | None = None
        self._fault: Exception | None = None
        self._changes = 0  # deliveries and fast commands so far
        self._status_after = -1  # value of _changes when the last status word was read
        self._idle = False
        self._truth = True  # until the robot shows it has no Y query
        self._precise_at = -1  # value of _changes when the Y query last gave the poses
        self.polls = 0
        self._thread = threading.Thread(target=self._run, name=f"robot-{robot_id}-link",
                                        daemon=True)
        self._thread.start()

    @classmethod
    def open(cls, robot_id: int, url: str, config: LinkConfig | None = None, *,
             poll_hz: float = 10.0, feed_period_s: float = 0.01) -> SerialRobot:
        """Open ``url`` (device path or pyserial URL); raises protocol.errors.PortError."""
        return cls(robot_id, MasterLink(url, config), poll_hz=poll_hz,
                   feed_period_s=feed_period_s)

    # ------------------------------------------------------------------ handle interface

    def send_fast(self, command: Command) -> PoseReport | None:
        """Carry out a fast command now (waits for this one exchange, bounded by the link's
        timeouts; CANCEL first drops what waits on the PC). Raises the robot's refusal
        (robot.errors.CommandRefused) or the LinkFault that put the robot in ERROR."""
        self._raise_fault()
        future: Future[PoseReport | None] = Future()
        self._requests.put((command, future))
        try:
            return future.result(timeout=self.answer_timeout_s)
        except FutureTimeout:
            raise LinkFault("no-reply", self.link.url,
                            f"{command.mnemonic}: no answer within "
                            f"{self.answer_timeout_s:g} s") from None

    def queue_slow(self, command: Command) -> None:
        """Append a slow command to the outbox; the worker feeds it to the robot's FIFO."""
        self._raise_fault()
        with self._lock:  # with the worker's idle check: never idle with a command queued
            self._idle = False
            self._outbox.append(command)

    def pending(self) -> int:
        """Slow commands not yet confirmed in the robot's FIFO."""
        return len(self._outbox)

    def service(self, now_s: float) -> None:
        """Nothing to do here: the worker thread runs the link. Never blocks."""

    def advance(self, until: Callable[[], bool], max_s: float) -> bool:
        """Wait (real time: the robot moves by itself) until ``until()`` holds, at most
        ``max_s`` seconds."""
        deadline = time.monotonic() + max_s
        while not until():
            if time.monotonic() >= deadline:
                return until()
            self._stop.wait(self.feed_period_s)
        return True

    def is_idle(self) -> bool:
        """Outbox empty, every command confirmed, and a status word read since the last one
        says IDLE; also True once the robot is in ERROR (nothing more will happen)."""
        with self._lock:
            if self._error is not None:
                return True
            if self._refusal is not None:
                return self._at_rest_locked()
            return self._idle and not self._outbox

    def at_rest(self) -> bool:
        """The polled pose has not changed for :data:`STILL_S` (or the robot reports IDLE)."""
        with self._lock:
            return self._at_rest_locked()

    def _at_rest_locked(self) -> bool:
        if self._idle and not self._outbox:
            return True
        return time.monotonic() - self._still_since >= STILL_S

    def latest(self) -> RobotState:
        """The last known state (estimated pose, path pose, status, true pose from the
        emulator, error message)."""
        with self._lock:
            error = self._error or self._refusal
            status = self._status | (int(Status.ERROR) if error else 0)
            return RobotState(robot_id=self.robot_id, kind=self.kind,
                              estimated=self._estimated, path=self._path,
                              status_word=status, true=self._true, error=error,
                              pending=len(self._outbox))

    def telemetry(self) -> Telemetry | None:
        """None: the recorder polls :meth:`latest` instead."""
        return None

    def body(self) -> Body | None:
        """Not known to the master."""
        return None

    def see(self, obstacles: Obstacles | None) -> None:
        """A real robot sees the real room: nothing to do."""

    def twin(self, profile: RobotProfile, seed: int, now_s: float) -> RobotHandle:
        """A new simulated robot where this one believes it stands, in its modes."""
        from protocol.in_process import sim_twin

        return sim_twin(self.robot_id, self.latest(), profile, seed, now_s)

    def close(self) -> None:
        """Stop the worker and close the port."""
        self._stop.set()
        self._thread.join(timeout=10.0)
        self.link.close()

    # ------------------------------------------------------------------ worker

    def _raise_fault(self) -> None:
        if self._fault is not None:
            raise self._fault

    def _run(self) -> None:
        next_poll = time.monotonic()
        next_feed = next_poll
        try:
            while not self._stop.is_set():
                self._serve_requests()
                now = time.monotonic()
                if ((self._outbox or self.feeder.unsettled) and now >= next_feed
                        and self._refusal is None):
                    delivered = self._feed()
                    next_feed = now + (0.0 if delivered and self._outbox
                                       else self.feed_period_s)
                if now >= next_poll:
                    self._poll()
                    next_poll = max(next_poll + 1.0 / self.poll_hz, now)
                self._check_idle()
                self._stop.wait(min(self.feed_period_s, max(0.0, next_poll - time.monotonic())))
        except (ProtocolError, CommandRefused) as exc:
            self._fail(exc)
        except Exception as exc:  # a bug must not kill the link silently: report it as ERROR
            self._fail(ProtocolError(f"{self.link.url}: link worker failed: "
                                     f"{type(exc).__name__}: {exc}"))

    def _feed(self) -> int:
        """One delivery from the outbox; a refusal by the robot is noted, not fatal."""
        known = self.feeder.known
        try:
            delivered = self.feeder.step(refresh=known is None or known.room == 0)
        except CommandRefused as exc:
            with self._lock:
                self._refusal = (f"robot {self.robot_id} refused queued "
                                 f"{self._outbox[0].mnemonic}: {exc}; {len(self._outbox)} "
                                 "command(s) wait on the PC")
            return 0
        if delivered:
            self._changed()
        if self.feeder.known is not None:
            self._note_status(self.feeder.known)
        return delivered

    def _fail(self, exc: Exception) -> None:
        with self._lock:
            self._error = str(exc)
            self._fault = exc
            self._true = None  # where the body is now, nobody can tell
        while True:
            try:
                _, future = self._requests.get_nowait()
            except queue.Empty:
                break
            future.set_exception(exc)

    def _changed(self) -> None:
        with self._lock:
            self._changes += 1
            self._idle = False
            self._true = None  # read again (Y) when the robot is next seen idle

    def _serve_requests(self) -> None:
        while True:
            try:
                command, future = self._requests.get_nowait()
            except queue.Empty:
                return
            if isinstance(command, c.Cancel):
                self.feeder.discard()
            try:
                report = self.link.command(command)
            except CommandRefused as exc:
                future.set_exception(exc)
                continue
            except ProtocolError as exc:
                future.set_exception(exc)
                raise
            if report is not None:
                self._note_report(report, frame="path" if command.mnemonic == "GET" else "ref")
            else:
                self._changed()
            if isinstance(command, c.Logon):
                with self._lock:
                    self._refusal = None  # LOGON acknowledges a refusal; feeding goes on
            future.set_result(report)

    def _note_status(self, state: RobotStatus) -> None:
        with self._lock:
            self._status = state.status
            self._status_after = self._changes

    def _note_report(self, report: PoseReport, frame: str) -> None:
        with self._lock:
            pose = (report.x_mm, report.y_mm, report.theta_rad)
            if frame == "ref" and pose != self._estimated:
                self._still_since = time.monotonic()
            if frame == "path":
                self._path = pose
            elif self._precise_at != self._changes:  # keep Y's full precision while at rest
                self._estimated = pose
            self._status = report.status_word
            self._status_after = self._changes

    def _poll(self) -> None:
        """GGET (and GET every ``path_every`` polls). A poll whose exchange fails is missed
        and tried next period; ``link.patience.limit`` failures in a row end the link."""
        self.polls += 1
        self._read_pose("reference")
        if self.polls % self.path_every == 1 or self.path_every == 1:
            self._read_pose("path")

    def _read_pose(self, frame: str) -> bool:
        """GGET (``reference``) or GET (``path``) through the link's patience, noted; False
        when the read was missed (noise: the next period tries again)."""
        report = self.link.patience.read(lambda: self.link.pose(frame))
        if report is None:
            return False
        self._note_report(report, "ref" if frame == "reference" else "path")
        return True

    def _check_idle(self) -> None:
        with self._lock:
            ready = (not self._idle and not self._outbox and not self.feeder.unsettled
                     and self._status_after == self._changes
                     and bool(self._status & Status.IDLE))
        if not ready:
            return
        # Both poses read again after the IDLE word: the last poll's GGET may have come
        # before the motion ended and only its GET after (then the estimate is stale). A
        # missed read (noise) leaves the robot not yet idle: the next period tries again.
        if not (self._read_pose("reference") and self._read_pose("path")):
            return
        true: Pose | None = None
        estimated = None
        if self._truth:
            try:
                true, estimated, status = self.link.truth()
            except NotSupported:
                self._truth = False
        with self._lock:
            if estimated is not None:
                self._estimated = estimated
                self._status = status
                self._precise_at = self._changes
            self._true = true
            if self._status & Status.IDLE and not self._outbox:
                self._idle = True
