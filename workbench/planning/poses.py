"""Where a plan starts and ends: a pose of the layout by name, or ``"X Y THETA"``."""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.frames import Pose
from robot.units import pose_from_user, pose_to_user
from workbench.errors import LayoutError
from workbench.layout.model import Layout
from workbench.planning.errors import PoseError

MAX_ABS_CM = 3276.7
"""Farthest a position may lie from the origin: the wire's int16 in mm."""


@dataclass(frozen=True)
class EndPose:
    """A start or a goal: its name (the layout's, or ``start``/``goal`` for given numbers),
    position in cm and heading in degrees."""

    name: str
    x_cm: float
    y_cm: float
    theta_deg: float
    from_layout: bool = False

    @property
    def pose_mm(self) -> Pose:
        """(x_mm, y_mm, theta_rad)."""
        return pose_from_user(self.x_cm, self.y_cm, self.theta_deg)

    def describe(self) -> str:
        """``dock (40, 200, 180 deg)``, or ``(40, 200, 180 deg)`` for a pose given as
        numbers."""
        where = f"({self.x_cm:g}, {self.y_cm:g}, {self.theta_deg:g} deg)"
        return f"{self.name} {where}" if self.from_layout else where

    def words(self) -> str:
        """How ``--from``/``--to`` give it: the name, or ``"X Y THETA"``."""
        if self.from_layout:
            return self.name
        return f'"{self.x_cm:g} {self.y_cm:g} {self.theta_deg:g}"'


def parse_pose(text: str, layout: Layout, option: str, default_name: str,
               layout_name: str, here: Pose | None = None) -> EndPose:
    """``text`` as a pose: a name of one of the layout's poses, or three numbers
    ``X Y THETA`` (cm, cm, degrees; commas may part them), or ``HERE`` for ``here`` (a pose
    in mm and radians: where the console's robot is). ``option`` (``--from``) and
    ``layout_name`` go into the message of a :class:`PoseError`."""
    words = text.replace(",", " ").split()
    if here is not None and len(words) == 1 and words[0].upper() == "HERE":
        x_cm, y_cm, theta_deg = pose_to_user(here)
        return EndPose(default_name, round(x_cm, 1), round(y_cm, 1), round(theta_deg, 1))
    if len(words) == 1:
        try:
            p = layout.pose(words[0])
        except LayoutError:
            known = ", ".join(sorted(layout.poses)) or "none"
            raise PoseError(f"{option} {text!r}: {layout_name} has no pose named "
                            f"{words[0]!r} (poses: {known})") from None
        return EndPose(p.name, p.x_cm, p.y_cm, p.theta_deg, from_layout=True)
    if len(words) == 3:
        try:
            x, y, t = (float(w) for w in words)
        except ValueError:
            x = y = t = math.nan
        if all(math.isfinite(v) for v in (x, y, t)):
            if max(abs(x), abs(y)) > MAX_ABS_CM:
                raise PoseError(f"{option} {text!r}: the robot's positions reach +-{MAX_ABS_CM:g}"
                                " cm (the wire's int16 mm)")
            return EndPose(default_name, x, y, t)
    raise PoseError(f"{option} {text!r}: expected the name of a pose of {layout_name} or "
                    f"\"X Y THETA\" (cm, cm, degrees)")
