"""Translation between the command vocabulary (mm, radians, mm/s floats) and wire packets
(int16 mm, 0.1 degree, mm/s; int32 um and urad in the Y answer). The scaling itself is
:mod:`robot.units`' (re-exported by :mod:`protocol.wire`); this module picks the packet and
clamps to the integer ranges."""

from __future__ import annotations

from collections.abc import Sequence

from protocol import wire
from protocol.errors import PacketError
from protocol.packets import Params, PoseReply, Query, Request, Run, Simple, TruthReply
from robot import commands as c
from robot import units
from robot.errors import OutOfRange
from robot.status import PoseReport


def to_packet(cmd: c.Command) -> Request:
    """The packet that carries ``cmd`` (its declaration says which kind and code). Raises
    PacketError for a value the wire can't carry."""
    spec = cmd.spec
    kind = spec.wire_kind
    if kind == "B":
        return Params(spec.wire, spec.to_wire(cmd))
    if kind == "C":
        return Query(spec.wire)
    return Simple(spec.code_of(cmd))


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
    spec = c.COMMANDS.by_code(packet.code)
    if spec is None or spec.wire_kind == "C":
        raise OutOfRange(f"no command for packet {packet!r}")
    return spec.from_wire(packet.code, packet.params if isinstance(packet, Params) else ())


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
    return max(wire.INT32_MIN, min(wire.INT32_MAX, units.mm_to_wire_um(v_mm)))


def _urad(v_rad: float) -> int:
    return max(wire.INT32_MIN, min(wire.INT32_MAX, units.rad_to_wire_urad(v_rad)))


def truth_reply(true_pose: tuple[float, float, float], est_pose: tuple[float, float, float],
                status: int) -> TruthReply:
    """The Y answer: poses (mm, rad, unwrapped) as int32 um and urad."""
    return TruthReply(_um(true_pose[0]), _um(true_pose[1]), _urad(true_pose[2]),
                      _um(est_pose[0]), _um(est_pose[1]), _urad(est_pose[2]), status & 0xFFFF)


def poses_from_truth(reply: TruthReply) -> tuple[tuple[float, float, float],
                                                 tuple[float, float, float]]:
    """(true pose, estimated pose) in mm and radians from a Y answer."""
    um, urad = units.wire_um_to_mm, units.wire_urad_to_rad
    return ((um(reply.true_x_um), um(reply.true_y_um), urad(reply.true_theta_urad)),
            (um(reply.est_x_um), um(reply.est_y_um), urad(reply.est_theta_urad)))

