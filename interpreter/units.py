"""The language's units -> the robot's internal units: the one place they are converted.

Programs give positions in cm, angles in degrees and speeds in mm/s (paper 4.1.3); inside,
the robot uses mm, radians and mm/s (robot.commands).
"""

from __future__ import annotations

import math

MM_PER_CM = 10.0


def cm_to_mm(x_cm: int) -> float:
    """A program position in cm, in mm."""
    return x_cm * MM_PER_CM


def deg_to_rad(theta_deg: int) -> float:
    """A program angle in degrees, in radians."""
    return math.radians(theta_deg)
