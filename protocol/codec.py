"""Sans-IO codec for both ends of the wire protocol, in the style of h11.

No port, no clock: bytes go in with ``receive_data``, events come out of ``next_event``, and the
bytes to write come out of ``data_to_send``. The robot end counts time in polls: call
:meth:`RobotEnd.tick` once per input poll (the paper's 10 ms tick).

Robot end::

    end.receive_data(chunk)
    while (ev := end.next_event()) is not NEED_DATA:
        if isinstance(ev, CommandReceived): end.answer_command(accepted=...)
        elif isinstance(ev, QueryReceived): end.answer_query(reply_packet)
    end.tick()
    line.write(end.data_to_send())

Master end::

    line.write(end.start(request))          # the command byte
    ... end.receive_data(chunk); ev = end.next_event()
    Echoed -> line.write(ev.payload); then Answered (ACK/NAK/CAN) or Reported (C payload);
    Fault(reason) on a wrong echo, a bad reply byte or a checksum error.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from protocol import wire
from protocol.errors import CodecStateError, PacketError
from protocol.packets import (
    REPLY_TYPES,
    Params,
    Query,
    Reply,
    Request,
    Run,
    Simple,
)


class _Sentinel(Enum):
    NEED_DATA = "NEED_DATA"


NEED_DATA = _Sentinel.NEED_DATA

RESERVED_STATUS_BITS = 0x00C0
"""Status word bits 6 and 7 are always zero; a reply with them set is damaged."""
"""Returned by ``next_event`` when no complete event is buffered."""


# --- robot-end events ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class CommandReceived:
    """A complete, checksummed A or B packet; answer with ``answer_command``."""

    packet: Simple | Params | Run


@dataclass(frozen=True, slots=True)
class QueryReceived:
    """A C query (echo already queued); answer with ``answer_query``."""

    packet: Query


@dataclass(frozen=True, slots=True)
class Rejected:
    """A packet was malformed (checksum, bad confirmation, bad RUN opcode or count).

    NAK is queued; the robot ignores input until a poll passes with the line quiet."""

    code: str
    reason: str
    detail: str = ""


@dataclass(frozen=True, slots=True)
class Abandoned:
    """A packet stopped arriving mid-way; after ``rx_timeout_polls`` quiet polls it is dropped."""

    code: str
    received: int


@dataclass(frozen=True, slots=True)
class Noise:
    """A byte that starts no exchange arrived while idle; it is ignored (no echo)."""

    byte: int


RobotEvent = CommandReceived | QueryReceived | Rejected | Abandoned | Noise


class _R(Enum):
    IDLE = "idle"
    CONFIRM = "confirm"
    PARAMS = "params"
    ANSWER = "answer"
    DISCARD = "discard"


def _run_needed(buf: bytes | bytearray) -> int | str:
    """Bytes a RUN body needs in total given its first bytes, or an error word.

    Returns the total length (body + checksum) once it is known; while not yet known, a length
    larger than ``len(buf)`` that is a lower bound."""
    if len(buf) < 2:
        return 2
    (n,) = wire.unpack_int16(bytes(buf[:2]))
    if not 1 <= n <= wire.MAX_RUN:
        return f"RUN count {n} outside 1..{wire.MAX_RUN}"
    pos = 2
    for _ in range(n):
        if pos >= len(buf):
            return pos + 1
        op = chr(buf[pos])
        if op not in wire.RUN_OPCODES:
            return f"RUN opcode 0x{buf[pos]:02x} is not one of {wire.RUN_OPCODES}"
        pos += 1 + 2 * wire.B_PARAM_COUNTS[op]
        if pos > len(buf):
            return pos
    return pos + 1


def _parse_run(body: bytes) -> Run:
    (n,) = wire.unpack_int16(body[:2])
    items = []
    pos = 2
    for _ in range(n):
        op = chr(body[pos])
        count = wire.B_PARAM_COUNTS[op]
        items.append(Params(op, wire.unpack_int16(body[pos + 1 : pos + 1 + 2 * count])))
        pos += 1 + 2 * count
    return Run(tuple(items))


class RobotEnd:
    """The robot's side of the line. Never raises on any input byte sequence.

    ``rx_timeout_polls``: quiet polls after which a half-received packet is dropped.
    ``supported``: the type bytes this robot answers; others are noise (never echoed), as a
    robot without an extension would treat them.
    """

    def __init__(self, rx_timeout_polls: int = 5, supported: str = wire.ALL_CODES) -> None:
        if rx_timeout_polls < 1:
            raise ValueError("rx_timeout_polls must be >= 1")
        self.rx_timeout_polls = rx_timeout_polls
        self.supported = supported
        self._in = bytearray()
        self._out = bytearray()
        self._state = _R.IDLE
        self._code = ""
        self._body = bytearray()
        self._pending: Request | None = None
        self._fresh = False
        self._quiet_polls = 0

    @property
    def state(self) -> str:
        """``idle``, ``confirm``, ``params``, ``answer`` or ``discard``."""
        return self._state.value

    def receive_data(self, data: bytes) -> None:
        """Bytes that arrived on the line since the last call."""
        if data:
            self._in += data
            self._fresh = True

    def data_to_send(self) -> bytes:
        """Bytes to write on the line (echoes, replies), drained."""
        out = bytes(self._out)
        self._out.clear()
        return out

    def _nak(self, reason: str, detail: str = "") -> Rejected:
        self._out.append(wire.NAK)
        ev = Rejected(self._code, reason, detail)
        self._state = _R.DISCARD
        self._in.clear()
        self._body.clear()
        return ev

    def next_event(self) -> RobotEvent | _Sentinel:
        """The next event from the buffered bytes, or NEED_DATA."""
        while True:
            if self._state is _R.ANSWER:
                return NEED_DATA
            if self._state is _R.DISCARD:
                self._in.clear()
                return NEED_DATA
            if not self._in:
                return NEED_DATA
            if self._state is _R.IDLE:
                byte = self._in.pop(0)
                ch = chr(byte)
                if ch not in self.supported:
                    return Noise(byte)
                self._code = ch
                self._body.clear()
                self._quiet_polls = 0
                self._out.append(byte)
                if ch in wire.A_CODES:
                    self._state = _R.CONFIRM
                elif ch in wire.B_CODES:
                    self._state = _R.PARAMS
                else:
                    self._state = _R.ANSWER
                    self._pending = Query(ch)
                    return QueryReceived(self._pending)
                continue
            if self._state is _R.CONFIRM:
                byte = self._in.pop(0)
                if byte != wire.confirm_byte(self._code):
                    return self._nak("confirmation", f"confirmation byte 0x{byte:02x}")
                self._state = _R.ANSWER
                self._pending = Simple(self._code)
                return CommandReceived(self._pending)
            # PARAMS
            ev = self._take_params()
            if ev is not None:
                return ev

    def _needed(self) -> int | str:
        if self._code == wire.RUN_CODE:
            return _run_needed(self._body)
        return 2 * wire.B_PARAM_COUNTS[self._code] + 1

    def _take_params(self) -> RobotEvent | None:
        """Move parameter bytes into the body; an event once it is complete or bad."""
        while True:
            needed = self._needed()
            if isinstance(needed, str):
                return self._nak("format", needed)
            if len(self._body) >= needed:
                break
            if not self._in:
                return None
            take = needed - len(self._body)
            self._body += self._in[:take]
            del self._in[:take]
        body = bytes(self._body[:-1])
        if wire.checksum(body) != self._body[-1]:
            return self._nak("checksum")
        try:
            packet: Params | Run
            if self._code == wire.RUN_CODE:
                packet = _parse_run(body)
            else:
                packet = Params(self._code, wire.unpack_int16(body))
        except (PacketError, KeyError, IndexError) as exc:  # defensive: never crash
            return self._nak("format", str(exc))
        self._state = _R.ANSWER
        self._pending = packet
        self._body.clear()
        return CommandReceived(packet)

    def answer_command(self, accepted: bool) -> None:
        """Reply to the pending CommandReceived: ACK if carried out / queued, CAN if refused."""
        if self._state is not _R.ANSWER or isinstance(self._pending, Query):
            raise CodecStateError("no command is waiting for an answer")
        self._out.append(wire.ACK if accepted else wire.CAN)
        self._state = _R.IDLE
        self._pending = None

    def answer_query(self, reply: Reply) -> None:
        """Write the payload answering the pending QueryReceived."""
        if self._state is not _R.ANSWER or not isinstance(self._pending, Query):
            raise CodecStateError("no query is waiting for an answer")
        if reply.code != self._pending.code:
            raise CodecStateError(f"reply {reply.code} does not answer query {self._pending.code}")
        self._out += reply.payload()
        self._state = _R.IDLE
        self._pending = None

    def ignore_query(self) -> None:
        """Leave the pending query unanswered (the echo already went out)."""
        if self._state is _R.ANSWER and isinstance(self._pending, Query):
            self._state = _R.IDLE
            self._pending = None

    def tick(self) -> Abandoned | None:
        """One input poll has passed: drop stale half-packets, leave the discard state."""
        fresh, self._fresh = self._fresh, False
        if self._state is _R.DISCARD:
            if not fresh:
                self._state = _R.IDLE
            return None
        if self._state in (_R.CONFIRM, _R.PARAMS):
            if fresh:
                self._quiet_polls = 0
                return None
            self._quiet_polls += 1
            if self._quiet_polls >= self.rx_timeout_polls:
                ev = Abandoned(self._code, len(self._body))
                self._state = _R.IDLE
                self._body.clear()
                return ev
        return None


# --- master-end events -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Echoed:
    """The robot echoed the command byte; write ``payload`` (may be empty for C queries)."""

    code: str
    payload: bytes


@dataclass(frozen=True, slots=True)
class Answered:
    """The reply byte after an A or B packet: ACK, NAK or CAN."""

    reply: int


@dataclass(frozen=True, slots=True)
class Reported:
    """The checksummed payload of a C query."""

    reply: Reply


@dataclass(frozen=True, slots=True)
class Fault:
    """The exchange broke: ``reason`` is ``wrong-echo``, ``bad-reply`` or ``checksum``."""

    reason: str
    detail: str


MasterEvent = Echoed | Answered | Reported | Fault


class _M(Enum):
    IDLE = "idle"
    ECHO = "echo"
    REPLY = "reply"
    PAYLOAD = "payload"


class MasterEnd:
    """The master's side of one exchange at a time. Never raises on any input bytes."""

    def __init__(self) -> None:
        self._in = bytearray()
        self._state = _M.IDLE
        self._request: Request | None = None

    @property
    def state(self) -> str:
        """``idle``, ``echo``, ``reply`` or ``payload``."""
        return self._state.value

    @property
    def request(self) -> Request | None:
        return self._request

    def start(self, request: Request) -> bytes:
        """Begin an exchange; returns the command byte to write."""
        if self._state is not _M.IDLE:
            raise CodecStateError(f"exchange {self._request} still under way")
        self._in.clear()
        self._request = request
        self._state = _M.ECHO
        return request.head()

    def reset(self) -> None:
        """Abandon the exchange under way (after a timeout) and drop buffered bytes."""
        self._in.clear()
        self._state = _M.IDLE
        self._request = None

    def receive_data(self, data: bytes) -> None:
        """Bytes read from the line. Bytes arriving while idle are dropped."""
        if self._state is not _M.IDLE:
            self._in += data

    def expected(self) -> int:
        """Bytes still needed for the next event (at least 1 while an exchange is open)."""
        if self._state is _M.IDLE or self._request is None:
            return 0
        if self._state is _M.PAYLOAD:
            return max(1, wire.C_PAYLOAD_LEN[self._request.code] - len(self._in))
        return 1

    def next_event(self) -> MasterEvent | _Sentinel:
        """The next event, or NEED_DATA."""
        req = self._request
        if self._state is _M.IDLE or req is None or not self._in:
            return NEED_DATA
        if self._state is _M.ECHO:
            byte = self._in.pop(0)
            if byte != ord(req.code):
                self.reset()
                return Fault("wrong-echo", f"sent {req.code!r}, got 0x{byte:02x}")
            self._state = _M.PAYLOAD if isinstance(req, Query) else _M.REPLY
            return Echoed(req.code, req.payload())
        if self._state is _M.REPLY:
            byte = self._in.pop(0)
            self.reset()
            if byte in wire.REPLY_BYTES:
                return Answered(byte)
            return Fault("bad-reply", f"{req.code}: reply byte 0x{byte:02x}")
        need = wire.C_PAYLOAD_LEN[req.code]
        if len(self._in) < need:
            return NEED_DATA
        data = bytes(self._in[:need])
        self.reset()
        if wire.checksum(data[:-1]) != data[-1]:
            return Fault("checksum", f"{req.code}: checksum 0x{data[-1]:02x}, "
                         f"computed 0x{wire.checksum(data[:-1]):02x}")
        try:
            reply = REPLY_TYPES[req.code].from_body(req.code, data[:-1])
        except PacketError as exc:
            return Fault("checksum", f"{req.code}: {exc}")
        if reply.status & RESERVED_STATUS_BITS:
            return Fault("checksum",
                         f"{req.code}: reserved status bits set in 0x{reply.status:04x}")
        return Reported(reply)
