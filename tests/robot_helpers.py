"""Small builders shared by the robot tests."""

from __future__ import annotations

import math

import numpy as np

from robot import commands as c
from robot.commands import Command
from robot.profile import load_profile
from robot.sim import SimRobot

D = math.radians


def square_commands() -> list[Command]:
    """Figure 9's square unrolled: GO 100 0 0 -20; GOREL 0 100 90 -20 x3; STOP 0 0 -90."""
    return [c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3, c.Stop(0, 0, D(-90))]


def robot(profile: str = "ideal", seed: int = 0, start=(0.0, 0.0, 0.0), **kw) -> SimRobot:
    """A logged-on simulated robot."""
    r = SimRobot(load_profile(profile), np.random.default_rng(seed), start_pose=start, **kw)
    r.submit(c.Logon())
    return r


def heading_error_deg(theta_rad: float, want_deg: float) -> float:
    """|theta - want| in degrees, wrapped to [0, 180]."""
    d = (math.degrees(theta_rad) - want_deg + 180.0) % 360.0 - 180.0
    return abs(d)
