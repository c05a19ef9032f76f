"""The master link: the protocol over one pyserial port, in one dialect, with retries that
neither lose nor double a slow command.

Every read has a deadline (echo timeout, reply timeout plus the wire time of the bytes in
flight), so no call hangs. Transient faults (no echo, wrong echo, bad reply byte, check value,
NAK) lead to a resynchronisation (the line is left quiet for ``resync_s`` so the robot drops any
half-received packet, then the input is flushed) and a resend; after ``attempts`` failures the
exchange raises :class:`LinkFault` naming the port and what failed. A slow command is resent
only when the robot's accepted-command count (status word bits 8..15) shows it did not arrive.
The first exchange on a link is a greeting (GGET) that tells a robot of the other dialect
(:mod:`protocol.hello`). Delivery of slow commands: :mod:`protocol.delivery`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence

from protocol import codec, delivery, hello, wire
from protocol.course import check_rest
from protocol.delivery import Ledger, LinkStats, Transient, deliver, reconcile, refusal
from protocol.dialect import dialect_named
from protocol.errors import DialectMismatch, LinkFault, NotSupported
from protocol.intent import SHOWN_AFTER, Intent, forged_codes
from protocol.packets import (
    PoseReply,
    Query,
    Receipt,
    Request,
    RoomReply,
    Simple,
    TruthReply,
    mnemonic,
)
from protocol.patience import Patience
from protocol.port import PORT_ERRORS, LinkConfig, Port, RobotStatus, open_port
from protocol.translate import poses_from_truth, report_from_reply, to_packet
from robot import commands as c
from robot.frames import Pose
from robot.status import PoseReport

__all__ = ["LinkConfig", "LinkStats", "MasterLink", "RobotStatus"]

class MasterLink:
    """The master's end of the line to one robot.

    ``MasterLink("socket://127.0.0.1:7001")`` opens the port itself; ``port=`` passes an open
    port-like object instead (tests); ``clock``/``sleep`` default to real time.
    Not thread-safe: one thread drives one link.
    """

    def __init__(self, url: str, config: LinkConfig | None = None, *, port: Port | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.url = url
        self.config = config or LinkConfig()
        self.dialect = self.config.dialect
        self._port: Port = port if port is not None else open_port(url, self.config.baud)
        self._clock = clock
        self._sleep = sleep
        self._end = codec.MasterEnd(self.dialect)
        self._byte_s = wire.byte_time_s(self.config.baud)
        self._closed = False
        self._greeted = False
        self._truth_supported: bool | None = (
            None if wire.TRUTH_CODE in self.dialect.queries else False)
        self.stats = LinkStats()
        self.patience = Patience(url)  # failed status reads in a row, shared by their readers
        self.ledger = Ledger()
        self.intent = Intent()
        self._forged = ""  # A commands the robot took from noise, not yet undone
        self.payload_out = False
        self._repairing = False

    # ------------------------------------------------------------------ plumbing

    def now(self) -> float:
        """The link's clock (seconds; virtual on an in-memory line)."""
        return self._clock()

    def close(self) -> None:
        """Close the port (idempotent)."""
        if not self._closed:
            self._closed = True
            with contextlib.suppress(*PORT_ERRORS):
                self._port.close()

    def _closed_fault(self, what: str, exc: Exception | None = None) -> LinkFault:
        detail = f" ({exc})" if exc else ""
        return LinkFault("port-closed", self.url, f"{what}: port closed{detail}")

    def _write(self, data: bytes, what: str) -> None:
        if self._closed:
            raise self._closed_fault(what)
        try:
            self._port.write(data)
        except PORT_ERRORS as exc:
            raise self._closed_fault(what, exc) from None

    def _flush_input(self, what: str, inspect: bool = True) -> None:
        """Drop what arrived outside an exchange. In a forgeable dialect, after a completed
        exchange (``inspect``), look at it first: an A-type byte there is the robot's echo of
        a command it took from noise. (After a fault it is the rest of a broken reply: any
        value at all.)"""
        try:
            waiting = self._port.in_waiting if inspect and self.dialect.forgeable else 0
            if waiting:
                self._suspect(forged_codes(self._port.read(waiting)))
            self._port.reset_input_buffer()
        except PORT_ERRORS as exc:
            raise self._closed_fault(what, exc) from None

    def _suspect(self, codes: str) -> None:
        if codes and self.dialect.forgeable:
            self.stats.forgeries += len(codes)
            self._forged += codes

    def _read(self, size: int, what: str) -> bytes:
        try:
            return self._port.read(size)
        except PORT_ERRORS as exc:
            raise self._closed_fault(what, exc) from None

    def _read_event(self, deadline: float, what: str) -> codec.MasterEvent | None:
        end = self._end
        while True:
            ev = end.next_event()
            if ev is not codec.NEED_DATA:
                return ev
            if self._clock() >= deadline:
                return None
            data = self._read(end.expected(), what)
            if data:
                end.receive_data(data)

    def _quiet_for(self, seconds: float, what: str) -> bool:
        """True when no byte arrives within ``seconds`` (what does is left for the flush)."""
        self._sleep(seconds)
        try:
            return not self._port.in_waiting
        except PORT_ERRORS as exc:
            raise self._closed_fault(what, exc) from None

    def _attempt(self, request: Request) -> codec.Acted | codec.Answered | codec.Reported:
        """One exchange. Raises Transient on a fault, LinkFault when the port is closed."""
        what = mnemonic(request)
        end = self._end
        end.reset()
        self.payload_out = False  # True once this exchange's parameters are on the line
        self._flush_input(what)
        self._undo_forgeries()  # before anything new goes out: CANCEL must not pass unseen
        self.stats.exchanges += 1
        self._write(end.start(request), what)
        cfg = self.config
        ev = self._read_event(self._clock() + cfg.echo_timeout_s + 2 * self._byte_s, what)
        if ev is None:
            raise Transient("no-echo", f"no echo within {cfg.echo_timeout_s:.3f} s")
        if isinstance(ev, codec.Fault):
            self._wrong_byte(request, ev)
            raise Transient(ev.reason, ev.detail)
        if isinstance(ev, codec.Acted):
            return ev
        assert isinstance(ev, codec.Echoed)
        if ev.payload:
            self._write(ev.payload, what)
            self.payload_out = True
        in_flight_s = (len(ev.payload) + end.answer_len(request)) * self._byte_s
        ev = self._read_event(self._clock() + cfg.reply_timeout_s + in_flight_s, what)
        if ev is None:
            end.reset()
            raise Transient("no-reply", f"no reply within {cfg.reply_timeout_s:.3f} s")
        if isinstance(ev, codec.Fault):
            self._wrong_byte(request, ev)
            raise Transient(ev.reason, ev.detail)
        assert isinstance(ev, codec.Answered | codec.Reported)
        if isinstance(ev, codec.Answered) and ev.receipt is not None:
            self.ledger.observe(RobotStatus(ev.receipt.status, ev.receipt.room), check=False)
        return ev

    def _wrong_byte(self, request: Request, fault: codec.Fault) -> None:
        """A wrong echo or reply byte that is an A-type byte may be the robot's echo of a
        command it took from noise. For CANCEL, the one that cannot be undone, find out."""
        byte = fault.byte
        if byte is None or not self.dialect.forgeable or chr(byte) not in wire.A_CODES:
            return
        if chr(byte) != "C" or fault.reason != "wrong-echo" or self._cancelled(request):
            self._suspect(chr(byte))

    def _cancelled(self, sent: Request) -> bool:
        """After the echo 'C' for ``sent``: did the robot act on CANCEL, or was only its echo
        hit? Only a proof of the second counts: a query's reply, whole and checked, right
        behind the echo; or, for a packet with parameters, a robot that swallows a probe GET
        as one of them (it got ``sent`` and waits for the rest). A robot that answers the
        probe was idle: it took CANCEL."""
        what = mnemonic(sent)
        self._sleep(3 * self._byte_s)
        trailing = self._read(64, what) if self._port.in_waiting else b""
        if isinstance(sent, Query):
            if len(trailing) != self.dialect.reply_len(sent.code):
                return True
            _, got, want = self.dialect.check.open(sent.code, trailing)
            return got != want
        if trailing or isinstance(sent, Simple):
            return True
        self._write(b"Z", what)
        deadline = self._clock() + self.config.echo_timeout_s
        while self._clock() < deadline:
            if self._read(1, what):
                return True
        return False

    def _undo_forgeries(self) -> None:
        """Put the robot's modes back to what the master commanded after it took noise for A
        commands; a CANCEL that emptied a FIFO with work in it is a LinkFault("noise")."""
        if not self._forged or self._repairing:
            return
        codes, self._forged = self._forged, ""
        if "C" in codes and self.ledger.suspect_cancel():
            raise delivery.forged_cancel(self.url, self.ledger.at_risk())
        self._repairing = True
        try:
            self.restore(self._status_once())
        finally:
            self._repairing = False

    def restore(self, state: RobotStatus) -> bool:
        """Put a robot in ``state`` back in the modes commanded; True if anything was sent."""
        codes = self.intent.repairs(state.status)
        for code in codes:
            self.stats.repairs += 1
            self._simple(Simple(code))
        return bool(codes)

    def attempt_packet(self, request: Request) -> tuple[int, Receipt | None, bool]:
        """One exchange of a B packet: (reply byte, receipt, clean). Clean: an ACK with no
        byte after it within two byte times (an ACK that was garbage in front of the robot's
        NAK has the NAK behind it). Raises Transient."""
        ev = self._attempt(request)
        assert isinstance(ev, codec.Answered)
        clean = ev.reply == wire.ACK and (
            ev.receipt is not None or self._quiet_for(2 * self._byte_s, mnemonic(request)))
        return ev.reply, ev.receipt, clean

    def resync(self, what: str) -> None:
        """Leave the line quiet for ``resync_s`` (the robot drops any half packet), flush."""
        self._end.reset()
        self._sleep(self.config.resync_s)
        self._flush_input(what, inspect=False)

    def _give_up(self, request: Request, last: Transient) -> LinkFault:
        return last.fault(self.url, mnemonic(request), self.config.attempts)

    def exchange(self, request: Request) -> codec.Acted | codec.Answered | codec.Reported:
        """One exchange with resends after transient faults and NAK (not for slow commands:
        use :meth:`deliver`). Returns the echo of an A command (``paper``), ACK/CAN or the C
        payload; raises LinkFault."""
        self._greet()
        last = Transient("no-echo", "never tried")
        for attempt in range(self.config.attempts):
            if attempt:
                self.stats.resends += 1
            try:
                ev = self._attempt(request)
            except Transient as t:
                self.stats.fault(t.reason)
                last = t
                self.resync(mnemonic(request))
                continue
            if isinstance(ev, codec.Answered) and ev.reply == wire.NAK:
                self.stats.naks += 1
                last = Transient("checksum", "robot answered NAK")
                self.resync(mnemonic(request))
                continue
            self._undo_forgeries()
            return ev
        raise self._give_up(request, last)

    # ------------------------------------------------------------------ greeting

    def _listen(self, request: Query) -> bytes:
        """Write ``request``'s byte and collect what comes back until the line is quiet."""
        what = mnemonic(request)
        self._flush_input(what)
        self.stats.exchanges += 1
        self._write(request.head(), what)
        longest = hello.longest_greeting_reply()
        cfg = self.config
        deadline = self._clock() + cfg.echo_timeout_s + 2 * self._byte_s
        raw = bytearray()
        while not raw and self._clock() < deadline:
            raw += self._read(1, what)
        deadline = self._clock() + cfg.reply_timeout_s + longest * self._byte_s
        while raw and len(raw) < longest and self._clock() < deadline:
            data = self._read(longest - len(raw), what)
            raw += data
            if not data and len(raw) >= hello.shortest_greeting_reply():
                break
        return bytes(raw)

    def _greet(self) -> None:
        """Before the first exchange: one GGET, read until quiet, to find a robot of the other
        dialect at once. Raises DialectMismatch, or the GGET's LinkFault on a dead line."""
        if self._greeted:
            return
        self._greeted = True
        request = Query(hello.GREETING)
        heard: list[str] = []
        last = Transient("no-echo", "never tried")
        for attempt in range(self.config.attempts):
            if attempt:
                self.stats.resends += 1
            raw = self._listen(request)
            end = codec.MasterEnd(self.dialect)
            end.start(request)
            end.receive_data(raw)
            events = [end.next_event(), end.next_event()]
            if isinstance(events[1], codec.Reported):
                assert isinstance(events[1].reply, PoseReply)
                self.ledger.observe(RobotStatus(events[1].reply.status), check=False)
                self.intent.adopt(events[1].reply.status)
                return
            spoken = hello.identify(raw)
            if spoken is not None and spoken is not self.dialect:
                heard.append(spoken.name)
                if len(heard) >= 2:
                    break
            last = hello.greeting_fault(raw, events, self.config)
            self.stats.fault(last.reason)
            self.resync(mnemonic(request))
        if heard:
            robot = dialect_named(heard[-1])
            raise DialectMismatch(self.url, hello.mismatch_message(
                self.url, self.dialect, robot), robot.name)
        raise self._give_up(request, last)

    # ------------------------------------------------------------------ queries

    def room(self) -> RoomReply:
        """FIFO room and status word (W, ``checked`` only)."""
        if wire.ROOM_CODE not in self.dialect.queries:
            raise NotSupported(self.url, f"W (FIFO room): not in the {self.dialect.name} "
                               "dialect")
        ev = self.exchange(Query(wire.ROOM_CODE))
        assert isinstance(ev, codec.Reported) and isinstance(ev.reply, RoomReply)
        self.ledger.observe(RobotStatus(ev.reply.status, ev.reply.room), check=False)
        return ev.reply

    def _status_once(self) -> RobotStatus:
        """One status word: W (with the room) where the dialect has it, else GET (whose type
        byte, unlike GGET's, is no single flip from an A-type byte)."""
        if wire.ROOM_CODE in self.dialect.queries:
            room = self.room()
            return RobotStatus(room.status, room.room)
        reply = self._pose_reply("Z")
        self._check_rest(reply)
        assert self.ledger.known is not None
        return self.ledger.known

    def _pose_reply(self, code: str) -> PoseReply:
        """GET (Z) or GGET (N), its status word noted, not compared with the count."""
        ev = self.exchange(Query(code))
        assert isinstance(ev, codec.Reported) and isinstance(ev.reply, PoseReply)
        self.ledger.observe(RobotStatus(ev.reply.status), check=False)
        return ev.reply

    def _check_rest(self, reply: PoseReply) -> None:
        """``paper``, all sent accepted: if it rests, is it where that work ends (course.py)?"""
        ledger = self.ledger
        if (self.dialect.forgeable and not self._repairing and not ledger.unknown
                and not ledger.mismatch and reply.status >> 8 == ledger.expected):
            check_rest(ledger.course, reply, self._pose_reply, self.url)

    def state(self) -> RobotStatus:
        """The status word (and room, where the dialect tells it), read until it can be
        trusted: once under a CRC; under the paper's 8-bit sum, which passes about 1 in 256
        damaged replies, until two consecutive reads agree on the accepted count."""
        reads = self.dialect.check.trusted_reads
        previous: RobotStatus | None = None
        for _ in range(2 * self.config.attempts):
            reading = self._status_once()
            if reads == 1 or (previous is not None and reading.count == previous.count):
                if self.ledger.expected is None:
                    self.ledger.expected = reading.count
                return reading
            if previous is not None:
                self.stats.fault("count")
            previous = reading
        raise LinkFault("count", self.url, "the accepted count does not read the same "
                        f"twice in {2 * self.config.attempts} reads")

    def pose(self, frame: str = "reference") -> PoseReport:
        """GGET (``reference``) or GET (``path``): the robot's estimated pose and status."""
        ev = self.exchange(Query("N" if frame == "reference" else "Z"))
        assert isinstance(ev, codec.Reported) and isinstance(ev.reply, PoseReply)
        self.ledger.observe(RobotStatus(ev.reply.status))
        reconcile(self)
        self._check_rest(ev.reply)
        return report_from_reply(ev.reply)

    def truth(self) -> tuple[Pose, Pose, int]:
        """(true pose, estimated pose, status word) at full precision, from the emulator's
        diagnostic query Y (``checked`` only). Raises NotSupported when the dialect has no Y
        or the robot never echoes it."""
        if self._truth_supported is False:
            raise NotSupported(self.url, "Y (true pose): not supported by this robot"
                               + ("" if wire.TRUTH_CODE in self.dialect.queries else
                                  f" (no Y in the {self.dialect.name} dialect)"))
        self._greet()
        request = Query(wire.TRUTH_CODE)
        for _ in range(2):
            try:
                ev = self.exchange(request) if self._truth_supported else self._attempt(request)
            except Transient as t:
                self.stats.fault(t.reason)
                self.resync("Y")
                if t.reason != "no-echo":
                    continue
                self.pose()  # alive? raises LinkFault if the line itself is dead
                continue
            assert isinstance(ev, codec.Reported) and isinstance(ev.reply, TruthReply)
            self._truth_supported = True
            true_pose, est_pose = poses_from_truth(ev.reply)
            return true_pose, est_pose, ev.reply.status
        self._truth_supported = False
        raise NotSupported(self.url, "Y (true pose): not supported by this robot (no echo; "
                           "GGET answers)")

    # ------------------------------------------------------------------ commands

    def command(self, cmd: c.Command) -> PoseReport | None:
        """Carry out one command: slow ones through :meth:`deliver`, GET/GGET return the report,
        other fast ones are sent and must be acknowledged (``paper`` A commands: by the status
        word read after them). Raises CommandRefused when the robot refuses."""
        if cmd.slow:
            self.deliver([cmd])
            return None
        if isinstance(cmd, c.Get | c.GGet):
            return self.pose("path" if isinstance(cmd, c.Get) else "reference")
        self.ledger.course.commanded(cmd, self.url)
        request = to_packet(cmd)
        if isinstance(request, Simple):
            self._simple(request)
            return None
        ev = self.exchange(request)
        assert isinstance(ev, codec.Answered)
        if ev.reply == wire.CAN:
            self.stats.cans += 1
            state = (RobotStatus(ev.receipt.status, ev.receipt.room) if ev.receipt
                     else self.state())
            raise refusal(self.url, cmd.mnemonic, state, False)
        return None

    def _simple(self, request: Simple) -> None:
        """An A command: CAN is a refusal; where the robot answers nothing (``paper``) the
        status word read after it must show its effect."""
        ev = self.exchange(request)
        what = mnemonic(request)
        if isinstance(ev, codec.Acted):
            self._confirm_by_status(what, ev.code)
        else:
            assert isinstance(ev, codec.Answered)
            if ev.reply == wire.CAN:
                self.stats.cans += 1
                state = (RobotStatus(ev.receipt.status, ev.receipt.room) if ev.receipt
                         else self.state())
                raise refusal(self.url, what, state, request.code.isdigit())
        self.intent.commanded(request.code)

    def _confirm_by_status(self, what: str, code: str) -> None:
        """After an A command the robot acted on at once: read the status (twice if it does not
        show the effect) and raise the refusal if it still does not."""
        wanted = SHOWN_AFTER[code]
        for _ in range(2):
            state = self._status_once()
            if all(bool(state.status & flag) == on for flag, on in wanted):
                return
        raise refusal(self.url, what, state, code.isdigit())

    def deliver(self, cmds: Sequence[c.Command]) -> RobotStatus:
        """Put the slow commands ``cmds`` (1..MAX_RUN) into the robot's FIFO exactly once, in
        order: as one B packet, or one RUN batch for several. Returns the state after.
        See :class:`protocol.delivery.Delivery`."""
        if not cmds:
            return self.state()
        self._greet()
        reconcile(self)
        after = deliver(self, cmds)
        self._undo_forgeries()
        return after

    @property
    def known(self) -> RobotStatus | None:
        """The last status word (and room) the link read or inferred."""
        return self.ledger.known

