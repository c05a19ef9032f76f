"""The odometry calibration of ``workbench calibrate umbmark``: the test, the derivation, the
calibrated profile, and (on a simulated robot) the test again with the corrected odometry.

The calibrated profile corrects what the robot *believes* (``[geometry]``: the mm per pulse of
each wheel and the wheelbase its odometry and controller use) and declares what its body *is*
in ``[plant]`` (the true geometry before the ``[errors]``, copied from the profile it was
calibrated from), so the true plant stays exactly what it was: the same floats, the same
error model, the same random draws (docs/calibration.md, "The calibrated profile").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from robot.profile import Measurement, PlantGeometry, RobotProfile
from robot.sonar import Obstacles
from robot.units import mm_to_cm
from trials.umbmark.model import Derivation, corrected_geometry, derive, true_factors
from trials.umbmark.runs import SquareTest, run_simulated_tests
from trials.umbmark.table2 import CellChange, table2_change

Step = Callable[[str], None]
"""step(what): called as each part of a calibration begins (for a progress line)."""


def derive_from(test: SquareTest, profile: RobotProfile) -> Derivation:
    """The derivation from a test's centres of gravity on a robot that believes
    ``profile``'s wheelbase."""
    return derive(test.cg("cw"), test.cg("ccw"), test.side_mm, profile.geometry.wheelbase_mm)


def calibrated_profile(profile: RobotProfile, d: Derivation) -> RobotProfile:
    """``profile`` with its odometry constants corrected by ``d`` and its true body declared
    (``[plant]``: the body it had, so the truth does not move). It has no ``[fit]`` record:
    its error model is the one ``profile`` was fitted with, but the robot with the new
    odometry was fitted to nothing (a trial of it is not the fit's residuals); the file's
    header names the fit instead."""
    geometry = corrected_geometry(profile.geometry, d)
    body = profile.true_geometry
    return dataclasses.replace(
        profile, name=f"{profile.name}-umbmark", geometry=geometry, fit=None,
        plant=None if body == PlantGeometry.of(geometry) else body,
        description=f"{profile.name} with its odometry calibrated by UMBmark "
                    f"(E_d {d.e_d:.6f}, E_b {d.e_b:.6f}); the same body and error model.")


HALF_NORMAL_MEAN = math.sqrt(2.0 / math.pi)
"""The mean of |N(0, 1)|: the random slips' mean, kept by :func:`systematic_twin`."""


def systematic_twin(profile: RobotProfile) -> RobotProfile:
    """The robot with its random error parts off (placement, the run-to-run diameter
    mismatch and scale, the reading of the end pose) and its fixed parts kept (wear, the
    scale error, the diameter mismatch, the wheelbase error, whole pulses). The random slips
    only ever act one way (half-normal: lost speeding up, gained braking, lost per period),
    so their means are systematic: the twin slips by those means every time (the
    acceleration slip's mean added to ``slip_per_accel_s2``, the per-period slip's mean as
    a smaller scale). Its return errors are the robot's systematic errors alone: E_max,syst
    without the noise of n runs."""
    e = profile.errors
    slip_mean = e.slip_sigma * HALF_NORMAL_MEAN
    twin = dataclasses.replace(
        e, placement_sigma_mm=0.0, placement_sigma_deg=0.0, diameter_mismatch_sigma=0.0,
        scale_sigma=0.0, slip_per_accel_s2=e.slip_per_accel_s2
        + e.slip_accel_sigma_s2 * HALF_NORMAL_MEAN, slip_accel_sigma_s2=0.0, slip_sigma=0.0,
        scale_error=(1.0 + e.scale_error) * (1.0 - slip_mean) - 1.0)
    return dataclasses.replace(profile, errors=twin, measurement=Measurement(0.0, 0.0))


@dataclass(frozen=True)
class Calibration:
    """Everything one calibration found.

    ``profile``: the robot as given; ``calibrated``: the profile written; ``before``: the
    test; ``derivation``: what it found; ``after``: the test again with the corrected
    odometry (simulated robots; None for a robot this process cannot reprogram);
    ``truth``: (E_d, E_b) of a simulated robot's body; ``systematic``: the systematic twins'
    tests before and after (simulated); ``table2``: Table 2's cells before and after
    (simulated, unless skipped); ``seed``: None for a robot behind a port."""

    profile: RobotProfile
    calibrated: RobotProfile
    before: SquareTest
    derivation: Derivation
    after: SquareTest | None = None
    truth: tuple[float, float] | None = None
    systematic: tuple[SquareTest, SquareTest] | None = None
    table2: list[CellChange] | None = None
    seed: int | None = None

    @property
    def side_cm(self) -> float:
        return mm_to_cm(self.before.side_mm)

    @property
    def n(self) -> int:
        return self.before.n


def calibrate_simulated(profile: RobotProfile, side_cm: float, n: int, seed: int, *,
                        obstacles: Obstacles | None = None, table2_runs: int = 30,
                        engine: str = "auto", step: Step | None = None) -> Calibration:
    """The whole calibration on simulated robots of ``profile``: the test (seeded ``seed``)
    with its systematic twin, the derivation and the calibrated profile, the test again on
    it (other draws, the same states of wear: ``run_simulated``'s ``streams_from``) with its
    twin, and Table 2 before and after (``table2_runs`` runs of each maneuver, 0 to skip).
    ``engine``: as ``trials.umbmark.runs.run_simulated_tests``."""
    say = step or (lambda _what: None)
    say("the test")
    before, twin_before = run_simulated_tests(
        [(profile, 0), (systematic_twin(profile), 0)], side_cm, n, seed, obstacles=obstacles,
        engine=engine)
    d = derive_from(before, profile)
    calibrated = calibrated_profile(profile, d)
    say("the test again, calibrated")
    after, twin_after = run_simulated_tests(
        [(calibrated, 2 * n), (systematic_twin(calibrated), 0)], side_cm, n, seed,
        obstacles=obstacles, engine=engine)
    table2 = None
    if table2_runs:
        say("Table 2 before and after")
        table2 = table2_change(profile, calibrated, table2_runs, seed, engine=engine)
    return Calibration(profile, calibrated, before, d, after, true_factors(profile),
                       (twin_before, twin_after), table2, seed)


def calibrate_measured(profile: RobotProfile, before: SquareTest) -> Calibration:
    """The calibration from a test on a robot this process does not simulate: the
    derivation and the calibrated profile (its constants for the robot's firmware)."""
    d = derive_from(before, profile)
    return Calibration(profile, calibrated_profile(profile, d), before, d)
