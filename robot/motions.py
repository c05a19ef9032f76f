"""The executive's motions: the active path segment, a SPIN, the braking after CANCEL (one
of them, or none, is the robot's :data:`ActiveMotion`), and the HOLD braking distance.

Small mutable records with ``__slots__`` (the executive updates them every control period);
the executive (``robot.executive``) owns them and is the only one that changes them.
"""

from __future__ import annotations

import math

from robot.frames import Pose
from robot.profile import RobotProfile
from robot.ramp import braking_distance


class Segment:
    """The active path: frame pose in the reference frame, where it ends, and its command."""

    __slots__ = ("cos", "end_x_mm", "frame", "is_stop", "rest_ahead", "seq", "sin", "tail_mm",
                 "theta_rad", "x_mm", "y_mm")

    def __init__(self, frame: Pose, end_x_mm: float, is_stop: bool, seq: int) -> None:
        self.frame = frame
        self.x_mm, self.y_mm, self.theta_rad = frame
        self.cos = math.cos(frame[2])  # what robot.frames.to_frame takes of the frame
        self.sin = math.sin(frame[2])
        self.end_x_mm = end_x_mm
        self.is_stop = is_stop
        self.seq = seq
        self.tail_mm: float | None = None  # length of queued paths after this; None: unknown
        self.rest_ahead = True  # the robot must rest at this path's end (no queued next path)


class Spin:
    __slots__ = ("seq", "target_rad")

    def __init__(self, target_rad: float, seq: int) -> None:
        self.target_rad = target_rad
        self.seq = seq


class Brake:
    """After CANCEL: the wheels ramp down to rest, then the robot is IDLE."""

    __slots__ = ()
    seq = 0


ActiveMotion = Segment | Spin | Brake | None


def braking_distance_mm(profile: RobotProfile, speed_mm_s: float) -> float:
    """Distance the robot needs to rest from ``speed_mm_s`` under HOLD (planned deceleration),
    plus one period of travel and the ramp's lag."""
    decel = profile.motion.path_decel_mm_s2
    return braking_distance(speed_mm_s, decel) + speed_mm_s * profile.timing.control_period_s

