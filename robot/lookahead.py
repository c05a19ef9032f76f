"""What the executive's deceleration plan reads from the queued commands: the path frame a
path command sets, how far the queued paths run on before the next rest point, and whether
a path follows at once (DESIGN.md's paths; ``robot.executive`` and ``robot.lockstep``)."""

from __future__ import annotations

from collections.abc import Iterable

from robot import commands as c
from robot.commands import Command
from robot.frames import Pose, compose, to_frame
from robot.motions import Segment

LOOKAHEAD_MM = 5000.0
"""How far along queued paths the deceleration plan looks for the next rest point."""


def next_path_frame(frame: Pose, command: Command) -> tuple[Pose, float, bool] | None:
    """(frame, end x mm, is_stop) of a path command following a path in ``frame``; None
    for a command that is not a path."""
    if isinstance(command, c.Go):
        return (command.x_mm, command.y_mm, command.theta_rad), command.exit_mm, False
    if isinstance(command, c.GoRel):
        rel = (command.x_mm, command.y_mm, command.theta_rad)
        return compose(frame, rel), command.exit_mm, False
    if isinstance(command, c.Stop):
        return (command.x_mm, command.y_mm, command.theta_rad), 0.0, True
    return None


def tail_length(seg: Segment, queued: Iterable[tuple[int, Command]]) -> float:
    """Length (mm) of the ``queued`` paths (the FIFO's (seq, command), oldest first) after
    ``seg`` up to the next rest point; 0 when the robot must rest at the end of ``seg``."""
    if seg.is_stop:
        return 0.0
    total = 0.0
    frame = seg.frame
    exit_global = compose(frame, (seg.end_x_mm, 0.0, 0.0))
    for _, command in queued:
        if isinstance(command, c.Velocity):
            continue
        nxt = next_path_frame(frame, command)
        if nxt is None:
            return total
        frame, end_x, is_stop = nxt
        entry_x = to_frame(frame, exit_global)[0]
        total += max(0.0, end_x - entry_x)
        if is_stop or total > LOOKAHEAD_MM:
            return total
        exit_global = compose(frame, (end_x, 0.0, 0.0))
    return total


def successor_is_path(queued: Iterable[tuple[int, Command]]) -> bool:
    """True when the first queued command other than VELOCITY is a path (GO, GOREL, STOP)."""
    for _, command in queued:
        if not isinstance(command, c.Velocity):
            return isinstance(command, c.Go | c.GoRel | c.Stop)
    return False
