"""Trials on a robot behind a serial port: one run at a time through a workbench session,
the end pose read from the emulator's true-pose query or typed by the person who measured it."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from robot.commands import Command
    from robot.frames import Pose
    from workbench.session import Session


class SessionDriver:
    """A robot in a workbench session, as the trials' RunDriver (robot ``robot_id``; the
    maneuver programs talk to robot 1, which is mapped to it)."""

    def __init__(self, session: Session, robot_id: int) -> None:
        self.session = session
        self.robot_id = robot_id

    def execute(self, commands: Iterable[tuple[int, Command]]) -> None:
        self.session.execute((self.robot_id, c) for _, c in commands)

    def true_pose(self) -> Pose | None:
        self.session.wait_idle([self.robot_id])
        return self.session.handle(self.robot_id).latest().true

    def estimated_pose(self) -> Pose:
        return self.session.handle(self.robot_id).latest().estimated


def _ask(question: str) -> str:
    """Ask on stderr, read one line from stdin (stdout stays for the table or the JSON)."""
    from trials.errors import MeasurementError

    sys.stderr.write(f"{question}: ")
    sys.stderr.flush()
    line = sys.stdin.readline()
    if not line:
        raise MeasurementError("no answer: stdin ended while asking for a measurement")
    return line.strip()


def run_serial(spec_text: str, names: tuple[str, ...], n: int, profile: str, seed: int,
               progress: Callable[[str], Any] | None) -> list[Any]:
    """Every run of ``names`` on the serial robot of ``spec_text`` (``N=serial:URL``);
    ``progress(name)`` makes a progress callback per maneuver, or None for none."""
    from trials.errors import MeasurementError
    from trials.external import parse_measured_pose, run_external
    from trials.maneuvers import load_maneuver
    from workbench.runner import make_session, parse_robot_spec

    rid, _ = parse_robot_spec(spec_text)
    session = make_session([spec_text], profile=profile, seed=seed)
    driver = SessionDriver(session, rid)
    asked: set[int] = set()

    def prepare(m: Any, i: int) -> None:
        if driver.true_pose() is None:
            asked.add(i)
            _ask(f"{m.name} run {i + 1}/{n}: put robot {rid} on the start pose "
                 f"({m.start_pose[0] / 10:g} cm, {m.start_pose[1] / 10:g} cm, "
                 f"{math.degrees(m.start_pose[2]):g} deg), then press Enter")

    def measure(m: Any, i: int) -> Pose:
        while True:
            text = _ask(f"{m.name} run {i + 1}/{n}: measured end pose 'x_cm y_cm theta_deg'")
            try:
                return parse_measured_pose(text)
            except MeasurementError as exc:  # ask again
                sys.stderr.write(f"  {exc}\n")

    runs: list[Any] = []
    try:
        for name in names:
            bar = progress(name) if progress else None
            runs += run_external(driver, load_maneuver(name), n, measure=measure,
                                 prepare=prepare, progress=bar)
    finally:
        session.close()
    return runs
