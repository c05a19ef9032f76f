"""The robot's end of the sans-IO codec (see :mod:`protocol.codec` for the master's end).

No port, no clock: bytes in with ``receive_data``, events out of ``next_event``, bytes to
write out of ``data_to_send``; call :meth:`RobotEnd.tick` once per input poll (the paper's
10 ms tick)::

    end.receive_data(chunk)
    while (ev := end.next_event()) is not NEED_DATA:
        if isinstance(ev, CommandReceived): end.answer_command(accepted, room, status)
        elif isinstance(ev, QueryReceived): end.answer_query(reply_packet)
    end.tick()
    line.write(end.data_to_send())
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from protocol import wire
from protocol.codec import NEED_DATA, Sentinel
from protocol.dialect import PAPER, Dialect
from protocol.errors import CodecStateError, PacketError
from protocol.packets import Params, Query, Receipt, Reply, Request, Run, Simple

# --- robot-end events ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class CommandReceived:
    """A complete, checked A or B packet; answer with ``answer_command``."""

    packet: Simple | Params | Run


@dataclass(frozen=True, slots=True)
class QueryReceived:
    """A C query (echo already queued); answer with ``answer_query``."""

    packet: Query


@dataclass(frozen=True, slots=True)
class Rejected:
    """A packet was malformed (check value, bad confirmation, bad RUN opcode or count).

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


def _run_needed(buf: bytes | bytearray, check_size: int) -> int | str:
    """Bytes a RUN body needs in total given its first bytes, or an error word.

    Returns the total length (body + check value) once it is known; while not yet known, a
    length larger than ``len(buf)`` that is a lower bound."""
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
    return pos + check_size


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

    A master writes nothing after a B packet (or an A command's confirmation) until the robot
    has answered it, so bytes beyond a complete packet in the same poll mean a byte was
    inserted into it: it is NAKed even when its check value holds (one inserted byte shifts
    the packet, and the 8-bit sum passes about 1 in 300 such packets, the CRC 1 in 300,000).

    ``rx_timeout_polls``: quiet polls after which a half-received packet is dropped.
    ``supported``: the type bytes this robot answers (default: every byte of ``dialect``);
    others are noise (never echoed), as a robot without an extension would treat them.
    """

    def __init__(self, rx_timeout_polls: int = 5, supported: str | None = None, *,
                 dialect: Dialect = PAPER) -> None:
        if rx_timeout_polls < 1:
            raise ValueError("rx_timeout_polls must be >= 1")
        self.rx_timeout_polls = rx_timeout_polls
        self.dialect = dialect
        self.supported = dialect.codes if supported is None else supported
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

    def next_event(self) -> RobotEvent | Sentinel:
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
                    if self.dialect.confirm:
                        self._state = _R.CONFIRM
                        continue
                    self._state = _R.ANSWER  # acts on the type byte at once
                    self._pending = Simple(ch)
                    return CommandReceived(self._pending)
                if ch in wire.B_CODES:
                    self._state = _R.PARAMS
                else:
                    self._state = _R.ANSWER
                    self._pending = Query(ch)
                    return QueryReceived(self._pending)
                continue
            if self._state is _R.CONFIRM:
                byte = self._in.pop(0)
                if byte != self.dialect.confirm_byte(self._code):
                    return self._nak("confirmation", f"confirmation byte 0x{byte:02x}")
                if self._in:  # nothing may follow the confirmation before the answer
                    return self._nak("format", f"{len(self._in)} byte(s) after the "
                                     "confirmation")
                self._state = _R.ANSWER
                self._pending = Simple(self._code)
                return CommandReceived(self._pending)
            # PARAMS
            ev = self._take_params()
            if ev is not None:
                return ev

    def _needed(self) -> int | str:
        size = self.dialect.check.size
        if self._code == wire.RUN_CODE:
            return _run_needed(self._body, size)
        return 2 * wire.B_PARAM_COUNTS[self._code] + size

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
        if self._in:  # the master writes nothing more before the answer: a byte was inserted
            return self._nak("format", f"{len(self._in)} byte(s) after the packet")
        body, got, want = self.dialect.check.open(self._code, bytes(self._body))
        if got != want:
            return self._nak("checksum", f"check 0x{got:x}, computed 0x{want:x}")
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

    def answer_command(self, accepted: bool, room: int = 0, status: int = 0) -> None:
        """Reply to the pending CommandReceived: ACK if carried out / queued, CAN if refused.

        ``room`` and ``status`` (the FIFO room and status word after the command) go into the
        receipt of a dialect that has one. An A command of a dialect without confirmation gets
        no reply at all: its echo was the whole exchange."""
        pending = self._pending
        if self._state is not _R.ANSWER or pending is None or isinstance(pending, Query):
            raise CodecStateError("no command is waiting for an answer")
        reply = wire.ACK if accepted else wire.CAN
        d = self.dialect
        if d.receipt:
            receipt = Receipt(reply, max(0, min(room, wire.INT16_MAX)), status & 0xFFFF)
            self._out += d.check.seal(pending.code, receipt.body())
        elif not isinstance(pending, Simple) or d.confirm:
            self._out.append(reply)
        self._state = _R.IDLE
        self._pending = None

    def answer_query(self, reply: Reply) -> None:
        """Write the payload answering the pending QueryReceived."""
        if self._state is not _R.ANSWER or not isinstance(self._pending, Query):
            raise CodecStateError("no query is waiting for an answer")
        if reply.code != self._pending.code:
            raise CodecStateError(f"reply {reply.code} does not answer query {self._pending.code}")
        self._out += self.dialect.check.seal(reply.code, reply.body())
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
