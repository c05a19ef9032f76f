"""Where the delivered work must leave the robot: the master's check, at rest, that a
``paper`` robot carried out its queue and was not emptied by a CANCEL line noise forged.

The paper status word says IDLE both for a robot that finished its queue and for one whose
FIFO a forged CANCEL emptied; when the line also hit the CANCEL's echo the master sees no
sign of it at all. What differs is where the robot rests. The master knows every path
command it delivered, so it knows the robot's path frame after them (GO and STOP give it,
GOREL composes onto the one before, as the executive does), and the executive's rule for
coming to rest: a path with nothing queued after it ends once the pose's X coordinate in
that path's frame reaches the end (a GO's exit, a STOP's origin; it decelerates onto it from
behind, or stops at once where it entered beyond it); SPIN turns on the spot.

The check, on a status word that says IDLE (and not ERROR) with the accepted count the
master expects (the robot holds every command it was sent), on the pose read with it: the
pose's X coordinate in the last path's frame is at least that path's end less ``slack_mm``
(the wire's mm rounding); with only SPINs since a known rest, the position is that rest's
and the heading that rest's plus the turns, within ``slack_mm`` and ``slack_deg``. A robot
that carried its queue out always passes (the executive's rule; the paper profile over a long
program is tested); one that a CANCEL cut short passes only when it happens to stand beyond
the end of the last path, or when what it lost moves nothing (VELOCITY). A status word with
ERROR forgets the work instead (the robot may have given up its motion, as after a bump).
A failed check is read once more (the 8-bit sum passes about 1 in 256 damaged replies)
before it is reported. Pure geometry on floats: poses (x mm, y mm, theta rad) in the
robot's reference frame, as GGET reports them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from protocol.errors import LinkFault
from protocol.packets import PoseReply
from robot import commands as c
from robot.commands import Command
from robot.frames import Pose, compose, to_frame, wrap_angle
from robot.status import Status
from robot.units import rad_to_deg, wire_to_rad

WIRE_LIMIT_MM = 32767.0
"""A pose coordinate at or beyond this cannot be told on the wire (int16 mm)."""


@dataclass(frozen=True, slots=True)
class Slack:
    """Tolerances of the rest check (mm, degrees)."""

    slack_mm: float = 5.0
    slack_deg: float = 1.0


def path_after(frame: Pose | None, command: Command) -> tuple[Pose | None, float] | None:
    """(path frame, end x mm) after the path command ``command`` in path frame ``frame``
    (None when unknown: a GOREL after an unknown frame); None for SPIN and VELOCITY."""
    if isinstance(command, c.Go):
        return (command.x_mm, command.y_mm, command.theta_rad), command.exit_mm
    if isinstance(command, c.Stop):
        return (command.x_mm, command.y_mm, command.theta_rad), 0.0
    if isinstance(command, c.GoRel):
        rel = (command.x_mm, command.y_mm, command.theta_rad)
        return (None if frame is None else compose(frame, rel)), command.exit_mm
    return None


def short_of(pose: Pose, frame: Pose, end_x_mm: float, slack: Slack) -> str | None:
    """Why ``pose`` (reference frame) cannot be the rest at the end of the path (``frame``,
    ``end_x_mm``), or None when it can."""
    x = to_frame(frame, pose)[0]
    if x < end_x_mm - slack.slack_mm:
        return f"{end_x_mm - x:.0f} mm before the end of its last path"
    return None


def turned_short(pose: Pose, rest: Pose, turn_rad: float, slack: Slack) -> str | None:
    """Why ``pose`` cannot be ``rest`` after turning on the spot by ``turn_rad``; None if it
    can."""
    off_mm = math.hypot(pose[0] - rest[0], pose[1] - rest[1])
    off_deg = abs(rad_to_deg(wrap_angle(pose[2] - rest[2] - turn_rad)))
    if off_mm > slack.slack_mm or off_deg > slack.slack_deg:
        return f"{off_deg:.1f} deg and {off_mm:.0f} mm from where its SPINs end"
    return None


@dataclass
class Course:
    """What the master knows of where its delivered work leaves the robot (one per link).

    ``frame``: the robot's path frame once every delivered command is carried out (None:
    unknown, after a CANCEL or before the first GO or STOP); ``end_x_mm``: the last path's
    end; ``path``: a path command was delivered since the robot was last seen at rest;
    ``rest``: that rest pose (None when unknown), ``turn_rad``: the SPINs delivered since
    (after the last path, if any); ``pending``: the commands delivered since that rest."""

    slack: Slack = field(default_factory=Slack)
    frame: Pose | None = None
    end_x_mm: float = 0.0
    path: bool = False
    rest: Pose | None = None
    turn_rad: float = 0.0
    pending: list[Command] = field(default_factory=list)

    def delivered(self, cmds: Sequence[Command]) -> None:
        """Slow commands went into the robot's FIFO, in this order."""
        for cmd in cmds:
            self.pending.append(cmd)
            after = path_after(self.frame, cmd)
            if after is not None:
                self.frame, self.end_x_mm = after
                self.path, self.turn_rad = True, 0.0
            elif isinstance(cmd, c.Spin):
                self.turn_rad += cmd.theta_rad

    def moved(self) -> None:
        """The robot's pose was set or moved by hand (SET, GSET, a manual move): no rest is
        known, and work delivered before cannot be checked."""
        self.rest = None
        self.pending.clear()
        self.path = False
        self.turn_rad = 0.0

    def lost(self) -> None:
        """A CANCEL (sent, or forged and reported): the path frame is unknown too."""
        self.moved()
        self.frame = None

    def short(self, pose: Pose) -> str | None:
        """At rest at ``pose`` (reference frame) with every delivered command accepted: why
        that cannot be where the pending work ends, or None (also when it cannot be told)."""
        if not any(not isinstance(cmd, c.Velocity) for cmd in self.pending):
            return None
        if any(abs(v) >= WIRE_LIMIT_MM for v in pose[:2]):
            return None
        if self.path:
            if self.frame is None:
                return None
            end = compose(self.frame, (self.end_x_mm, 0.0, 0.0))
            if any(abs(v) >= WIRE_LIMIT_MM for v in end[:2]):
                return None
            return short_of(pose, self.frame, self.end_x_mm, self.slack)
        if self.rest is None:
            return None
        return turned_short(pose, self.rest, self.turn_rad, self.slack)

    def commanded(self, cmd: Command) -> None:
        """The master sent the fast command ``cmd``: CANCEL loses the path frame, SET, GSET
        and manual moves the rest (:data:`FAST_EFFECTS`)."""
        effect = FAST_EFFECTS.get(type(cmd))
        if effect is not None:
            effect(self)

    def at_rest(self, pose: Pose | None) -> None:
        """The robot was seen at rest at ``pose`` (None: not known) and the check passed: the
        pending work is done, and that pose is the new rest."""
        self.rest = pose
        self.pending.clear()
        self.path = False
        self.turn_rad = 0.0

    def described(self, limit: int = 6) -> str:
        """The pending commands for a message: ``3 commands (SPIN, GOREL, STOP)``."""
        names = [cmd.mnemonic for cmd in self.pending]
        shown = ", ".join(names[-limit:])
        more = f"{len(names) - limit} more, then " if len(names) > limit else ""
        return f"{len(names)} command{'s' if len(names) != 1 else ''} ({more}{shown})"


FAST_EFFECTS: dict[type[Command], Callable[[Course], None]] = {
    c.Cancel: Course.lost,
    c.SetPose: Course.moved,
    c.GSetPose: Course.moved,
    c.ManualMove: Course.moved,
}
"""What a fast command the master sends does to what it knows of the robot's course."""


def reply_pose(reply: PoseReply, frame: Pose | None) -> Pose | None:
    """The reference-frame pose in a GGET reply, or in a GET reply given the path frame
    (None without it)."""
    pose = (float(reply.x_mm), float(reply.y_mm), wire_to_rad(reply.theta_ddeg))
    if reply.code == "N":
        return pose
    return None if frame is None else compose(frame, pose)


def check_rest(course: Course, reply: PoseReply, reread: Callable[[], PoseReply],
               url: str) -> None:
    """A status word with a pose arrived, the accepted count as expected (the caller sees to
    that): if it says the robot rests, check that it rests where the work delivered since
    its last rest ends; a failed check is read again (``reread``, the same query) and, if
    that agrees, raised as ``LinkFault("noise")`` naming the commands."""
    for attempt in range(2):
        if reply.status & Status.ERROR:  # it may have given up its motion (a bump): the
            course.moved()  # person acknowledges that; what it did before is unchecked
            return
        if not reply.status & Status.IDLE:
            return
        pose = reply_pose(reply, course.frame)
        why = None if pose is None else course.short(pose)
        if why is None:
            course.at_rest(pose)
            return
        if attempt == 0:
            reply = reread()
    described = course.described()
    course.lost()
    raise LinkFault("noise", url, f"the robot rests {why}, short of where the {described} "
                    "delivered since it was last at rest end: line noise may have reached it "
                    "as CANCEL, or altered one of them. The paper dialect cannot prevent this "
                    "on a noisy line: use --dialect checked on both ends")
