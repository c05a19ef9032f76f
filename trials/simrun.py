"""One simulated run of a maneuver: put the robot down at the start pose (with the profile's
placement error), carry out the program's command stream in program order, wait for rest, and
measure the true end pose against the target."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from protocol.dispatch import Stuck, drive
from protocol.handle import RobotHandle, RobotState
from protocol.in_process import SimHandle
from robot.commands import Command
from robot.frames import Pose
from robot.profile import RobotProfile
from robot.sim import SimRobot
from robot.sonar import Obstacles
from trials.errors import TrialError
from trials.maneuvers import Maneuver
from trials.measure import end_errors, measured_end_pose, relative_end_pose
from trials.seeds import run_rng

MAX_RUN_S = 120.0
"""Simulated seconds a run may take before it counts as stuck."""

TRACE_COLUMNS = ("time_s", "true_x_mm", "true_y_mm", "true_theta_rad", "est_x_mm",
                 "est_y_mm", "cmd_left_mm_s", "cmd_right_mm_s")
"""Telemetry columns kept from recorded runs (for plots and the Rerun recording)."""


@dataclass(frozen=True)
class RunResult:
    """One run: errors in cm and degrees, poses in mm and radians, ``trace`` (recorded runs
    only) a dict of the :data:`TRACE_COLUMNS` arrays, one value per 10 ms tick. The errors
    are those of ``measured_end`` (the end pose measured from where the body was truly put
    down, ``trials.measure.relative_end_pose``, plus the profile's ``[measurement]``
    reading errors, trials.measure.measured_end_pose); ``true_end`` is where the body truly
    stopped. ``measured_end`` None: measured as ``true_end`` (runs on serial robots).
    ``seed``: the trial's seed, None for a run this process did not simulate (its randomness
    is the robot's own). ``failure``: why the run could not finish (its errors are then NaN,
    ``true_end`` is where the body stood when it was given up, or the last known estimate),
    None for a finished run. ``contact``: where the body first hit an obstacle (mm, the
    maneuver's frame), None when it hit none; a run that hit one failed (the robot stopped in
    ERROR, ``failure`` its message)."""

    @property
    def finished(self) -> bool:
        """The run came to rest and was measured."""
        return self.failure is None

    maneuver: str
    run: int
    seed: int | None
    x_e_cm: float
    y_e_cm: float
    theta_e_deg: float
    true_end: Pose
    estimated_end: Pose
    time_s: float
    trace: dict[str, np.ndarray] | None = None
    measured_end: Pose | None = None
    failure: str | None = None
    contact: tuple[float, float] | None = None

    @property
    def collided(self) -> bool:
        """The body hit an obstacle during the run."""
        return self.contact is not None


def execute(handle: RobotHandle, commands: Iterable[tuple[int, Command]],
            max_s: float = MAX_RUN_S) -> None:
    """Carry out a command stream on one robot (simulated or serial) in program order
    (``protocol.dispatch.drive``: the rule of every session), then wait for rest. Raises
    TrialError when the robot does not come to rest within ``max_s``."""
    try:
        drive(handle, commands, max_s)
    except Stuck:
        raise TrialError(_not_at_rest(handle.latest(), max_s)) from None


def _not_at_rest(state: RobotState, max_s: float) -> str:
    where = state.true if state.true is not None else state.estimated
    return not_at_rest_message(where, int(state.flags), max_s)


def not_at_rest_message(where: Pose, flags: int, max_s: float) -> str:
    """What a run that did not come to rest within ``max_s`` reports: where the body stands
    (``where``, mm, the maneuver's frame) and the status ``flags`` then."""
    from robot.status import status_names
    from robot.units import mm_to_cm

    x, y, _ = where
    return (f"the robot did not come to rest within {max_s:g} s: it stands at "
            f"({mm_to_cm(x):.1f}, {mm_to_cm(y):.1f}) cm in the maneuver's frame, status "
            f"{' '.join(status_names(flags))}")


def run_sim(profile: RobotProfile, maneuver: Maneuver, seed: int, run_index: int,
            record: bool = False, obstacles: Obstacles | None = None,
            max_s: float | None = None, driven_m: float = 0.0, stream: int | None = None
            ) -> RunResult:
    """Run ``maneuver`` once on a simulated robot; the run's randomness comes from
    (seed, maneuver, run index); ``driven_m``: metres the robot's wheels rolled before
    (wheel wear, ``trials.wearplan``). ``stream``: the index of the run's random stream when
    it is not ``run_index`` (another set of draws for a robot in the same state of wear).
    The end pose is measured relative to the start marks
    (:func:`trials.measure.relative_end_pose`: where the body was truly put down), then
    read with the profile's ``[measurement]`` errors.
    A run not at rest within ``max_s`` simulated seconds (default :data:`MAX_RUN_S`) is
    returned as failed (``failure`` says where it stands and why), not raised."""
    rng = run_rng(seed, maneuver.name, run_index if stream is None else stream)
    robot = SimRobot(profile, rng, maneuver.start_pose, driven_m=driven_m, record=record,
                     obstacles=obstacles)
    failure = None
    try:
        execute(SimHandle(1, robot), maneuver.commands, MAX_RUN_S if max_s is None else max_s)
    except TrialError as exc:  # recorded as a failed run: the trial goes on
        failure = str(exc)
    if failure is None and robot.executive.error_message is not None:  # a collision
        failure = robot.executive.error_message
    trace = None
    if record and robot.telemetry is not None:
        cols = robot.telemetry.columns()
        trace = {k: np.asarray(cols[k], dtype=np.float64) for k in TRACE_COLUMNS}
    hit = robot.first_contact
    contact = None if hit is None else (hit.x_mm, hit.y_mm)
    if failure is not None:
        return failed_run(maneuver.name, run_index, seed, failure, robot.true_pose,
                          robot.estimated_pose, robot.time_s, trace, contact)
    relative = relative_end_pose(maneuver.start_pose, robot.placed_pose, robot.true_pose)
    measured = measured_end_pose(relative, profile.measurement, robot.rng,  # after the run,
                                 maneuver.start_pose, maneuver.target_pose)
    # from a child stream: the robot's draws are not shifted
    x_e, y_e, t_e = end_errors(maneuver.target_pose, measured)
    return RunResult(maneuver.name, run_index, seed, x_e, y_e, t_e, robot.true_pose,
                     robot.estimated_pose, robot.time_s, trace, measured)


def failed_run(maneuver: str, run_index: int, seed: int | None, reason: str, where: Pose,
               estimated: Pose, time_s: float,
               trace: dict[str, np.ndarray] | None = None,
               contact: tuple[float, float] | None = None) -> RunResult:
    """The result of a run that could not finish: NaN errors, ``reason`` as its failure
    (``contact``: where the body hit an obstacle, if it did)."""
    nan = float("nan")
    return RunResult(maneuver, run_index, seed, nan, nan, nan, where, estimated, time_s,
                     trace, None, reason, contact)
