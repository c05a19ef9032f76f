"""SIMULATION mode (paper 4.1.5): simulated copies of every robot, the real ones kept aside.

:func:`simulated_copy` builds a new :class:`~workbench.session.Session` whose robots are
simulated copies starting where the robots are now: ``SimRobot.clone()`` (random stream
included) for simulated robots, a fresh ``SimRobot`` at the last known estimated pose for serial
ones. The real session is not touched, nor stepped, while the copy runs, so going back to it
restores every state exactly (poses, status words, FIFOs, telemetry, random streams).
"""

from __future__ import annotations

import math

from robot import commands as c
from robot.profile import RobotProfile
from robot.sim import SimRobot
from robot.status import Status
from workbench.robots import RobotHandle, SimHandle
from workbench.runner import robot_rng
from workbench.session import Session


def copy_handle(handle: RobotHandle, profile: RobotProfile, seed: int, now_s: float
                ) -> SimHandle:
    """A simulated stand-in for ``handle`` in the state it is in now."""
    if isinstance(handle, SimHandle):
        twin = SimHandle(handle.robot_id, handle.robot.clone())
        twin.outbox.extend(handle.outbox)
        return twin
    state = handle.latest()
    pose = state.estimated if all(math.isfinite(v) for v in state.estimated) else (0.0, 0.0,
                                                                                    0.0)
    robot = SimRobot(profile, robot_rng(seed, handle.robot_id), start_pose=pose)
    robot.plant.pose = pose  # the copy stands exactly where the robot believes it is
    robot.executive.time_s = now_s
    flags = state.flags
    if flags & Status.LOGON:
        robot.submit(c.Logon())
        if flags & Status.MANUAL:
            robot.submit(c.Manual())
        if flags & Status.HOLD:
            robot.submit(c.Hold())
    return SimHandle(handle.robot_id, robot)


def simulated_copy(real: Session, profile: RobotProfile, seed: int) -> Session:
    """A session of simulated copies of ``real``'s robots, at ``real``'s time and layout."""
    handles: dict[int, RobotHandle] = {
        rid: copy_handle(h, profile, seed, real.now_s) for rid, h in real.handles.items()}
    sim = Session(handles, period_s=real.period_s, realtime=real.realtime, max_s=real.max_s,
                  layout=real.layout, factory=real.factory)
    sim.now_s = real.now_s
    sim.resync_clock()
    return sim
