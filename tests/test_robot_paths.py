"""Path tracking: Figure 9's square, convergence to the line, exit points, SPIN."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot import commands as c
from tests.robot_helpers import D, heading_error_deg, robot, square_commands


def run_square(profile="ideal"):
    r = robot(profile)
    for cmd in square_commands():
        r.submit(cmd)
    assert r.run_until_idle(60)
    return r


def test_figure_9_square_ends_at_rest_on_target():
    r = run_square()
    x, y, theta = r.true_pose
    assert math.hypot(x, y) < 3.0
    assert heading_error_deg(theta, -90.0) < 0.5
    cols = r.telemetry.columns()
    assert cols["cmd_left_mm_s"][-1] == 0.0 and cols["cmd_right_mm_s"][-1] == 0.0


def test_figure_9_square_never_stops_at_the_corners():
    r = run_square()
    cols = r.telemetry.columns()
    speed = 0.5 * (cols["actual_left_mm_s"] + cols["actual_right_mm_s"])
    seq = cols["active_seq"]
    # from the first corner (command 2 active) until the STOP's final approach
    corners = (seq >= 2) & (seq <= 4)
    assert corners.sum() > 300
    assert speed[corners].min() > 250.0


def test_square_visits_every_corner_region():
    r = run_square()
    cols = r.telemetry.columns()
    xy = np.stack([cols["true_x_mm"], cols["true_y_mm"]], axis=1)
    for corner in [(1000, 0), (1000, 1000), (0, 1000)]:
        assert np.min(np.hypot(*(xy - corner).T)) < 150.0


@pytest.mark.parametrize("speed", [200, 500, 1000])
@pytest.mark.parametrize("y0_mm", [-300.0, -100.0, 100.0, 300.0])
@pytest.mark.parametrize("theta0_deg", [-45.0, 0.0, 45.0])
def test_converges_to_the_line_without_oscillation(speed, y0_mm, theta0_deg):
    r = robot(start=(0.0, y0_mm, D(theta0_deg)))
    r.submit(c.Velocity(speed))
    r.submit(c.Go(0, 0, 0, 20000))
    r.run(6000 / speed + 3)
    y = r.telemetry.columns()["true_y_mm"]
    assert abs(y[-1]) < 1.0
    # overshoot across the line stays below one pulse: no oscillation
    assert (-np.sign(y0_mm) * y).max() < 1.0


def test_exit_point_switches_paths_without_stopping_and_re_expresses_the_pose():
    r = robot()
    r.submit(c.Go(0, 0, 0, 1000))  # along X, exit at x = 1 m
    r.submit(c.Stop(3000, 500, D(0)))  # a parallel line 50 cm to the left
    r.run_until_idle(30)
    cols = r.telemetry.columns()
    seq = cols["active_seq"]
    switch = int(np.argmax(seq == 2))
    # at the switch the path-frame pose jumps to the new frame: y becomes -500 mm
    assert cols["path_y_mm"][switch] == pytest.approx(-500.0, abs=5.0)
    # the switch happens at the exit point, at most two periods of travel (5 mm each) late
    assert 1000.0 <= cols["est_x_mm"][switch] <= 1011.0
    speed = 0.5 * (cols["cmd_left_mm_s"] + cols["cmd_right_mm_s"])
    assert speed[switch - 5: switch + 5].min() > 400.0
    x, y, _ = r.true_pose
    assert math.hypot(x - 3000, y - 500) < 3.0


def test_go_with_no_successor_comes_to_rest_at_its_exit_point():
    r = robot()
    r.submit(c.Go(1000, 0, 0, -200))
    assert r.run_until_idle(30)
    assert r.true_pose[0] == pytest.approx(800.0, abs=2.0)


def test_a_late_successor_is_picked_up_from_rest():
    r = robot()
    r.submit(c.Go(0, 0, 0, 500))
    assert r.run_until_idle(30)
    r.submit(c.Stop(1000, 0, 0))
    assert r.run_until_idle(30)
    assert r.true_pose[0] == pytest.approx(1000.0, abs=2.0)


def test_short_segments_still_stop_on_target():
    r = robot()
    r.submit(c.Velocity(1000))
    r.submit(c.Go(0, 0, 0, 100))
    r.submit(c.GoRel(0, 0, 0, 200))
    r.submit(c.Stop(300, 0, 0))
    assert r.run_until_idle(30)
    assert r.true_pose[0] == pytest.approx(300.0, abs=2.0)


@pytest.mark.parametrize("angle_deg", [90.0, 180.0, -270.0])
def test_spin_turns_on_the_spot(angle_deg):
    r = robot()
    r.submit(c.Spin(D(angle_deg)))
    assert r.run_until_idle(30)
    x, y, theta = r.true_pose
    assert abs(math.degrees(theta) - angle_deg) < 0.5
    assert math.hypot(x, y) < 1.0
    cols = r.telemetry.columns()
    # -270 goes the long way round, it is not taken as +90
    assert np.sign(np.diff(cols["true_theta_rad"])).sum() * np.sign(angle_deg) > 0


def test_velocity_sets_the_cruise_speed_of_the_next_path():
    r = robot()
    r.submit(c.Velocity(800))
    r.submit(c.Go(0, 0, 0, 3000))
    r.run(4.0)
    cols = r.telemetry.columns()
    assert 0.5 * (cols["cmd_left_mm_s"] + cols["cmd_right_mm_s"]).max() == pytest.approx(
        800.0, abs=1.0)


def test_spin_after_a_path_ends_instead_of_rocking_about_its_target():
    r = robot()
    r.submit(c.Go(0, 0, 0, 1000))
    assert r.run_until_idle(30)
    start = r.true_pose[2]
    r.submit(c.Spin(D(90)))
    assert r.run_until_idle(10)
    assert abs(math.degrees(r.true_pose[2] - start) - 90.0) < 0.5
