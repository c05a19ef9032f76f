"""A robot reduced to its FIFO, on the in-memory line, for the protocol's fault tests."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from protocol.dialect import DIALECTS, PAPER, Dialect
from protocol.faults import FaultRates, MemoryLine
from protocol.link import LinkConfig, MasterLink
from protocol.servant import RobotServant
from robot import commands as c
from robot.errors import FifoFull, WrongMode
from robot.executive import PoseReport
from robot.frames import Pose, compose, to_frame, wrap_angle
from robot.status import Status, status_word


class FifoRobot:
    """A robot reduced to its FIFO and modes: accepts slow commands (capacity 8), carries out
    one every three polls and records it, so the test sees what was carried out and in which
    order. Fast commands act as the executive's do: LOGOFF, MANUAL/AUTO, HOLD/START (a held
    robot does not drain its FIFO), CANCEL (empties it: ``cancelled`` keeps what was lost),
    manual moves only in MANUAL; ``fast`` records every fast command carried out. It also
    drives, ideally: each command carried out puts it exactly where that command ends by the
    executive's rules (GO at its exit point, STOP at its frame's origin, GOREL as GO with the
    frame relative to the previous path frame, SPIN turning on the spot), so that GET and
    GGET report a pose a master can check (protocol/course.py)."""

    def __init__(self, capacity: int = 8, work_polls: int = 3) -> None:
        self.capacity = capacity
        self.work_polls = work_polls
        self.fifo: deque[c.Command] = deque()
        self.accepted = 0
        self.done: list[c.Command] = []
        self.fast: list[c.Command] = []
        self.cancelled: list[c.Command] = []
        self.logged_on = False
        self.manual = False
        self.hold = False
        self._busy = 0
        self.pose: Pose = (0.0, 0.0, 0.0)
        self.frame: Pose = (0.0, 0.0, 0.0)

    def submit(self, cmd: c.Command) -> PoseReport | None:
        if isinstance(cmd, c.Logon):
            self.logged_on = True
            self.fast.append(cmd)
            return None
        if not self.logged_on:
            raise WrongMode(f"{cmd.mnemonic}: not logged on")
        if cmd.slow:
            if len(self.fifo) >= self.capacity:
                raise FifoFull("FIFO full")
            self.fifo.append(cmd)
            self.accepted += 1
            return None
        if isinstance(cmd, c.ManualMove) and not self.manual:
            raise WrongMode(f"manual move {cmd.direction}: in AUTO")
        self._fast(cmd)
        self.fast.append(cmd)
        return None

    def _fast(self, cmd: c.Command) -> None:
        match cmd:
            case c.Logoff():
                self.logged_on = False
            case c.Manual() | c.Auto():
                self.manual = isinstance(cmd, c.Manual)
            case c.Hold() | c.Start():
                self.hold = isinstance(cmd, c.Hold)
            case c.Cancel():
                self.cancelled += self.fifo
                self.fifo.clear()
                self.hold = False

    def tick(self) -> None:
        if self.fifo and not self.hold:
            self._busy += 1
            if self._busy >= self.work_polls:
                self._busy = 0
                self.done.append(self.fifo.popleft())
                self._drive(self.done[-1])

    def _drive(self, cmd: c.Command) -> None:
        match cmd:
            case c.Go() | c.GoRel():
                here = (cmd.x_mm, cmd.y_mm, cmd.theta_rad)
                self.frame = compose(self.frame, here) if isinstance(cmd, c.GoRel) else here
                self.pose = compose(self.frame, (cmd.exit_mm, 0.0, 0.0))
            case c.Stop():
                self.frame = self.pose = (cmd.x_mm, cmd.y_mm, cmd.theta_rad)
            case c.Spin():
                self.pose = (self.pose[0], self.pose[1], self.pose[2] + cmd.theta_rad)

    def report(self, code: str) -> PoseReport:
        x, y, theta = self.pose if code == "N" else to_frame(self.frame, self.pose)
        return PoseReport(x, y, wrap_angle(theta), self.status())

    def fifo_room(self) -> int:
        return self.capacity - len(self.fifo)

    def status(self) -> int:
        flags = Status.LOGON if self.logged_on else Status(0)
        if self.manual:
            flags |= Status.MANUAL
        if self.hold:
            flags |= Status.HOLD
        if not self.fifo:
            flags |= Status.IDLE
        return status_word(flags, self.accepted)

    def is_logged_on(self) -> bool:
        return self.logged_on

    def truth(self) -> None:
        return None


BOTH = pytest.mark.parametrize("dialect", DIALECTS.values(), ids=DIALECTS)
"""Run a test in each dialect."""


def fifo_line(seed: int, rates: FaultRates, dialect: Dialect = PAPER
              ) -> tuple[FifoRobot, RobotServant, MemoryLine]:
    robot = FifoRobot()
    servant = RobotServant(robot, truth=False, dialect=dialect)

    def poll(data: bytes) -> bytes:
        out = servant.poll(data)
        robot.tick()
        return out

    return robot, servant, MemoryLine(poll, np.random.default_rng(seed), rates)


def master(line: MemoryLine, dialect: Dialect = PAPER, **config: float) -> MasterLink:
    return MasterLink(line.name, LinkConfig(dialect=dialect, **config),  # type: ignore[arg-type]
                      port=line, clock=line.clock, sleep=line.sleep)  # type: ignore[arg-type]
