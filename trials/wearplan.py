"""How far one robot's wheels roll in a trial, for the wear model (``robot.wear``): the
distance of one run of each maneuver, and the metres rolled before each run of a trial that
drives its maneuvers in turn, as one robot would (the paper's 30 runs of each maneuver, one
maneuver after the other, on one robot whose rubber rings wear as it goes)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from robot.profile import RobotProfile
from robot.wear import WearForecast, driven_before, forecast

if TYPE_CHECKING:
    from trials.maneuvers import Maneuver


def maneuver_metres(maneuver: Maneuver, profile: RobotProfile) -> float:
    """Metres a wheel rolls in one run of ``maneuver`` (any maneuver, not only the trials'
    own: the mean of the two wheels' travel of the error-free robot of ``profile``'s
    geometry and motion; a run with errors rolls within a fraction of a percent of it).
    Not cached: :func:`run_metres` caches the trials' maneuvers by name."""
    from protocol.in_process import SimHandle
    from robot.sim import SimRobot
    from trials.simrun import execute

    nominal = profile.error_free()
    robot = SimRobot(nominal, np.random.default_rng(0), maneuver.start_pose,
                     rest_row_period_s=0.0)
    execute(SimHandle(1, robot), maneuver.commands)
    assert robot.telemetry is not None
    cols = robot.telemetry.columns()
    g = nominal.geometry
    left = np.abs(np.asarray(cols["pulses_left"], np.float64)).sum() * g.mm_per_pulse_left
    right = np.abs(np.asarray(cols["pulses_right"], np.float64)).sum() * g.mm_per_pulse_right
    return float(0.5 * (left + right) / 1000.0)


@functools.cache
def _run_metres(name: str, profile: RobotProfile) -> float:
    from trials.maneuvers import load_maneuver

    return maneuver_metres(load_maneuver(name), profile)


def run_metres(name: str, profile: RobotProfile) -> float:
    """Metres a wheel rolls in one run of maneuver ``name`` (:func:`maneuver_metres`). The
    cache holds one run per maneuver and error-free robot: the measurement model, which
    does not move the robot, is left out of its key (a fit tries many)."""
    from robot.profile import Measurement

    return _run_metres(name, dataclasses.replace(profile.error_free(),
                                                 measurement=Measurement(0.0, 0.0)))


def trial_driven(profile: RobotProfile, maneuvers: Sequence[str], n: int
                 ) -> dict[str, tuple[float, float]]:
    """For each maneuver of a trial of ``n`` runs of each, in turn: (metres rolled before its
    first run, metres per run). Run i of maneuver M starts at ``before + i * per_run``."""
    per_run = [run_metres(name, profile) for name in maneuvers]
    before = driven_before(per_run, n)
    return {name: (b[0], m) for name, b, m in zip(maneuvers, before, per_run, strict=True)}


def trial_forecast(profile: RobotProfile, maneuvers: Sequence[str], n: int) -> WearForecast:
    """``robot.wear.forecast`` of a trial of ``n`` runs of each of ``maneuvers`` in turn."""
    return forecast(profile.errors, n, [run_metres(name, profile) for name in maneuvers])
