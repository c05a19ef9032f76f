"""Translation between the command vocabulary (mm, radians, mm/s floats) and wire packets
(int16 mm, 0.1 degree, mm/s). The one place where units are converted for the wire."""

from __future__ import annotations

from collections.abc import Sequence

from protocol import wire
from protocol.errors import PacketError
from protocol.packets import Params, PoseReply, Query, Request, Run, Simple, TruthReply
from robot import commands as c
from robot.errors import OutOfRange
from robot.executive import PoseReport

_A_BY_TYPE: dict[type[c.Command], str] = {
    c.Logon: "L", c.Logoff: "F", c.Manual: "M", c.Auto: "A", c.Hold: "H", c.Start: "S",
    c.Cancel: "C",
}
_A_BY_CODE = {code: cls for cls, code in _A_BY_TYPE.items()}


def _pose(x_mm: float, y_mm: float, theta_rad: float) -> tuple[int, int, int]:
    return wire.mm_to_wire(x_mm), wire.mm_to_wire(y_mm), wire.rad_to_wire(theta_rad)


def to_packet(cmd: c.Command) -> Request:
    """The packet that carries ``cmd``. Raises PacketError for a value the wire can't carry."""
    match cmd:
        case c.Go() | c.GoRel():
            code = "G" if isinstance(cmd, c.Go) else "R"
            return Params(code, (*_pose(cmd.x_mm, cmd.y_mm, cmd.theta_rad),
                                 wire.mm_to_wire(cmd.exit_mm)))
        case c.Stop():
            return Params("Q", _pose(cmd.x_mm, cmd.y_mm, cmd.theta_rad))
        case c.SetPose():
            return Params("T", _pose(cmd.x_mm, cmd.y_mm, cmd.theta_rad))
        case c.GSetPose():
            return Params("U", _pose(cmd.x_mm, cmd.y_mm, cmd.theta_rad))
        case c.Spin():
            return Params("P", (wire.rad_to_wire(cmd.theta_rad),))
        case c.Velocity():
            return Params("V", (round(cmd.speed_mm_s),))
        case c.Get():
            return Query("Z")
        case c.GGet():
            return Query("N")
        case c.ManualMove():
            return Simple(str(cmd.direction))
    code = _A_BY_TYPE.get(type(cmd))
    if code is None:
        raise PacketError(f"{cmd!r} has no wire form")
    return Simple(code)


def to_run(cmds: Sequence[c.Command]) -> Run:
    """A RUN batch carrying the slow commands ``cmds`` (1..MAX_RUN of them)."""
    items = []
    for cmd in cmds:
        packet = to_packet(cmd)
        if not isinstance(packet, Params) or packet.code not in wire.RUN_OPCODES:
            raise PacketError(f"RUN cannot carry {cmd.mnemonic}")
        items.append(packet)
    return Run(tuple(items))


def to_command(packet: Simple | Params) -> c.Command:
    """The command a received A or B packet stands for. Raises OutOfRange for a bad value."""
    code = packet.code
    if isinstance(packet, Simple):
        if code.isdigit():
            return c.ManualMove(int(code))
        return _A_BY_CODE[code]()
    p = packet.params
    match code:
        case "G":
            return c.Go(float(p[0]), float(p[1]), wire.wire_to_rad(p[2]), float(p[3]))
        case "R":
            return c.GoRel(float(p[0]), float(p[1]), wire.wire_to_rad(p[2]), float(p[3]))
        case "Q":
            return c.Stop(float(p[0]), float(p[1]), wire.wire_to_rad(p[2]))
        case "T":
            return c.SetPose(float(p[0]), float(p[1]), wire.wire_to_rad(p[2]))
        case "U":
            return c.GSetPose(float(p[0]), float(p[1]), wire.wire_to_rad(p[2]))
        case "P":
            return c.Spin(wire.wire_to_rad(p[0]))
        case "V":
            return c.Velocity(float(p[0]))
    raise OutOfRange(f"no command for packet {packet!r}")


def pose_reply(code: str, report: PoseReport) -> PoseReply:
    """The wire answer to GET/GGET: mm and 0.1 degree rounded, heading wrapped to +-180."""
    def clamp(v: float) -> int:
        return max(wire.INT16_MIN, min(wire.INT16_MAX, wire.mm_to_wire(v)))

    return PoseReply(code, clamp(report.x_mm), clamp(report.y_mm),
                     wire.heading_to_wire(report.theta_rad), report.status_word & 0xFFFF)


def report_from_reply(reply: PoseReply) -> PoseReport:
    """A PoseReport (mm, radians) from the wire answer."""
    return PoseReport(float(reply.x_mm), float(reply.y_mm), wire.wire_to_rad(reply.theta_ddeg),
                      reply.status)


def _um(v_mm: float) -> int:
    return max(wire.INT32_MIN, min(wire.INT32_MAX, round(v_mm * 1000.0)))


def _urad(v_rad: float) -> int:
    return max(wire.INT32_MIN, min(wire.INT32_MAX, round(v_rad * 1e6)))


def truth_reply(true_pose: tuple[float, float, float], est_pose: tuple[float, float, float],
                status: int) -> TruthReply:
    """The Y answer: poses (mm, rad, unwrapped) as int32 um and urad."""
    return TruthReply(_um(true_pose[0]), _um(true_pose[1]), _urad(true_pose[2]),
                      _um(est_pose[0]), _um(est_pose[1]), _urad(est_pose[2]), status & 0xFFFF)


def poses_from_truth(reply: TruthReply) -> tuple[tuple[float, float, float],
                                                 tuple[float, float, float]]:
    """(true pose, estimated pose) in mm and radians from a Y answer."""
    return ((reply.true_x_um / 1000.0, reply.true_y_um / 1000.0, reply.true_theta_urad / 1e6),
            (reply.est_x_um / 1000.0, reply.est_y_um / 1000.0, reply.est_theta_urad / 1e6))

