"""The UMBmark test on robots the calibration does not simulate: any robot handle, measured by
its true pose or by the return positions a person types; a robot that does not come back."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from protocol.handle import RobotState
from protocol.in_process import SimHandle
from robot.profile import load_profile
from robot.sim import SimRobot
from robot.sonar import Obstacles
from trials.errors import CalibrationError, MeasurementError
from trials.umbmark.calibration import calibrate_measured
from trials.umbmark.model import square_return
from trials.umbmark.runs import parse_return_position, run_on_handle


class BlindSimHandle(SimHandle):
    """A simulated robot whose master is not told the true pose (as a real robot's is not)."""

    def latest(self) -> RobotState:
        return dataclasses.replace(super().latest(), true=None)


def staying(profile: str = "paper", obstacles: Obstacles | None = None) -> SimRobot:
    """One robot that stays where each run leaves it, like a robot behind a port."""
    return SimRobot(load_profile(profile), np.random.default_rng(4), (0.0, 0.0, 0.0),
                    obstacles=obstacles, record=False)


def test_a_robot_that_reports_its_true_pose_is_measured_by_it_run_after_run():
    robot = staying()
    test = run_on_handle(SimHandle(1, robot), 100.0, 2,
                         measure=lambda *_: pytest.fail("must not ask"))
    assert [(r.direction, r.run) for r in test.runs] == [("cw", 0), ("ccw", 1), ("cw", 2),
                                                        ("ccw", 3)]
    assert test.measured_by.startswith("the robot's true pose")
    for r in test.runs:
        assert r.true_end is not None
        assert r.eps_mm == pytest.approx((r.true_end[0] - r.estimated_end[0],
                                          r.true_end[1] - r.estimated_end[1]))
    # x_ccw - x_cw = 4 L beta, beta of the sign of the paper robot's diameter mismatch
    # (the right wheel the larger: curving left, beta > 0)
    sign = math.copysign(1.0, load_profile("paper").errors.diameter_mismatch)
    assert sign * (test.cg("ccw")[0] - test.cg("cw")[0]) > 10.0


def test_typed_return_positions_are_the_measurement_and_the_calibration_follows_them():
    side_cm, alpha, beta = 100.0, 0.02, 0.03
    cw = square_return(alpha, beta, 1000.0, -1)
    ccw = square_return(alpha, beta, 1000.0, 1)
    asked = []

    def measure(m, i):
        asked.append((m.name, i))
        x, y = cw if m.name.endswith("-cw") else ccw
        return parse_return_position(f"{x / 10} {y / 10}", side_cm)

    test = run_on_handle(BlindSimHandle(1, staying("ideal")), side_cm, 2, measure=measure)
    assert asked == [("umbmark-cw", 0), ("umbmark-ccw", 1), ("umbmark-cw", 2),
                     ("umbmark-ccw", 3)]
    assert test.measured_by.startswith("typed by hand")
    assert all(r.true_end is None for r in test.runs)
    d = calibrate_measured(load_profile("ideal"), test).derivation
    # the ideal robot believes itself back on the start within a pulse or two
    assert d.alpha_rad == pytest.approx(alpha, rel=0.02)
    assert d.beta_rad == pytest.approx(beta, rel=0.02)


def test_a_robot_that_does_not_come_back_ends_the_test_saying_which_run_and_why():
    wall = Obstacles.from_shapes(segments=[(-500.0, -700.0, 700.0, -700.0)])
    handle = SimHandle(1, staying("ideal", obstacles=wall))  # across the clockwise square
    with pytest.raises(CalibrationError) as failed:
        run_on_handle(handle, 100.0, 2, measure=lambda *_: pytest.fail("must not ask"),
                      max_s=40.0)
    message = str(failed.value)
    assert message.startswith("clockwise run 1 of 2 did not come back: the robot did not "
                              "come to rest within 40 s: it stands at (")
    assert "OBSTACLE" in message
    assert handle.is_idle() and handle.pending() == 0  # CANCEL emptied what was queued


@pytest.mark.parametrize(("text", "expect"), [
    ("1.5 -2", (15.0, -20.0, math.nan)), ("1.5, -2, 90", (15.0, -20.0, math.pi / 2)),
    ("  -40 0 ", (-400.0, 0.0, math.nan))])
def test_a_typed_return_position_is_centimetres_and_an_optional_heading(text, expect):
    got = parse_return_position(text, 400.0)
    assert got[:2] == pytest.approx(expect[:2])
    assert (math.isnan(got[2]) and math.isnan(expect[2])) or got[2] == pytest.approx(expect[2])


@pytest.mark.parametrize(("text", "message"), [
    ("", "expected 'x_cm y_cm'"), ("3", "expected 'x_cm y_cm'"),
    ("1 2 3 4", "expected 'x_cm y_cm'"), ("1 two", "not a number in '1 two'"),
    ("inf 0", "not a finite number"),
    ("300 300", "is 424.264 cm from the start, farther than the square's side (400 cm)")])
def test_a_nonsense_return_position_is_refused_saying_why(text, message):
    with pytest.raises(MeasurementError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_return_position(text, 400.0)
