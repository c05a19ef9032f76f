"""The places where the code departs from the paper's equations (docs/robot.md,
"Departures from the paper's equations"), each shown by a check that fails if the code did
what the paper's equations say instead."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robot import commands as c
from robot.frames import to_frame, wrap_angle
from robot.profile import ErrorModel, Measurement, load_profile
from robot.sim import SimRobot
from trials.maneuvers import load_maneuver
from trials.simrun import run_sim

NOMINAL = dataclasses.replace(load_profile("paper").with_errors(ErrorModel.none()),
                              measurement=Measurement(0.0, 0.0))
T_MM = NOMINAL.geometry.wheelbase_mm


def _straight_robot() -> SimRobot:
    robot = SimRobot(NOMINAL, np.random.default_rng(0), rest_row_period_s=0.0)
    for command in (c.Logon(), c.Stop(1000.0, 0.0, 0.0)):
        robot.submit(command)
    return robot


def test_odometry_advances_by_this_periods_pulses_not_the_previous_periods():
    robot = _straight_robot()
    for _ in range(60):
        robot.tick()
    cols = robot.telemetry.columns()
    x = np.asarray(cols["est_x_mm"])
    pulses = np.asarray(cols["pulses_left"])  # = right: a straight line, heading 0
    step = np.diff(x)
    assert np.allclose(step, pulses[1:] * 1.0, atol=1e-12)  # v_c^i: this period's
    assert not np.allclose(step, pulses[:-1] * 1.0, atol=1e-3)  # the paper's v_c^(i-1)


def test_the_temporary_target_uses_the_planned_speed_not_the_measured_one():
    robot = _straight_robot()
    ex = robot.executive
    g = NOMINAL.controller
    planned, measured = [], []
    for _ in range(40):  # the ramp up from rest
        before = (ex.x_mm, ex.y_mm, ex.theta_rad)
        robot.tick()
        x_d, _, seg = ex._aim  # in the path frame of the line (origin at its rest point)
        x_before = to_frame((seg.x_mm, seg.y_mm, seg.theta_rad), before)[0]
        planned.append((x_d - x_before - g.k4_mm) / g.k3_s)
        assert planned[-1] == pytest.approx(ex.speed_mm_s, abs=1e-9)
        measured.append((ex.x_mm - before[0]) / NOMINAL.timing.control_period_s)
    ramp = NOMINAL.motion.path_decel_mm_s2 * NOMINAL.timing.control_period_s
    assert np.allclose(np.diff(planned), ramp)  # smooth: 6 mm/s a period
    assert max(abs(p - v) for p, v in zip(planned, measured, strict=True)) >= 50.0  # whole pulses


def test_eq_3_14_as_printed_subtracts_the_origin_after_rotating_and_the_code_before():
    frame = (1000.0, 0.0, math.radians(90.0))
    pose = (1000.0, 300.0, math.radians(90.0))  # 30 cm along the new line
    assert to_frame(frame, pose) == pytest.approx((300.0, 0.0, 0.0), abs=1e-9)
    c1, s1 = math.cos(frame[2]), math.sin(frame[2])
    printed = (c1 * pose[0] + s1 * pose[1] - frame[0], -s1 * pose[0] + c1 * pose[1] - frame[1])
    assert printed != pytest.approx((300.0, 0.0), abs=1.0)


def _capped_share(name: str) -> float:
    """Share of a maneuver's moving ticks in which the curvature cap 2/T (or the
    target-behind rule) sets the curvature (error-free robot)."""
    m = load_maneuver(name)
    robot = SimRobot(NOMINAL, np.random.default_rng(0), m.start_pose, record=False)
    ex = robot.executive
    for _, command in m.commands:
        robot.submit(command)
    capped = moving = 0
    for _ in range(3000):
        pose = (ex.x_mm, ex.y_mm, ex.theta_rad)
        ex._aim = None
        robot.tick()
        if ex._aim is None or ex.speed_mm_s <= 0:
            continue
        x_d, y_d, seg = ex._aim
        x, y, theta = to_frame((seg.x_mm, seg.y_mm, seg.theta_rad), pose)
        theta = wrap_angle(theta)
        dx, dy = x_d - x, y_d - y
        kappa = 2 * math.sin(math.atan2(dy, dx) - theta) / math.hypot(dx, dy)
        moving += 1
        capped += abs(kappa) > 2 / T_MM or dx * math.cos(theta) + dy * math.sin(theta) < 0
    return capped / moving


@pytest.mark.parametrize(("name", "share"), [("u-turn", 0.171), ("left-turn", 0.060),
                                             ("straight", 0.0), ("lane-change", 0.0)])
def test_the_turning_cap_drives_part_of_the_corners(name, share):
    assert _capped_share(name) == pytest.approx(share, abs=0.005)


@pytest.mark.parametrize(("name", "x_mm", "y_mm", "theta_deg"), [
    ("straight", 0.0, 0.0, 0.0), ("left-turn", -0.016, -0.035, 0.241),
    ("u-turn", -0.303, -0.874, 0.482), ("lane-change", -0.483, 0.021, 0.0)])
def test_the_error_free_robot_ends_where_docs_robot_md_says(name, x_mm, y_mm, theta_deg):
    r = run_sim(NOMINAL, load_maneuver(name), 0, 0)
    assert (10 * r.x_e_cm, 10 * r.y_e_cm, r.theta_e_deg) == pytest.approx(
        (x_mm, y_mm, theta_deg), abs=2e-3)


def test_with_whole_pulses_the_heading_is_a_whole_number_of_pulses_over_the_wheelbase():
    r = run_sim(NOMINAL, load_maneuver("u-turn"), 0, 0)
    pulses = math.radians(180.0 + r.theta_e_deg) * T_MM  # right minus left pulses
    assert pulses == pytest.approx(round(pulses), abs=1e-6) and round(pulses) == 630
    best = min(abs(math.degrees(k / T_MM) - 180.0) for k in (628, 629))
    assert best > 0.05  # no whole number of pulses puts 180 degrees within 0.05


def test_stop_checks_only_the_distance_along_the_line():
    m = load_maneuver("left-turn")
    robot = SimRobot(NOMINAL, np.random.default_rng(0), m.start_pose, record=False)
    for _, command in m.commands:
        robot.submit(command)
    for _ in range(3000):
        robot.tick()
    x, _, theta = robot.executive.path_pose_now()
    assert abs(x) < 0.5 and math.degrees(theta) == pytest.approx(0.241, abs=2e-3)
    assert abs(math.degrees(theta)) > 0.2  # at rest with its heading unfinished


def test_eq_3_13_as_printed_speeds_up_the_left_wheel_toward_a_target_on_the_left():
    from robot.controller import curvature_to_target
    from robot.kinematics import wheel_speeds_for_curvature

    kappa = curvature_to_target(0.0, 0.0, 0.0, 125.0, 50.0)  # the target ahead and left
    left, right = wheel_speeds_for_curvature(500.0, kappa, T_MM)
    assert kappa > 0 and right > left  # ours turns toward it
    r = 1.0 / kappa
    printed_left = (r + math.copysign(1.0, math.atan2(50.0, 125.0)) * T_MM / 2) * 500.0 / r
    assert printed_left > 500.0 > left  # the printed sign: the left wheel faster, away from it
