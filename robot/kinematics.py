"""Differential-drive kinematics: dead reckoning from pulses (paper eqs 3-1..3-7) and the
exact motion of the true robot, for the simulated plant."""

from __future__ import annotations

import math

from robot.frames import Pose


def wheel_speeds_from_pulses(
    pulses_left: float, pulses_right: float, mm_per_pulse_left: float,
    mm_per_pulse_right: float, period_s: float, wheelbase_mm: float,
) -> tuple[float, float, float, float]:
    """Eqs 3-1..3-4: wheel speeds V_L, V_R (mm/s), centre speed V_c (mm/s) and angular speed
    omega_c (rad/s) from one period's pulse increments."""
    v_left = mm_per_pulse_left * pulses_left / period_s
    v_right = mm_per_pulse_right * pulses_right / period_s
    return v_left, v_right, 0.5 * (v_left + v_right), (v_right - v_left) / wheelbase_mm


def odometry_step(
    pose: Pose, pulses_left: float, pulses_right: float, mm_per_pulse_left: float,
    mm_per_pulse_right: float, period_s: float, wheelbase_mm: float,
) -> Pose:
    """Eqs 3-5..3-7: the dead-reckoned pose after one period, from its integer pulse
    increments, with the heading change taken at its midpoint."""
    _, _, v_c, omega_c = wheel_speeds_from_pulses(
        pulses_left, pulses_right, mm_per_pulse_left, mm_per_pulse_right, period_s,
        wheelbase_mm,
    )
    x, y, theta = pose
    d_theta = omega_c * period_s
    heading = theta + 0.5 * d_theta
    step = v_c * period_s
    return (x + step * math.cos(heading), y + step * math.sin(heading), theta + d_theta)


def arc_step(pose: Pose, travel_left_mm: float, travel_right_mm: float,
             wheelbase_mm: float) -> Pose:
    """The exact pose after the wheels travel the given distances along one circular arc
    (the true motion, for the plant; dead reckoning approximates it by :func:`odometry_step`)."""
    x, y, theta = pose
    d_theta = (travel_right_mm - travel_left_mm) / wheelbase_mm
    ds = 0.5 * (travel_left_mm + travel_right_mm)
    if abs(d_theta) < 1e-9:
        return (x + ds * math.cos(theta), y + ds * math.sin(theta), theta)
    radius = ds / d_theta
    return (
        x + radius * (math.sin(theta + d_theta) - math.sin(theta)),
        y - radius * (math.cos(theta + d_theta) - math.cos(theta)),
        theta + d_theta,
    )


def wheel_speeds_for_curvature(speed_mm_s: float, curvature_per_mm: float,
                               wheelbase_mm: float) -> tuple[float, float]:
    """Wheel speeds (left, right) in mm/s that drive the centre at ``speed_mm_s`` along a circle
    of signed curvature ``curvature_per_mm`` (positive turns left, counter-clockwise).

    This is paper eq 3-13 written with curvature 1/r, which stays finite on a straight line
    (r -> infinity), and with the sign of a counter-clockwise-positive heading: the inner
    (left) wheel of a left turn is the slower one.
    """
    half = 0.5 * wheelbase_mm * curvature_per_mm
    return speed_mm_s * (1.0 - half), speed_mm_s * (1.0 + half)
