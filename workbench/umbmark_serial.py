"""``workbench calibrate umbmark --robot N=serial:URL``: the UMBmark test on the robot behind a
port, one run after the other in real time (``trials.umbmark.runs.run_on_handle``, the one
program-order dispatcher). The emulator answers the true-pose query ``Y`` and is measured by
it; on any other robot the person is asked on stderr, before each run, to put the robot on the
start marks and, after it, to type the measured return position."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from workbench.trial_serial import _ask  # the operator is asked as a serial trial asks

if TYPE_CHECKING:
    from robot.frames import Pose
    from trials.maneuvers import Maneuver
    from trials.umbmark.runs import SquareTest


def _label(m: Maneuver, i: int, n: int) -> str:
    word = "clockwise" if m.name.endswith("-cw") else "counter-clockwise"
    return f"umbmark run {i + 1}/{2 * n} ({word} {i // 2 + 1} of {n})"


def run_serial_test(spec_text: str, profile: str, side_cm: float, n: int, seed: int,
                    dialect: str = "paper") -> SquareTest:
    """The test on the serial robot of ``spec_text`` (``N=serial:URL``) over the wire
    ``dialect``; ``profile`` is what its odometry believes (its speeds bound how long a run
    may take). Only the ``checked`` dialect carries the emulator's true pose (``Y``); in
    ``paper`` every robot is measured by hand."""
    from robot.commands import GGet
    from robot.profile import load_profile
    from trials.errors import MeasurementError
    from trials.umbmark.runs import parse_return_position, run_on_handle, time_limit_s
    from workbench.runner import make_session, parse_robot_spec

    rid, _ = parse_robot_spec(spec_text)
    limit = time_limit_s(load_profile(profile), side_cm)
    session = make_session([spec_text], profile=profile, seed=seed, record=False,
                           dialect=dialect)
    handle = session.handle(rid)

    def prepare(m: Maneuver, i: int) -> None:
        handle.advance(handle.is_idle, limit)
        handle.send_fast(GGet())  # a robot out of reach says so before anyone is asked to act
        if handle.latest().true is None:
            _ask(f"{_label(m, i, n)}: put robot {rid} on the start marks (0, 0) heading "
                 "along x, then press Enter")

    def measure(m: Maneuver, i: int) -> Pose:
        while True:
            text = _ask(f"{_label(m, i, n)}: measured return position 'x_cm y_cm' from the "
                        "start marks (x along the start heading, y to its left)")
            try:
                return parse_return_position(text, side_cm)
            except MeasurementError as exc:  # ask again
                sys.stderr.write(f"  {exc}\n")

    def progress(done: int, total: int) -> None:
        sys.stderr.write(f"workbench: umbmark run {done}/{total} back\n")

    try:
        return run_on_handle(handle, side_cm, n, measure=measure, prepare=prepare,
                             progress=progress, max_s=limit)
    finally:
        session.close()
