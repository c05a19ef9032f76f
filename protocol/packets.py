"""The packets of the wire protocol: frozen dataclasses that validate themselves.

Master -> robot requests: :class:`Simple` (A type), :class:`Params` (B type), :class:`Run`
(B type RUN), :class:`Query` (C type). Robot -> master payloads of C queries:
:class:`PoseReply` (GET/GGET), :class:`RoomReply` (W), :class:`TruthReply` (Y); and the
``checked`` dialect's :class:`Receipt` after A and B packets. All numbers are wire integers
(int16 mm, 0.1 degree, mm/s; int32 um and urad in TruthReply); the translation to the command
vocabulary lives in :mod:`protocol.translate`. Packets know their *body*, the values; the
check value after it is the dialect's (:mod:`protocol.dialect`).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from protocol import wire
from protocol.errors import PacketError
from robot import commands as c


def _check_int16(name: str, value: int) -> None:
    if not isinstance(value, int) or not wire.INT16_MIN <= value <= wire.INT16_MAX:
        raise PacketError(f"{name}={value!r} is not an int16")


def _check_int32(name: str, value: int) -> None:
    if not isinstance(value, int) or not wire.INT32_MIN <= value <= wire.INT32_MAX:
        raise PacketError(f"{name}={value!r} is not an int32")


def _check_uint16(name: str, value: int) -> None:
    if not isinstance(value, int) or not 0 <= value <= 0xFFFF:
        raise PacketError(f"{name}={value!r} is not a uint16")


@dataclass(frozen=True, slots=True)
class Simple:
    """An A-type command: one type byte (LOGON, HOLD, a manual move, ...)."""

    code: str

    def __post_init__(self) -> None:
        if self.code not in wire.A_CODES or len(self.code) != 1:
            raise PacketError(f"{self.code!r} is not an A-type byte")

    def head(self) -> bytes:
        """The command byte the master writes first."""
        return self.code.encode("ascii")

    def body(self) -> bytes:
        """No values: what follows the echo (if anything) is the dialect's."""
        return b""


@dataclass(frozen=True, slots=True)
class Params:
    """A B-type command with int16 parameters (GO, STOP, GOREL, SET, GSET, SPIN, VELOCITY)."""

    code: str
    params: tuple[int, ...]

    def __post_init__(self) -> None:
        count = wire.B_PARAM_COUNTS.get(self.code)
        if count is None or len(self.code) != 1:
            raise PacketError(f"{self.code!r} is not a B-type byte with parameters")
        if len(self.params) != count:
            raise PacketError(f"{self.code}: {len(self.params)} parameters, wants {count}")
        for i, value in enumerate(self.params):
            _check_int16(f"{self.code} parameter {i}", value)

    def head(self) -> bytes:
        return self.code.encode("ascii")

    def body(self) -> bytes:
        """The parameters as int16 LE, without the check value."""
        return wire.pack_int16(self.params)


@dataclass(frozen=True, slots=True)
class Run:
    """RUN (X): a batch of coded slow commands, accepted or refused as a whole."""

    items: tuple[Params, ...]

    def __post_init__(self) -> None:
        if not 1 <= len(self.items) <= wire.MAX_RUN:
            raise PacketError(f"RUN carries {len(self.items)} commands, wants 1..{wire.MAX_RUN}")
        for item in self.items:
            if not isinstance(item, Params) or item.code not in wire.RUN_OPCODES:
                raise PacketError(f"RUN cannot carry {item!r}")

    code = wire.RUN_CODE

    def head(self) -> bytes:
        return self.code.encode("ascii")

    def body(self) -> bytes:
        parts = [wire.pack_int16((len(self.items),))]
        for item in self.items:
            parts.append(item.head() + item.body())
        return b"".join(parts)


@dataclass(frozen=True, slots=True)
class Query:
    """A C-type query: GET (Z), GGET (N), FIFO room (W), true pose (Y)."""

    code: str

    def __post_init__(self) -> None:
        if self.code not in wire.C_CODES or len(self.code) != 1:
            raise PacketError(f"{self.code!r} is not a C-type byte")

    def head(self) -> bytes:
        return self.code.encode("ascii")

    def body(self) -> bytes:
        return b""


Request = Simple | Params | Run | Query
"""Everything the master starts an exchange with."""


@dataclass(frozen=True, slots=True)
class PoseReply:
    """Answer to GET (Z) or GGET (N): x, y in mm, theta in 0.1 degree, status word."""

    code: str
    x_mm: int
    y_mm: int
    theta_ddeg: int
    status: int

    def __post_init__(self) -> None:
        if self.code not in wire.POSE_CODES or len(self.code) != 1:
            raise PacketError(f"{self.code!r} is not GET or GGET")
        _check_int16("x_mm", self.x_mm)
        _check_int16("y_mm", self.y_mm)
        _check_int16("theta_ddeg", self.theta_ddeg)
        _check_uint16("status", self.status)

    def body(self) -> bytes:
        return struct.pack("<hhhH", self.x_mm, self.y_mm, self.theta_ddeg, self.status)

    @classmethod
    def from_body(cls, code: str, body: bytes) -> PoseReply:
        return cls(code, *struct.unpack("<hhhH", body))


@dataclass(frozen=True, slots=True)
class RoomReply:
    """Answer to W: free FIFO slots (0..32767) and the status word."""

    room: int
    status: int

    code = wire.ROOM_CODE

    def __post_init__(self) -> None:
        _check_int16("room", self.room)
        if self.room < 0:
            raise PacketError(f"room={self.room} is negative")
        _check_uint16("status", self.status)

    def body(self) -> bytes:
        return struct.pack("<hH", self.room, self.status)

    @classmethod
    def from_body(cls, code: str, body: bytes) -> RoomReply:
        room, status = struct.unpack("<hH", body)
        return cls(room, status)


@dataclass(frozen=True, slots=True)
class TruthReply:
    """Answer to Y (emulator only): true and estimated pose, int32 in um and urad; status."""

    true_x_um: int
    true_y_um: int
    true_theta_urad: int
    est_x_um: int
    est_y_um: int
    est_theta_urad: int
    status: int

    code = wire.TRUTH_CODE

    def __post_init__(self) -> None:
        for name in ("true_x_um", "true_y_um", "true_theta_urad",
                     "est_x_um", "est_y_um", "est_theta_urad"):
            _check_int32(name, getattr(self, name))
        _check_uint16("status", self.status)

    def body(self) -> bytes:
        return struct.pack(
            "<iiiiiiH", self.true_x_um, self.true_y_um, self.true_theta_urad,
            self.est_x_um, self.est_y_um, self.est_theta_urad, self.status,
        )

    @classmethod
    def from_body(cls, code: str, body: bytes) -> TruthReply:
        return cls(*struct.unpack("<iiiiiiH", body))


Reply = PoseReply | RoomReply | TruthReply
"""Every C-type payload."""


@dataclass(frozen=True, slots=True)
class Receipt:
    """``checked`` only: the robot's answer to an A or B packet with its state after it.

    ``reply`` is ACK (carried out or queued) or CAN (refused; nothing done); ``room`` the free
    FIFO slots, ``status`` the status word (flags and the accepted count) after the packet."""

    reply: int
    room: int
    status: int

    def __post_init__(self) -> None:
        if self.reply not in (wire.ACK, wire.CAN):
            raise PacketError(f"a receipt is ACK or CAN, not 0x{self.reply:02x}")
        _check_int16("room", self.room)
        if self.room < 0:
            raise PacketError(f"room={self.room} is negative")
        _check_uint16("status", self.status)

    def body(self) -> bytes:
        return struct.pack("<BhH", self.reply, self.room, self.status)

    @classmethod
    def from_body(cls, body: bytes) -> Receipt:
        return cls(*struct.unpack("<BhH", body))

REPLY_TYPES: dict[str, type[PoseReply] | type[RoomReply] | type[TruthReply]] = {
    "Z": PoseReply, "N": PoseReply, "W": RoomReply, "Y": TruthReply,
}


def mnemonic(request: Request) -> str:
    """The paper's mnemonic for a request, for messages (``MOVE 3`` for a manual move; a RUN
    of one: its command's)."""
    if isinstance(request, Run) and len(request.items) == 1:
        request = request.items[0]
    code = request.code
    spec = c.COMMANDS.by_code(code)
    if spec is None:
        return wire.EXTRA_MNEMONICS.get(code, code)
    return f"{spec.mnemonic} {spec.wire.index(code) + 1}" if spec.coded else spec.mnemonic
