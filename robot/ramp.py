"""Speed ramp and braking: commanded speeds change linearly with bounded acceleration, so the
stepper motors never lose steps (paper 2.2.2), and the robot slows in time to rest on target."""

from __future__ import annotations

import math


def ramp_toward(current: float, target: float, max_step: float) -> float:
    """Move ``current`` toward ``target`` by at most ``max_step`` (same units, >= 0)."""
    if target > current + max_step:
        return current + max_step
    if target < current - max_step:
        return current - max_step
    return target


def braking_speed(distance_mm: float, decel_mm_s2: float) -> float:
    """Highest speed (mm/s) from which the robot can still come to rest within
    ``distance_mm`` at deceleration ``decel_mm_s2``; 0 at or past the rest point."""
    if distance_mm <= 0.0:
        return 0.0
    return math.sqrt(2.0 * decel_mm_s2 * distance_mm)


def braking_distance(speed_mm_s: float, decel_mm_s2: float) -> float:
    """Distance (mm) needed to come to rest from ``speed_mm_s`` at ``decel_mm_s2``."""
    return speed_mm_s * speed_mm_s / (2.0 * decel_mm_s2)


def approach_speed(distance_mm: float, cruise_mm_s: float, decel_mm_s2: float,
                   period_s: float) -> float:
    """The centre speed (mm/s) to command this period on the way to a rest point
    ``distance_mm`` ahead: the cruise speed, capped by the braking curve, and on the last
    period exactly the speed that covers the remaining distance, so the robot ends on the
    point rather than creeping toward it."""
    speed = min(cruise_mm_s, braking_speed(distance_mm, decel_mm_s2))
    if speed * period_s >= distance_mm:
        return max(distance_mm, 0.0) / period_s
    return speed
