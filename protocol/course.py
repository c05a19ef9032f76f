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
from protocol.patience import RIDE_OUT_REASONS
from robot import commands as c
from robot.commands import Command
from robot.frames import Pose, compose, to_frame, wrap_angle
from robot.status import Status
from robot.units import deg_to_rad, rad_to_deg, wire_to_rad

WIRE_LIMIT_MM = 32767.0
"""A pose coordinate at or beyond this cannot be told on the wire (int16 mm)."""
ROUNDING_MM = math.sqrt(0.5)
"""Most a wire pose's position is off the robot's (x and y each rounded to whole mm)."""
ROUNDING_RAD = deg_to_rad(0.05)
"""Most a wire pose's heading is off the robot's (rounded to 0.1 degree)."""


@dataclass(frozen=True, slots=True)
class Slack:
    """Tolerances of the rest check: along the last path (mm), of a heading after SPINs
    (degrees), and of the path frame read at rest (mm and degrees: two wire poses' rounding,
    2 x 0.71 mm and 2 x 0.05 deg, with a margin)."""

    slack_mm: float = 5.0
    slack_deg: float = 1.0
    frame_mm: float = 3.0
    frame_deg: float = 0.2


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
        return f"{end_x_mm - x:.0f} mm before the end of its last path, short of"
    return None


def turned_short(pose: Pose, rest: Pose, turn_rad: float, slack: Slack) -> str | None:
    """Why ``pose`` cannot be ``rest`` after turning on the spot by ``turn_rad``; None if it
    can."""
    off_mm = math.hypot(pose[0] - rest[0], pose[1] - rest[1])
    off_deg = abs(rad_to_deg(wrap_angle(pose[2] - rest[2] - turn_rad)))
    if off_mm > slack.slack_mm or off_deg > slack.slack_deg:
        return f"{off_deg:.1f} deg and {off_mm:.0f} mm from where its SPINs end, short of"
    return None


def frame_of(ref: Pose, path: Pose) -> Pose:
    """The path frame (reference frame) in which the pose ``ref`` (reference frame) is
    ``path``: what a GET (``path``) and a GGET (``ref``) read at one rest tell."""
    return compose(ref, to_frame(path, (0.0, 0.0, 0.0)))


def off_frame(ref: Pose, path: Pose, frame: Pose, err: tuple[float, float],
              slack: Slack) -> str | None:
    """Why a robot whose GGET reads ``ref`` and GET ``path`` at one rest cannot be in the
    path frame ``frame`` (known within ``err``: mm, rad), or None when it can."""
    x, y, theta = to_frame(frame, ref)
    err_mm, err_rad = err
    reach_mm = math.hypot(ref[0] - frame[0], ref[1] - frame[1])
    off_mm = math.hypot(x - path[0], y - path[1])
    off_rad = abs(wrap_angle(theta - path[2]))
    if (off_mm > slack.frame_mm + err_mm + reach_mm * err_rad
            or off_rad > deg_to_rad(slack.frame_deg) + err_rad):
        return (f"in a path frame {off_mm:.0f} mm and {rad_to_deg(off_rad):.1f} deg from the "
                "one its last path sets, not")
    return None


def _beyond_wire(pose: Pose) -> bool:
    return any(abs(v) >= WIRE_LIMIT_MM for v in pose[:2])


@dataclass
class Course:
    """What the master knows of where its delivered work leaves the robot (one per link).

    ``frame``: the robot's path frame once every delivered command is carried out (None:
    unknown, after a CANCEL until a rest teaches it, or a GO or STOP sets it), known within
    ``frame_err`` (mm, rad: 0 when a GO or STOP set it, the wire's rounding when it was
    learned at a rest, grown by each GOREL composed onto it); ``end_x_mm``: the last path's
    end; ``path``: a path command was delivered since the robot was last seen at rest;
    ``rest``: that rest pose (None when unknown), ``turn_rad``: the SPINs delivered since
    (after the last path, if any); ``pending``: the commands delivered since that rest;
    ``frames_told``: the robot's GET and GGET at a rest once told a path frame the master
    expected, other than the reference frame (a robot that answers GET in the reference
    frame, as some DESIGN.md robots may, is never held to its path frames); ``doubt``: a
    'C' was seen that may have been the robot's echo of a CANCEL line noise forged, left to
    the next rest to settle (:meth:`can_settle_cancel`)."""

    slack: Slack = field(default_factory=Slack)
    frame: Pose | None = None
    frame_err: tuple[float, float] = (0.0, 0.0)
    end_x_mm: float = 0.0
    path: bool = False
    rest: Pose | None = None
    turn_rad: float = 0.0
    pending: list[Command] = field(default_factory=list)
    frames_told: bool = False
    doubt: bool = False
    _before: tuple[Pose | None, tuple[float, float], float, bool, float, int] | None = None

    def delivered(self, cmds: Sequence[Command]) -> None:
        """Slow commands went into the robot's FIFO, in this order."""
        self._before = (self.frame, self.frame_err, self.end_x_mm, self.path, self.turn_rad,
                        len(self.pending))
        for cmd in cmds:
            self.pending.append(cmd)
            after = path_after(self.frame, cmd)
            if after is not None:
                err_mm, err_rad = self.frame_err
                self.frame_err = ((err_mm + math.hypot(cmd.x_mm, cmd.y_mm) * err_rad, err_rad)
                                  if isinstance(cmd, c.GoRel) else (0.0, 0.0))
                self.frame, self.end_x_mm = after
                self.path, self.turn_rad = True, 0.0
            elif isinstance(cmd, c.Spin):
                self.turn_rad += cmd.theta_rad

    def retract(self, n: int) -> list[Command]:
        """The last delivery (``n`` commands) did not arrive after all (an ACK the count
        refuted): take it back and return it. When that cannot be done exactly (something
        was delivered or seen since), forget what is pending instead and return []."""
        before, self._before = self._before, None
        if before is None or len(self.pending) - before[5] != n:
            self.moved()
            return []
        self.frame, self.frame_err, self.end_x_mm, self.path, self.turn_rad, kept = before
        taken = self.pending[kept:]
        del self.pending[kept:]
        return taken

    def can_settle_cancel(self, unsettled: Sequence[Command] | None = None) -> bool:
        """Would the next rest tell whatever a CANCEL forged now emptied? A CANCEL empties
        the FIFO, so it loses a tail of the pending work: every tail holds the last command,
        so when that is a path whose frame is known and which the robot is held to (it tells
        its path frames), the robot rests in another frame or short of that path's end.
        ``unsettled``: a delivery whose arrival the count has yet to settle (empty: not
        known), which must end in a path too, the pending work in one or be empty."""
        paths = (c.Go, c.GoRel, c.Stop)
        if not (self.frames_told and self.frame is not None and not _beyond_wire(self.frame)):
            return False
        if unsettled is None:
            return bool(self.pending) and isinstance(self.pending[-1], paths)
        return (bool(unsettled) and isinstance(unsettled[-1], paths)
                and (not self.pending or isinstance(self.pending[-1], paths)))

    def moved(self) -> None:
        """The robot's pose was set or moved by hand (SET, GSET, a manual move): no rest is
        known, and work delivered before cannot be checked."""
        self.doubt = False
        self.rest = None
        self.pending.clear()
        self.path = False
        self.turn_rad = 0.0
        self._before = None

    def lost(self) -> None:
        """A CANCEL (sent, or forged and reported): the path frame is unknown too."""
        self.moved()
        self.frame = None

    def wants_frame(self) -> bool:
        """The check at the next rest reads the robot's path frame too (a GET and a GGET at
        that rest): to check a path delivered since the last rest, or to learn the frame."""
        return ((self.frame is None and self.frames_told)
                or (self.path and self.checkable() and self.frame is not None))

    def checkable(self) -> bool:
        """Something pending moves the robot (not only VELOCITY)."""
        return any(not isinstance(cmd, c.Velocity) for cmd in self.pending)

    def short(self, pose: Pose, path_pose: Pose | None = None) -> str | None:
        """At rest at ``pose`` (reference frame; ``path_pose``: the same rest in the robot's
        path frame, when read) with every delivered command accepted: why that cannot be
        where the pending work ends, or None (also when it cannot be told)."""
        if not self.checkable() or _beyond_wire(pose):
            return None
        if self.path:
            if self.frame is None:
                return None
            end = compose(self.frame, (self.end_x_mm, 0.0, 0.0))
            if _beyond_wire(end):
                return None
            why = short_of(pose, self.frame, self.end_x_mm, self.slack)
            if why is None and path_pose is not None:
                why = self._frame_check(pose, path_pose, self.frame)
            return why
        if self.rest is None:
            return None
        return turned_short(pose, self.rest, self.turn_rad, self.slack)

    def _frame_check(self, pose: Pose, path_pose: Pose, frame: Pose) -> str | None:
        """Why the robot cannot be in ``frame`` (:func:`off_frame`), once it has shown that
        it tells its path frames; until then a frame that agrees, other than the reference
        frame, shows that it does."""
        why = off_frame(pose, path_pose, frame, self.frame_err, self.slack)
        if not self.frames_told:
            if why is None and off_frame(pose, path_pose, (0.0, 0.0, 0.0), (0.0, 0.0),
                                         self.slack) is not None:
                self.frames_told = True
            return None
        return why

    def commanded(self, cmd: Command, url: str) -> None:
        """The master sends the fast command ``cmd``: CANCEL loses the path frame, SET, GSET
        and manual moves the rest (:data:`FAST_EFFECTS`). Before a SET, GSET or manual move
        ends a CANCEL in doubt unsettled, it is reported: ``LinkFault("noise")``."""
        effect = FAST_EFFECTS.get(type(cmd))
        if effect is not None and self.doubt and effect is not Course.lost:
            self.lost()
            raise unsettled_cancel(url)
        if effect is not None:
            effect(self)

    def at_rest(self, pose: Pose | None, path_pose: Pose | None = None) -> None:
        """The robot was seen at rest at ``pose`` (None: not known) and the check passed: the
        pending work is done, and that pose is the new rest (with nothing pending that
        moves it, a rest already known stays: a reply the 8-bit sum let through damaged
        must not move it). With ``path_pose`` read there too, an unknown path frame is
        learned from the two (within the wire's rounding)."""
        if self.rest is None or self.checkable():
            self.rest = pose
        self.pending.clear()
        self.path = False
        self.turn_rad = 0.0
        self._before = None
        self.doubt = False
        if (self.frame is None and self.frames_told and pose is not None
                and path_pose is not None):
            self.frame = frame_of(pose, path_pose)
            self.frame_err = (2 * ROUNDING_MM + math.hypot(*path_pose[:2]) * 2 * ROUNDING_RAD,
                              2 * ROUNDING_RAD)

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


def wire_pose(reply: PoseReply) -> Pose:
    """The pose in a GET or GGET reply, in its own frame (mm, mm, rad)."""
    return (float(reply.x_mm), float(reply.y_mm), wire_to_rad(reply.theta_ddeg))


def reply_pose(reply: PoseReply, frame: Pose | None) -> Pose | None:
    """The reference-frame pose in a GGET reply, or in a GET reply given the path frame
    (None without it)."""
    pose = wire_pose(reply)
    if reply.code == "N":
        return pose
    return None if frame is None else compose(frame, pose)


Read = Callable[[str], PoseReply]
"""Reads GET ("Z") or GGET ("N") from the robot; raises LinkFault."""


def rest_poses(course: Course, reply: PoseReply, read: Read
               ) -> tuple[Pose | None, Pose | None] | None:
    """(reference-frame pose, path-frame pose or None) of the rest ``reply`` reports, the
    other of GET and GGET read too when the check wants the path frame; None when that read
    failed (a missed poll) or found the robot no longer at the same rest: the check waits
    for the next status word."""
    if not course.wants_frame():
        return reply_pose(reply, course.frame), None
    try:
        other = read("Z" if reply.code == "N" else "N")
    except LinkFault as fault:
        if fault.reason in RIDE_OUT_REASONS:
            return None
        raise
    if other.status != reply.status:
        return None
    ref, path = (reply, other) if reply.code == "N" else (other, reply)
    return wire_pose(ref), wire_pose(path)


def unsettled_cancel(url: str) -> LinkFault:
    """The report of a CANCEL in doubt that cannot be settled at a rest."""
    return LinkFault("noise", url, "line noise may have reached the robot as CANCEL, and "
                     "what its queued commands did cannot be checked now. The paper dialect "
                     "cannot prevent this on a noisy line: use --dialect checked on both ends")


def check_rest(course: Course, reply: PoseReply, read: Read, url: str) -> None:
    """A status word with a pose arrived, the accepted count as expected (the caller sees to
    that): if it says the robot rests, check that it rests where the work delivered since
    its last rest ends (and, after a path, in that path's frame: GET and GGET read at the
    rest); a failed check is read again and, if that agrees, raised as
    ``LinkFault("noise")`` naming the commands. A read that fails leaves the check to the
    next status word."""
    for attempt in range(2):
        if reply.status & Status.ERROR:  # it may have given up its motion (a bump): the
            doubt = course.doubt  # person acknowledges that; what it did before is
            course.moved()  # unchecked, and a CANCEL in doubt is reported
            if doubt:
                raise unsettled_cancel(url)
            return
        if not reply.status & Status.IDLE:
            return
        poses = rest_poses(course, reply, read)
        if poses is None:
            return
        pose, path_pose = poses
        why = None if pose is None else course.short(pose, path_pose)
        if why is None:
            course.at_rest(pose, path_pose)
            return
        if attempt == 0:
            try:
                reply = read(reply.code)
            except LinkFault as fault:
                if fault.reason in RIDE_OUT_REASONS:
                    return
                raise
    described = course.described()
    course.lost()
    raise LinkFault("noise", url, f"the robot rests {why} where the {described} delivered "
                    "since it was last at rest end: line noise may have reached it as "
                    "CANCEL, or altered one of them. The paper dialect cannot prevent this on "
                    "a noisy line: use --dialect checked on both ends")
