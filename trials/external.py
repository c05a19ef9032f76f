"""Trials on any robot handle, one run after the other on the same robot (a serial robot, the
emulator behind a port, or a simulated robot that stays where each run leaves it): each run is
driven through ``trials.simrun.execute`` (the same program-order dispatcher as every
session), and its end pose is either the robot's true pose (the emulator's ``Y`` query, a
simulated robot) or typed in by the person who measured it, as the paper's authors did by hand.

Runs go one after the other in the robot's own time; nothing here is random (the robot is)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence

from protocol.handle import RobotHandle
from robot.commands import Cancel
from robot.errors import LocomotionError
from robot.frames import Pose
from robot.units import pose_from_user
from trials.errors import MeasurementError, TrialError
from trials.maneuvers import Maneuver
from trials.measure import end_errors, relative_end_pose
from trials.simrun import MAX_RUN_S, RunResult, execute, failed_run

Measure = Callable[[Maneuver, int], Pose]
"""measure(maneuver, run_index) -> the end pose a person measured (mm, rad, reference frame)."""
Prepare = Callable[[Maneuver, int], None]
"""prepare(maneuver, run_index): e.g. ask the person to put the robot on the start pose."""


def parse_measured_pose(text: str) -> Pose:
    """``"x_cm y_cm theta_deg"`` (spaces or commas) -> (x_mm, y_mm, theta_rad)."""
    parts = text.replace(",", " ").split()
    if len(parts) != 3:
        raise MeasurementError(
            f"expected three numbers 'x_cm y_cm theta_deg', got {text.strip()!r}")
    try:
        x, y, t = (float(p) for p in parts)
    except ValueError:
        raise MeasurementError(f"not a number in {text.strip()!r}") from None
    if not all(math.isfinite(v) for v in (x, y, t)):
        raise MeasurementError(f"not a finite number in {text.strip()!r}")
    return pose_from_user(x, y, t)


def run_external(handle: RobotHandle, maneuver: Maneuver, n: int, *, measure: Measure,
                 prepare: Prepare | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 max_s: float = MAX_RUN_S) -> list[RunResult]:
    """``n`` runs of ``maneuver`` on ``handle``'s robot (:func:`run_sequence`, run indexes
    0 .. n - 1); every run is made, a failed one recorded and the trial goes on."""
    return run_sequence(handle, [(maneuver, i) for i in range(n)], measure=measure,
                        prepare=prepare, progress=progress, max_s=max_s)


def run_sequence(handle: RobotHandle, plan: Sequence[tuple[Maneuver, int]], *,
                 measure: Measure, prepare: Prepare | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 max_s: float = MAX_RUN_S, stop_at_failure: bool = False) -> list[RunResult]:
    """The runs of ``plan`` ((maneuver, run index), in order) on ``handle``'s robot.

    When the robot reports its true pose (the emulator), the run is measured from where the
    body truly stood when the run began to where it came to rest, replayed from the start pose
    (the emulator cannot be put down again, so there is no placement error); otherwise
    ``measure`` asks for the end pose. ``seed`` of each result is None (the robot's randomness
    is its own). A run that does not come to rest within ``max_s``, or whose robot ends in
    ERROR (it refused a command, its link was lost), is recorded as failed (the robot is sent
    CANCEL, which empties its FIFO and stops it); then the next run goes on, or with
    ``stop_at_failure`` the runs end there (the failed one last).
    """
    results: list[RunResult] = []
    for done, (maneuver, i) in enumerate(plan, start=1):
        results.append(_one_run(handle, maneuver, i, measure, prepare, max_s))
        if progress:
            progress(done, len(plan))
        if stop_at_failure and not results[-1].finished:
            break
    return results


def _one_run(handle: RobotHandle, maneuver: Maneuver, i: int, measure: Measure,
             prepare: Prepare | None, max_s: float) -> RunResult:
    if prepare is not None:
        prepare(maneuver, i)
    handle.advance(handle.is_idle, max_s)
    true_start = handle.latest().true
    try:
        execute(handle, maneuver.commands, max_s)
        state = handle.latest()
        if state.error is not None:
            raise TrialError(f"the robot reported an error: {state.error}")
    except TrialError as exc:
        with contextlib.suppress(LocomotionError):  # a lost link cannot take the CANCEL
            handle.send_fast(Cancel())
        state = handle.latest()
        return failed_run(maneuver.name, i, None, str(exc), state.true or state.estimated,
                          state.estimated, math.nan)
    if true_start is not None and state.true is not None:
        end = relative_end_pose(maneuver.start_pose, true_start, state.true)
    else:
        end = measure(maneuver, i)
    x_e, y_e, t_e = end_errors(maneuver.target_pose, end)
    return RunResult(maneuver.name, i, None, x_e, y_e, t_e, end, state.estimated, math.nan)
