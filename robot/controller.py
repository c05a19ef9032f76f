"""The temporary-target path tracking controller of paper section 3.2 (eqs 3-8..3-12).

All poses here are in the current path frame: the reference line is the frame's X axis and
the robot should bring y and theta to zero while it moves along +X.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Gains:
    """Weighting constants of eqs 3-8, 3-9: 0 <= k1 < 1, k2 >= 0 (mm/rad), k3 > 0 (s),
    k4 > 0 (mm). The look-ahead distance is ``k2 |theta| + k3 v + k4``."""

    k1: float
    k2_mm_per_rad: float
    k3_s: float
    k4_mm: float


def temporary_target(x_mm: float, y_mm: float, theta_rad: float, speed_mm_s: float,
                     gains: Gains) -> tuple[float, float]:
    """Eqs 3-8, 3-9: the temporary target d = (x_d, y_d) in the path frame, in mm."""
    x_d = x_mm + gains.k2_mm_per_rad * abs(theta_rad) + gains.k3_s * speed_mm_s + gains.k4_mm
    y_d = gains.k1 * y_mm + gains.k2_mm_per_rad * theta_rad
    return x_d, y_d


def curvature_to_target(x_mm: float, y_mm: float, theta_rad: float, x_d_mm: float,
                        y_d_mm: float) -> float:
    """Signed curvature (1/mm, positive = left) of the circle through c = (x, y), tangent to
    the heading theta at c, that passes through d (paper eqs 3-10..3-12, Figure 7).

    Eq 3-10 gives the bearing theta_cd of d from c, eq 3-11 the heading theta_d = 2 theta_cd -
    theta_c at d; the chord of length L from c to d then subtends the turn theta_d - theta_c,
    so the curvature is 2 sin(theta_cd - theta_c) / L. This is the reciprocal of eq 3-12's r
    without its division by sin(theta_d) - sin(theta_c), which vanishes on a straight line
    (r -> infinity) and whenever theta_d and theta_c have the same sine; here both cases give
    the right (finite) curvature. (Eq 3-12 as printed, with y_d - y_c over the sine difference,
    matches the chord geometry only with x and y exchanged; the chord form is exact.)
    """
    dx = x_d_mm - x_mm
    dy = y_d_mm - y_mm
    chord = math.hypot(dx, dy)
    if chord < 1e-9:
        return 0.0
    bearing = math.atan2(dy, dx)
    return 2.0 * math.sin(bearing - theta_rad) / chord


def track_curvature(x_mm: float, y_mm: float, theta_rad: float, speed_mm_s: float,
                    gains: Gains) -> tuple[float, float, float]:
    """One controller step: (curvature 1/mm, x_d mm, y_d mm) for the robot at (x, y, theta) in
    the path frame moving at ``speed_mm_s``."""
    x_d, y_d = temporary_target(x_mm, y_mm, theta_rad, speed_mm_s, gains)
    return curvature_to_target(x_mm, y_mm, theta_rad, x_d, y_d), x_d, y_d
