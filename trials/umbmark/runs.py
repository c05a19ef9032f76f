"""The UMBmark test: n runs of the square each way, clockwise first and then alternating, on
one robot, and their return position errors.

On a simulated robot the runs are the trials' simulated runs (``trials.simrun.run_sim``: the
robot put down anew at the start with the profile's placement error, each run's randomness
from (seed, ``umbmark-cw`` or ``umbmark-ccw``, run index), the end pose measured with the
profile's ``[measurement]``); the wheels wear on from run to run as on one robot, by the
metres they rolled in the test's earlier runs (:func:`driven_plan`, ``robot.wear``). On any
other robot handle (a serial robot, the emulator) the runs go one after the other through the
one program-order dispatcher (``trials.external.run_sequence``), measured by the emulator's
true pose or typed in by the person who measured the return position.

The return position error of a run is its measured end position minus the end position its
odometry reports, in the start's frame (``trials.umbmark.model``)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from protocol.handle import RobotHandle
from robot.errors import LocomotionError
from robot.frames import Pose
from robot.profile import RobotProfile
from robot.sonar import Obstacles
from robot.units import cm_to_mm
from trials.errors import CalibrationError, TrialError
from trials.external import Measure, Prepare, run_sequence
from trials.maneuvers import Maneuver
from trials.simrun import MAX_RUN_S, RunResult, run_sim
from trials.umbmark.model import centre_of_gravity, e_max_syst, spread_mm
from trials.umbmark.square import DIRECTIONS, square_maneuver

MIN_RUNS = 2
"""Runs each way the test needs at least: a centre of gravity and a spread need two."""
WORDS = {"cw": "clockwise", "ccw": "counter-clockwise"}


def check_runs(n: int) -> int:
    """``n`` if it is a number of runs each way the test takes, else CalibrationError."""
    if n < MIN_RUNS:
        raise CalibrationError(f"--n {n}: UMBmark needs at least {MIN_RUNS} runs each way "
                               "(a centre of gravity and a spread of the return points)")
    return n


def run_plan(side_cm: float, n: int) -> list[tuple[Maneuver, int]]:
    """The test's runs in order: (maneuver, run index), clockwise and counter-clockwise in
    turn, clockwise first, run indexes 0 .. 2n - 1 (the runs the robot drove before)."""
    return [(square_maneuver(side_cm, DIRECTIONS[k % 2]), k) for k in range(2 * check_runs(n))]


@functools.cache
def square_metres(profile: RobotProfile, side_cm: float) -> float:
    """Metres a wheel rolls in one run of the square (both directions roll alike; the
    mean of the two, ``trials.wearplan.maneuver_metres``)."""
    from trials.wearplan import maneuver_metres

    nominal = profile.error_free()
    return 0.5 * sum(maneuver_metres(square_maneuver(side_cm, d), nominal) for d in DIRECTIONS)


def driven_plan(profile: RobotProfile, side_cm: float, n: int) -> list[float]:
    """Metres the wheels rolled before each run of the test (in :func:`run_plan`'s order),
    on one robot that starts the test with the wheels its profile has."""
    metres = square_metres(profile, side_cm)
    return [k * metres for k in range(2 * check_runs(n))]


def time_limit_s(profile: RobotProfile, side_cm: float) -> float:
    """Seconds a run of the square may take before it counts as not come back: the trials'
    limit plus the four sides at the slowest speed."""
    return MAX_RUN_S + 4 * cm_to_mm(side_cm) / profile.motion.speed_min_mm_s


@dataclass(frozen=True)
class SquareRun:
    """One run of the square: ``direction`` (``cw``, ``ccw``), ``run`` its index in the
    robot's sequence of runs, ``eps_mm`` the return position error (x, y), and the end poses
    (mm, rad, start frame): ``measured_end``, ``estimated_end`` (the odometry's), ``true_end``
    (None where nobody knows it: a position typed by hand)."""

    direction: str
    run: int
    eps_mm: tuple[float, float]
    measured_end: Pose
    estimated_end: Pose
    true_end: Pose | None


@dataclass(frozen=True)
class SquareTest:
    """The outcome of one UMBmark test: the square's side, every run in order, and how the
    return positions were measured (for the report)."""

    side_mm: float
    runs: tuple[SquareRun, ...]
    measured_by: str

    def of(self, direction: str) -> list[SquareRun]:
        """The runs of one direction, in order."""
        return [r for r in self.runs if r.direction == direction]

    @property
    def n(self) -> int:
        """Runs each way."""
        return len(self.of(DIRECTIONS[0]))

    def eps(self, direction: str) -> np.ndarray:
        """(k, 2) return errors (mm) of one direction's runs."""
        return np.array([r.eps_mm for r in self.of(direction)], dtype=np.float64).reshape(-1, 2)

    def cg(self, direction: str) -> tuple[float, float]:
        """The centre of gravity of one direction's return errors (mm)."""
        return centre_of_gravity(self.eps(direction))

    def r_cg(self, direction: str) -> float:
        """Its distance from the origin (mm)."""
        return math.hypot(*self.cg(direction))

    def spread(self, direction: str) -> float:
        """The non-systematic spread of one direction's return points (mm)."""
        return spread_mm(self.eps(direction))

    @property
    def e_max_syst(self) -> float:
        """max(r_cg,cw, r_cg,ccw), mm."""
        return e_max_syst(self.cg("cw"), self.cg("ccw"))


def square_test(results: Sequence[RunResult], side_cm: float, n: int, measured_by: str,
                truth: bool) -> SquareTest:
    """The test of these runs (in order); ``truth``: their ``true_end`` is the true pose (a
    simulated robot, the emulator), not a typed measurement. Raises CalibrationError naming
    the first run that did not come back (blocked, stuck, its link lost)."""
    runs = []
    count = {d: 0 for d in DIRECTIONS}
    for r in results:
        direction = r.maneuver.removeprefix("umbmark-")
        count[direction] += 1
        if not r.finished:
            raise CalibrationError(
                f"{WORDS[direction]} run {count[direction]} of {n} did not come back: "
                f"{r.failure}")
        measured = r.measured_end if r.measured_end is not None else r.true_end
        est = r.estimated_end
        runs.append(SquareRun(direction, r.run, (measured[0] - est[0], measured[1] - est[1]),
                              measured, est, r.true_end if truth else None))
    return SquareTest(cm_to_mm(side_cm), tuple(runs), measured_by)


def run_simulated(profile: RobotProfile, side_cm: float, n: int, seed: int, *,
                  streams_from: int = 0, obstacles: Obstacles | None = None,
                  engine: str = "auto") -> SquareTest:
    """The test on simulated robots of ``profile`` (see the module), seeded ``seed``. Run k
    draws from the random stream ``streams_from + k`` of its direction: the test after a
    calibration takes other draws (``streams_from = 2n``) for a robot in the same states of
    wear (before run k its wheels rolled k squares, in both tests)."""
    return run_simulated_tests([(profile, streams_from)], side_cm, n, seed,
                               obstacles=obstacles, engine=engine)[0]


def run_simulated_tests(tests: Sequence[tuple[RobotProfile, int]], side_cm: float, n: int,
                        seed: int, *, obstacles: Obstacles | None = None,
                        engine: str = "auto") -> list[SquareTest]:
    """Several tests (profile, streams_from) of :func:`run_simulated` at once: on the
    lockstep kernel, all in one fleet, where it covers them (no sonar, that is no
    ``obstacles``) and, under ``engine`` "auto", there are at least
    ``trials.lockstep_runs.LOCKSTEP_FROM`` runs; else on scalar robots, one after the other
    (``engine`` "scalar"; "batch" forces the kernel, a TrialError with obstacles). The runs
    are the same on both engines."""
    from trials.lockstep_runs import ENGINES, LOCKSTEP_FROM, FleetRun, run_fleet

    if engine not in ENGINES:
        raise TrialError(f"--engine {engine}: must be one of {', '.join(ENGINES)}")
    if engine == "batch" and obstacles is not None:
        raise TrialError("the batch engine cannot run the square in a layout: the kernel has "
                         "no sonar; use the scalar engine")
    plan = run_plan(side_cm, n)
    limit = max(time_limit_s(p, side_cm) for p, _ in tests)
    runs = [FleetRun(p, m, seed, i, start + i, driven)
            for p, start in tests
            for (m, i), driven in zip(plan, driven_plan(p, side_cm, n), strict=True)]
    kernel = obstacles is None and (engine == "batch" or (
        engine == "auto" and len(runs) >= LOCKSTEP_FROM))
    if kernel:
        results = run_fleet(runs, limit)
    else:
        results = [run_sim(r.profile, r.maneuver, seed, r.run_index, obstacles=obstacles,
                           max_s=limit, driven_m=r.driven_m, stream=r.stream) for r in runs]
    how = "simulated: the true end pose with the profile's [measurement] reading errors"
    size = len(plan)
    return [square_test(results[k * size:(k + 1) * size], side_cm, n, how, truth=True)
            for k in range(len(tests))]


def run_on_handle(handle: RobotHandle, side_cm: float, n: int, *, measure: Measure,
                  prepare: Prepare | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  max_s: float = MAX_RUN_S + 4 * cm_to_mm(3000.0) / 200.0) -> SquareTest:
    """The test on ``handle``'s robot, one run after the other: measured by its true pose
    where it reports one (the emulator), else by ``measure`` (the person types the return
    position). The runs stop at the first that does not come back (CalibrationError)."""
    typed: list[int] = []
    at: list[int] = []

    def measured(m: Maneuver, i: int) -> Pose:
        typed.append(i)
        return measure(m, i)

    def prepared(m: Maneuver, i: int) -> None:
        at.append(i)
        if prepare is not None:
            prepare(m, i)

    plan = run_plan(side_cm, n)
    try:
        results = run_sequence(handle, plan, measure=measured, prepare=prepared,
                               progress=progress, max_s=max_s, stop_at_failure=True)
    except LocomotionError as exc:  # the link lost, no answer from the operator, ...
        k = at[-1] if at else 0
        raise CalibrationError(f"{WORDS[DIRECTIONS[k % 2]]} run {k // 2 + 1} of {n} (run "
                               f"{k + 1} of {2 * n}): {exc}") from None
    how = ("typed by hand: the return position measured from the start marks" if typed
           else "the robot's true pose (the emulator's Y query)")
    return square_test(results, side_cm, n, how, truth=not typed)


def parse_return_position(text: str, side_cm: float) -> Pose:
    """A return position as a person types it: ``x_cm y_cm`` or ``x_cm y_cm theta_deg``
    (spaces or commas) in the start's frame (x along the start heading, y to its left, from
    the start marks) -> (x_mm, y_mm, theta_rad; NaN when no heading was typed). Refused
    (MeasurementError, saying why) unless it is two or three finite numbers of a robot that
    came back: within one side of the start."""
    from robot.units import pose_from_user
    from trials.errors import MeasurementError

    shown = text.strip()
    parts = text.replace(",", " ").split()
    if len(parts) not in (2, 3):
        raise MeasurementError(f"expected 'x_cm y_cm' (or 'x_cm y_cm theta_deg'), got "
                               f"{shown!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise MeasurementError(f"not a number in {shown!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise MeasurementError(f"not a finite number in {shown!r}")
    if math.hypot(values[0], values[1]) > side_cm:
        raise MeasurementError(
            f"{shown!r} is {math.hypot(values[0], values[1]):g} cm from the start, farther "
            f"than the square's side ({side_cm:g} cm): a robot that came back stands nearer; "
            "type centimetres from the start marks")
    x, y, t = pose_from_user(values[0], values[1], values[2] if len(values) == 3 else 0.0)
    return (x, y, t if len(values) == 3 else math.nan)
