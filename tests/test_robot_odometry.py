"""Dead reckoning (eqs 3-1..3-7) against hand-computed values, and whole pulses."""

from __future__ import annotations

import math

import pytest

from robot.kinematics import arc_step, odometry_step, wheel_speeds_from_pulses
from tests.robot_helpers import robot, square_commands


def test_wheel_speeds_follow_eqs_3_1_to_3_4():
    # P_L = 4, P_R = 6 pulses in 10 ms, H = 1 mm/pulse, T = 200 mm
    v_l, v_r, v_c, w = wheel_speeds_from_pulses(4, 6, 1.0, 1.0, 0.01, 200.0)
    assert (v_l, v_r) == (400.0, 600.0)
    assert v_c == 500.0
    assert w == pytest.approx(1.0)  # (600 - 400) / 200 rad/s


def test_odometry_step_uses_the_midpoint_heading_of_eqs_3_5_to_3_7():
    x, y, t = odometry_step((10.0, 20.0, 0.3), 4, 6, 1.0, 1.0, 0.01, 200.0)
    d_theta = 1.0 * 0.01
    assert t == pytest.approx(0.3 + d_theta)
    assert x == pytest.approx(10.0 + 5.0 * math.cos(0.3 + d_theta / 2))
    assert y == pytest.approx(20.0 + 5.0 * math.sin(0.3 + d_theta / 2))


def test_odometry_straight_and_spin_in_place():
    assert odometry_step((0.0, 0.0, 0.0), 5, 5, 1.0, 1.0, 0.01, 200.0) == (5.0, 0.0, 0.0)
    x, y, t = odometry_step((0.0, 0.0, 0.0), -3, 3, 1.0, 1.0, 0.01, 200.0)
    assert (x, y) == (0.0, 0.0) and t == pytest.approx(6 / 200)


def test_unequal_mm_per_pulse_turns_the_estimate():
    _, _, t = odometry_step((0.0, 0.0, 0.0), 10, 10, 1.0, 1.01, 0.01, 200.0)
    assert t == pytest.approx(0.1 / 200)


def test_arc_step_is_exact_on_a_quarter_circle():
    # wheels 200 mm apart; the centre on a radius-500 quarter circle
    r, base = 500.0, 200.0
    left = (r - base / 2) * math.pi / 2
    right = (r + base / 2) * math.pi / 2
    x, y, t = arc_step((0.0, 0.0, 0.0), left, right, base)
    assert (x, y, t) == pytest.approx((r, r, math.pi / 2))


def test_pulses_are_whole_numbers_every_tick():
    r = robot()
    for cmd in square_commands():
        r.submit(cmd)
    r.run_until_idle(60)
    cols = r.telemetry.columns()
    for side in ("pulses_left", "pulses_right"):
        assert (cols[side] == cols[side].round()).all()
        assert abs(cols[side]).max() > 0


def test_estimate_integrates_the_logged_pulses():
    r = robot()
    for cmd in square_commands():
        r.submit(cmd)
    r.run_until_idle(60)
    cols = r.telemetry.columns()
    pose = (0.0, 0.0, 0.0)
    for pl, pr in zip(cols["pulses_left"], cols["pulses_right"], strict=True):
        pose = odometry_step(pose, pl, pr, 1.0, 1.0, 0.01, 200.0)
    assert pose == pytest.approx(r.estimated_pose)
