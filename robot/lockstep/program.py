"""One robot's command stream compiled into the tables the lockstep kernel reads.

The stream is carried out in program order, as a master does it (``trials.simrun.execute``):
slow commands go to the FIFO as room appears (ticking while it is full); a fast command waits
until the robot is idle, then acts; at the end the robot is waited for until it rests. So the
stream falls into *phases* of slow commands separated by *barriers* (fast commands, acted on
when the robot is idle). Everything about the path frames is known before the first tick:
every frame, every exit point, and every deceleration plan the executive can make
(``robot.lookahead.tail_length`` over the FIFO's contents), keyed by the active command and
by how far the FIFO has been filled. The kernel looks these up instead of walking the FIFO
per robot.

Covered: the slow commands GO, GOREL, STOP, SPIN, VELOCITY; the fast commands LOGON, GET,
GGET (no effect on the motion), SET and GSET (a pose set at a barrier). The stream must log on
first. Anything else raises :class:`robot.errors.NotCovered`: the scalar ``SimRobot`` is the
reference and carries it out.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from robot import commands as c
from robot.commands import Command
from robot.errors import NotCovered
from robot.frames import Pose, compose, to_frame
from robot.lookahead import LOOKAHEAD_MM, next_path_frame

VELOCITY, PATH, SPIN = 0, 1, 2
"""Kinds of slow command in :attr:`Program.kind`."""

_NO_EFFECT = (c.Logon, c.Get, c.GGet)
"""Fast commands that leave the motion as it is (LOGON is required first; GET's answer is
not read by a stream that does not depend on the robot's answers)."""


@dataclass(frozen=True)
class Program:
    """The tables of one command stream; K slow commands, index k in stream order.

    - ``kind`` (K,) int8: :data:`VELOCITY`, :data:`PATH` or :data:`SPIN`.
    - ``frame`` (K, 5): path frame x_mm, y_mm, theta_rad, cos, sin (0 for non-paths).
    - ``end_x_mm`` (K,): where the path ends in its frame (GO's exit point; 0 for STOP).
    - ``is_stop`` (K,) bool; ``value`` (K,): SPIN's theta_rad, VELOCITY's mm/s.
    - ``next_move`` (K,) int: index of the first non-VELOCITY command after k (K if none);
      ``next_is_path`` (K,) bool: that command exists and is a path.
    - ``last_speed`` (K,): the last VELOCITY between k and ``next_move[k]`` (NaN if none).
    - ``tail_start`` (K,) int, ``tail_len`` (K,) int, ``tails`` (T,): the deceleration plan's
      length (mm) of the queued paths after path k, with the FIFO filled through command
      w - 1: ``tails[tail_start[k] + min(w - k - 1, tail_len[k] - 1)]``.
    - ``barriers`` (B,) int: slow-command counts at which fast commands act (ascending, the
      last is K); ``barrier_pose`` (B, 3) the pose they set (reference frame), and
      ``barrier_sets`` (B,) bool whether they set one. Fast commands before the first slow
      command act at the start (``start_pose``, ``sets_start``).
    """

    kind: np.ndarray
    frame: np.ndarray
    end_x_mm: np.ndarray
    is_stop: np.ndarray
    value: np.ndarray
    next_move: np.ndarray
    next_is_path: np.ndarray
    last_speed: np.ndarray
    tail_start: np.ndarray
    tail_len: np.ndarray
    tails: np.ndarray
    barriers: np.ndarray
    barrier_pose: np.ndarray
    barrier_sets: np.ndarray
    start_pose: Pose
    sets_start: bool

    @property
    def size(self) -> int:
        """K, the number of slow commands."""
        return len(self.kind)


def _tail_lengths(slow: list[Command], k: int, frames: list[Pose], end_x: list[float],
                  is_stop: list[bool]) -> list[float]:
    """The ``robot.lookahead.tail_length`` of path k for each FIFO fill w = k+1, k+2, ...:
    entry i is its value with commands k+1 .. k+i queued; the list ends where the walk
    stops, so later fills give its last value."""
    if is_stop[k]:
        return [0.0]
    out = [0.0]
    total = 0.0
    frame = frames[k]
    exit_global = compose(frame, (end_x[k], 0.0, 0.0))
    for command in slow[k + 1:]:
        if isinstance(command, c.Velocity):
            out.append(total)
            continue
        nxt = next_path_frame(frame, command)
        if nxt is None:
            break
        frame, stop_x, stop = nxt
        entry_x = to_frame(frame, exit_global)[0]
        total += max(0.0, stop_x - entry_x)
        out.append(total)
        if stop or total > LOOKAHEAD_MM:
            break
        exit_global = compose(frame, (stop_x, 0.0, 0.0))
    return out


def _split(stream: Iterable[Command]) -> tuple[list[Command], list[tuple[int, Pose | None]]]:
    """(slow commands, barriers as (slow count, pose set or None)) of a stream."""
    slow: list[Command] = []
    barriers: list[tuple[int, Pose | None]] = []
    frame: Pose = (0.0, 0.0, 0.0)  # the executive's current path frame at each barrier
    logged_on = False
    for command in stream:
        if not logged_on and not isinstance(command, c.Logon):
            raise NotCovered(f"{command.mnemonic} before LOGON: the robot refuses it")
        if command.slow:
            if not isinstance(command, c.Go | c.GoRel | c.Stop | c.Spin | c.Velocity):
                raise NotCovered(f"{command.mnemonic}: not a command the kernel carries out")
            slow.append(command)
            nxt = next_path_frame(frame, command)
            if nxt is not None:
                frame = nxt[0]
            continue
        pose: Pose | None
        if isinstance(command, _NO_EFFECT):
            pose = None
            logged_on = logged_on or isinstance(command, c.Logon)
        elif isinstance(command, c.SetPose):
            pose = compose(frame, (command.x_mm, command.y_mm, command.theta_rad))
        elif isinstance(command, c.GSetPose):
            pose = (command.x_mm, command.y_mm, command.theta_rad)
        else:
            raise NotCovered(f"{command.mnemonic}: the kernel covers only streams whose fast "
                             "commands are LOGON, GET, GGET, SET and GSET")
        if barriers and barriers[-1][0] == len(slow):
            pose = pose if pose is not None else barriers[-1][1]
            barriers[-1] = (len(slow), pose)
        else:
            barriers.append((len(slow), pose))
    return slow, barriers


def compile_program(stream: Iterable[Command]) -> Program:
    """The tables of one robot's command stream (see :class:`Program`). Raises
    :class:`robot.errors.NotCovered` for what the kernel does not carry out."""
    slow, barriers = _split(stream)
    size = len(slow)
    kind = np.zeros(size, np.int8)
    frame_rows = np.zeros((size, 5))
    value = np.zeros(size)
    frames: list[Pose] = []
    end_x: list[float] = []
    is_stop: list[bool] = []
    frame: Pose = (0.0, 0.0, 0.0)
    for k, command in enumerate(slow):
        nxt = next_path_frame(frame, command)
        if nxt is not None:
            frame, stop_x, stop = nxt
            kind[k] = PATH
            frame_rows[k] = (*frame, math.cos(frame[2]), math.sin(frame[2]))
        else:
            stop_x, stop = 0.0, False
            kind[k] = SPIN if isinstance(command, c.Spin) else VELOCITY
            if isinstance(command, c.Spin):
                value[k] = command.theta_rad
            elif isinstance(command, c.Velocity):
                value[k] = command.speed_mm_s
        frames.append(frame)
        end_x.append(stop_x)
        is_stop.append(stop)
    next_move = np.full(size, size, np.int64)
    last_speed = np.full(size, np.nan)
    upcoming, speed = size, np.nan
    for k in range(size - 1, -1, -1):
        next_move[k], last_speed[k] = upcoming, speed
        if kind[k] == VELOCITY:
            speed = value[k] if np.isnan(speed) else speed
        else:
            upcoming, speed = k, np.nan
    next_is_path = np.array([m < size and kind[m] == PATH for m in next_move], bool)
    tails: list[float] = []
    tail_start = np.zeros(size, np.int64)
    tail_len = np.ones(size, np.int64)
    for k in range(size):
        walk = _tail_lengths(slow, k, frames, end_x, is_stop) if kind[k] == PATH else [0.0]
        tail_start[k], tail_len[k] = len(tails), len(walk)
        tails.extend(walk)
    start = barriers[0][1] if barriers and barriers[0][0] == 0 else None
    later = [b for b in barriers if b[0] > 0]
    if not later or later[-1][0] != size:
        later.append((size, None))
    return Program(
        kind=kind, frame=frame_rows, end_x_mm=np.array(end_x, dtype=float),
        is_stop=np.array(is_stop, dtype=bool), value=value, next_move=next_move,
        next_is_path=next_is_path, last_speed=last_speed, tail_start=tail_start,
        tail_len=tail_len, tails=np.array(tails, dtype=float),
        barriers=np.array([b[0] for b in later], np.int64),
        barrier_pose=np.array([b[1] or (0.0, 0.0, 0.0) for b in later], dtype=float),
        barrier_sets=np.array([b[1] is not None for b in later], bool),
        start_pose=start or (0.0, 0.0, 0.0), sets_start=start is not None,
    )

