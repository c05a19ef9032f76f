"""Planar frames and poses: composition, change of frame (paper eq 3-14), angle wrapping.

A pose is ``(x_mm, y_mm, theta_rad)`` in some frame; theta is counter-clockwise positive from
that frame's X axis. A frame is given by the pose of its origin in its parent frame.
"""

from __future__ import annotations

import math

Pose = tuple[float, float, float]
"""(x_mm, y_mm, theta_rad)."""

TWO_PI = 2.0 * math.pi


def wrap_angle(theta_rad: float) -> float:
    """The same angle in [-pi, pi)."""
    return (theta_rad + math.pi) % TWO_PI - math.pi


def compose(frame: Pose, local: Pose) -> Pose:
    """Express ``local`` (a pose in ``frame``) in the frame's parent.

    ``compose(to_frame(frame, p), ...)`` inverts :func:`to_frame`.
    """
    fx, fy, ft = frame
    lx, ly, lt = local
    c, s = math.cos(ft), math.sin(ft)
    return (fx + c * lx - s * ly, fy + s * lx + c * ly, ft + lt)


def to_frame(frame: Pose, pose: Pose) -> Pose:
    """Express ``pose`` (given in the frame's parent) in ``frame``: paper eq 3-14.

    The paper writes ``[x', y'] = R(theta1) [x, y] - [x1, y1]`` with R the rotation by
    -theta1; that is the same map when (x1, y1) is read in the rotated axes. Here the origin is
    subtracted first, in the parent's axes, then rotated, so that ``frame`` is one pose in
    the parent frame as GO and GOREL give it.
    """
    fx, fy, ft = frame
    dx, dy = pose[0] - fx, pose[1] - fy
    c, s = math.cos(ft), math.sin(ft)
    return (c * dx + s * dy, -s * dx + c * dy, pose[2] - ft)
