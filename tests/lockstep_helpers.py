"""Run the same command streams on scalar SimRobots (the reference, through
``trials.simrun.execute``) and on one lockstep fleet, and compare them tick by tick."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from protocol.dispatch import OUTBOX_HIGH_WATER
from protocol.in_process import SimHandle
from robot import commands as c
from robot.commands import Command
from robot.lockstep import Lockstep, compile_program
from robot.profile import RobotProfile
from robot.sim import SimRobot
from robot.telemetry import COLUMNS, INDEX
from trials.errors import TrialError
from trials.simrun import execute

D = math.radians
MM_TOL = 1e-6
RAD_TOL = 1e-9
EXACT = ("time_s", "pulses_left", "pulses_right", "status", "active_seq", "fifo_depth")
"""Columns that must agree exactly (a pulse more is a real divergence)."""
ANGLES = ("true_theta_rad", "est_theta_rad", "path_theta_rad")


@dataclasses.dataclass
class ScalarRun:
    robot: SimRobot
    failed: bool


def scalar_runs(profiles: Sequence[RobotProfile], streams: Sequence[Sequence[Command]],
                seeds: Sequence[int], starts: Sequence[tuple[float, float, float]],
                driven_m: Sequence[float], max_s: float) -> list[ScalarRun]:
    """One SimRobot per stream, carried through it by the scalar path."""
    out = []
    for profile, stream, seed, start, d in zip(profiles, streams, seeds, starts, driven_m,
                                               strict=True):
        robot = SimRobot(profile, np.random.default_rng(seed), start, driven_m=d)
        try:
            execute(SimHandle(1, robot), [(1, cmd) for cmd in stream], max_s)
            failed = False
        except TrialError:
            failed = True
        out.append(ScalarRun(robot, failed))
    return out


def fleet_run(profiles: Sequence[RobotProfile], streams: Sequence[Sequence[Command]],
              seeds: Sequence[int], starts: Sequence[tuple[float, float, float]],
              driven_m: Sequence[float], max_s: float):
    """The same streams on one lockstep fleet, every robot's telemetry kept."""
    fleet = Lockstep(list(profiles), [compile_program(s) for s in streams],
                     [np.random.default_rng(s) for s in seeds], np.array(starts, float),
                     np.array(driven_m, float), max_s=max_s, issue_ahead=OUTBOX_HIGH_WATER,
                     telemetry=range(len(streams)))
    return fleet.run()


def assert_same_telemetry(scalar: np.ndarray, batch: np.ndarray, what: str,
                          whole_pulses: bool = True) -> None:
    """Row for row: the discrete columns exactly (the pulses too when ``whole_pulses``),
    mm within MM_TOL, radians within RAD_TOL, NaN (no target) and inf (no echo) in the
    same places."""
    assert scalar.shape == batch.shape, f"{what}: {scalar.shape} rows vs {batch.shape}"
    for name in COLUMNS:
        a, b = scalar[:, INDEX[name]], batch[:, INDEX[name]]
        assert np.array_equal(np.isnan(a), np.isnan(b)), f"{what}: {name} NaN"
        assert np.array_equal(np.isinf(a), np.isinf(b)), f"{what}: {name} inf"
        ok = np.isfinite(a)
        if name in EXACT and (whole_pulses or not name.startswith("pulses")):
            assert np.array_equal(a[ok], b[ok]), f"{what}: {name} differs"
        else:
            tol = RAD_TOL if name in ANGLES else MM_TOL
            worst = float(np.max(np.abs(a[ok] - b[ok]), initial=0.0))
            assert worst <= tol, f"{what}: {name} differs by {worst}"


def assert_same_runs(profiles: Sequence[RobotProfile], streams: Sequence[Sequence[Command]],
                     seeds: Sequence[int], starts: Sequence[tuple[float, float, float]],
                     driven_m: Sequence[float] | None = None, max_s: float = 30.0) -> None:
    """Every stream ends alike on both paths (pose within tolerance, same time, same
    failure) with the same telemetry tick by tick."""
    driven_m = driven_m if driven_m is not None else [0.0] * len(streams)
    ref = scalar_runs(profiles, streams, seeds, starts, driven_m, max_s)
    out = fleet_run(profiles, streams, seeds, starts, driven_m, max_s)
    for i, run in enumerate(ref):
        what = f"robot {i}: {[cmd.mnemonic for cmd in streams[i]]}"
        assert bool(out.failed[i]) == run.failed, what
        assert_same_telemetry(run.robot.telemetry.table(), out.telemetry[i], what,
                              profiles[i].errors.pulse_quantization)
        if run.failed:
            assert out.failed_flags[i] == int(run.robot.executive.flags), what
        assert out.time_s[i] == run.robot.time_s, what
        for got, want in ((out.true_end[i], run.robot.true_pose),
                          (out.estimated_end[i], run.robot.estimated_pose)):
            assert np.max(np.abs(got[:2] - np.array(want[:2]))) <= MM_TOL, what
            assert abs(got[2] - want[2]) <= RAD_TOL, what


def logged_on(*commands: Command) -> list[Command]:
    """A stream that logs on first."""
    return [c.Logon(), *commands]
