"""Slow commands into the robot's FIFO exactly once and in order, proven by the accepted count.

The status word's bits 8..15 count the slow commands the robot accepted, mod 256. The master
keeps a :class:`Ledger` of what it knows: the last status word, the count it expects, and a
delivery it took on trust. A delivery is *proven* when a status word the master can trust
shows the count moved by n: a ``checked`` receipt (under the CRC) does so in the exchange
itself. In ``paper`` a clean ACK (right echo, one ACK byte, and nothing after it) is taken on
trust, so one slow command costs one exchange; every status word read later (each GGET poll)
checks the count, and a trusted delivery the count does not bear out is sent again, before
anything else, or reported. Any doubt (a fault, NAK, CAN, a garbled reply, a byte after the
ACK) is settled by reading the count (twice under the 8-bit sum) before anything is sent
again: moved by n, delivered (the ACK was lost); unchanged, send again; anything else,
``LinkFault("count")``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

from protocol import wire
from protocol.course import Course
from protocol.dialect import Dialect
from protocol.errors import FAULT_REASONS, LinkFault
from protocol.intent import CANCEL, exposure
from protocol.packets import Params, Receipt, Request, Run, mnemonic
from protocol.port import LinkConfig, RobotStatus
from protocol.translate import to_packet, to_run
from robot.errors import CommandRefused, FifoFull, OutOfRange, WrongMode
from robot.status import Status

if TYPE_CHECKING:
    from robot.commands import Command


class Transient(Exception):
    """One exchange failed in a way a resend may cure (``reason`` of FAULT_REASONS)."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(detail)
        self.reason = reason
        self.detail = detail

    def fault(self, url: str, what: str, attempts: int) -> LinkFault:
        """The LinkFault to raise when this was the last of ``attempts``."""
        return LinkFault(self.reason, url, f"{what}: {FAULT_REASONS[self.reason]} after "
                         f"{attempts} attempts ({self.detail})")


@dataclass
class LinkStats:
    """Counters of one link: exchanges started, resends, faults by reason, NAK and CAN seen,
    ACKs the count proved false, ACKs lost but proved by the count, commands delivered (of
    which on the trust of a clean ACK, ``paper`` only), A commands the robot took from line
    noise (``paper`` only) and the commands sent to undo them."""

    exchanges: int = 0
    resends: int = 0
    faults: dict[str, int] = field(default_factory=dict)
    naks: int = 0
    cans: int = 0
    false_acks: int = 0
    lost_acks: int = 0
    delivered: int = 0
    trusted: int = 0
    forgeries: int = 0
    repairs: int = 0

    def fault(self, reason: str) -> None:
        self.faults[reason] = self.faults.get(reason, 0) + 1


@dataclass(frozen=True, slots=True)
class Trusted:
    """A delivery taken on the trust of a clean ACK: its packet, size, and the count before."""

    request: Params | Run
    n: int
    count0: int


@dataclass(frozen=True, slots=True)
class Returned:
    """A delivery taken on trust that the count refuted, and whose resend failed: the
    commands (the feeder sends them again, before anything else), the count before them,
    and ``unknown``: how many of them may have arrived after all (the resend's fate is open:
    the count settles it), else 0."""

    cmds: list[Command]
    count0: int
    unknown: int


@dataclass
class Ledger:
    """What the master knows of the robot's accepted count (one per link); ``since_idle``:
    commands delivered since a status word last said IDLE (work a CANCEL would lose);
    ``unknown``: commands of a delivery whose fate the link could not find out (the count
    could not be read after it): the count may be ``expected`` or that much more until the
    feeder settles it (:meth:`protocol.feeder.Feeder.settle`), ``unknown_cmds`` those
    commands when the feeder has told them (``sending``: those of the delivery under way);
    ``in_doubt``: commands of the
    delivery being settled now (they may be in the FIFO already); ``course``: where the
    delivered work leaves the robot (``paper``: checked when it rests); ``returned``: a
    refuted delivery the link could not send again, for the feeder to take back."""

    known: RobotStatus | None = None
    expected: int | None = None
    trusted: Trusted | None = None
    mismatch: bool = False
    since_idle: int = 0
    unknown: int = 0
    in_doubt: int = 0

    cancel_in_doubt: bool = False
    delivering: bool = False
    unknown_cmds: list[Command] = field(default_factory=list)
    sending: list[Command] = field(default_factory=list)
    course: Course = field(default_factory=Course)
    returned: Returned | None = None

    def suspect_cancel(self) -> bool:
        """Line noise may have reached the robot as CANCEL: True when work is at risk for
        sure (report it now). With only the delivery being settled at risk, its count read
        decides: ``cancel_in_doubt`` is set and the delivery reports it if it arrived. When
        the rest check can tell whatever such a CANCEL would have emptied (outside a
        delivery), it decides at the next rest instead (``Course.doubt``: nothing is
        delivered until then)."""
        course = self.course
        if (self.unknown and not course.can_settle_cancel(self.unknown_cmds)) or (
                self.since_idle and (self.delivering or not course.can_settle_cancel())):
            return True
        if self.since_idle or self.unknown:
            course.doubt = True
            return False
        if self.in_doubt:
            self.cancel_in_doubt = True
        return False

    def at_risk(self) -> int:
        """Commands that may be in the robot's FIFO now, as far as the master can tell:
        delivered since a status word said IDLE, or in a delivery whose fate is open. A
        CANCEL the robot took from line noise loses up to this many."""
        return self.since_idle + self.in_doubt + self.unknown

    def observe(self, status: RobotStatus, check: bool = True) -> None:
        """A status word arrived. ``check``: compare its count with the expected one (a
        mismatch is settled by :func:`reconcile` before the link does anything else)."""
        room = status.room
        if room is None and self.known is not None and self.known.room is not None:
            room = self.known.room  # a lower bound: the robot only drains its FIFO
        self.known = RobotStatus(status.status, room)
        if status.status & Status.IDLE:
            self.since_idle = 0
        if not check or self.expected is None or self.unknown:
            return
        if status.count == self.expected:
            self.trusted = None
        else:
            self.mismatch = True

    def delivered(self, count0: int, n: int, after: RobotStatus) -> RobotStatus:
        """Record a proven delivery of n commands."""
        self.expected = (count0 + n) % 256
        self.trusted = None
        self.known = after
        self.since_idle += n
        return after


class Line(Protocol):
    """What delivery needs of a master link."""

    url: str
    config: LinkConfig
    dialect: Dialect
    stats: LinkStats
    ledger: Ledger
    payload_out: bool  # the last exchange put its parameters on the line

    def attempt_packet(self, request: Request) -> tuple[int, Receipt | None, bool]: ...

    def resync(self, what: str) -> None: ...

    def state(self) -> RobotStatus: ...

    def restore(self, state: RobotStatus) -> bool: ...


def packet_for(cmds: Sequence[Command], dialect: Dialect) -> Params | Run:
    """One B packet for one slow command, a RUN batch for several. Where noise can forge A
    commands (``paper``), a command whose type byte is one bit flip from CANCEL's (GO: 'G' is
    0x47, 'C' 0x43) goes as a RUN of one: a forged CANCEL empties the FIFO and cannot be
    undone, and RUN's 'X' is one flip from HOLD only, which the master undoes."""
    if len(cmds) == 1:
        packet = to_packet(cmds[0])
        assert isinstance(packet, Params)
        if not dialect.forgeable or CANCEL not in exposure(packet.code):
            return packet
    return to_run(cmds)


def forged_cancel(url: str, at_risk: int) -> LinkFault:
    """The report of a CANCEL that line noise may have made the robot carry out with up to
    ``at_risk`` commands in its FIFO (paper)."""
    return LinkFault("noise", url, "line noise reached the robot as CANCEL; its queued "
                     f"commands (up to {at_risk}) may be gone. The paper dialect cannot "
                     "prevent this on a noisy line: use --dialect checked on both ends")


def refusal(url: str, what: str, state: RobotStatus, manual_move: bool,
            n: int = 1) -> CommandRefused:
    """The robot's refusal as the exception an in-process robot raises, the reason read from
    the status word (and room, where the dialect tells it)."""
    flags = Status(state.status & 0x3F)
    where = f"{url}: {what} refused by the robot"
    if not flags & Status.LOGON:
        return WrongMode(f"{where}: not logged on (LOGON first)")
    if manual_move and not flags & Status.MANUAL:
        return WrongMode(f"{where}: the robot is in AUTO (MANUAL first)")
    if state.room is not None and state.room < n:
        return FifoFull(f"{where}: FIFO full (room {state.room}, needs {n})")
    if state.room is None and (n > 1 or not flags & Status.IDLE):
        return FifoFull(f"{where}: FIFO full (CAN while busy; the paper dialect has no room "
                        "query)")
    return OutOfRange(f"{where}: a value is out of range or not allowed now")


def deliver(line: Line, cmds: Sequence[Command]) -> RobotStatus:
    """Put ``cmds`` (1..MAX_RUN slow commands) into the robot's FIFO exactly once, in order.

    Returns the robot's state after (inferred, ``observed=False``, when a clean ACK was taken
    on trust). Raises CommandRefused (CAN: after a receipt at once; in ``paper`` after a
    second CAN), LinkFault after ``attempts`` failures or when the count moved by neither 0
    nor n."""
    ledger = line.ledger
    if ledger.course.doubt:  # a CANCEL the next rest was to settle: settle it now (the
        line.state()  # status read checks the rest), else report it before more goes
        if ledger.course.doubt:
            raise forged_cancel(line.url, ledger.at_risk())
    request = packet_for(cmds, line.dialect)
    n = len(cmds)
    ledger.sending = list(cmds)
    what = mnemonic(request)
    base = ledger.known if ledger.expected is not None and ledger.known else line.state()
    count0 = ledger.expected if ledger.expected is not None else base.count
    if base.room is not None and base.room < n:
        raise refusal(line.url, what, base, False, n)
    after = _send(line, request, n, count0, base)
    ledger.course.delivered(cmds)
    return after


def _send(line: Line, request: Params | Run, n: int, count0: int,
          base: RobotStatus) -> RobotStatus:
    """Deliver ``request`` (n commands; the count was ``count0`` before). While a try whose
    parameters went out is being settled, its commands count as work a forged CANCEL could
    take (``Ledger.in_doubt``); a try that failed at the echo cannot be in the FIFO."""
    line.ledger.delivering = True
    try:
        return _send_once(line, request, n, count0, base)
    finally:
        line.ledger.in_doubt = 0
        line.ledger.delivering = False


def _send_once(line: Line, request: Params | Run, n: int, count0: int,
               base: RobotStatus) -> RobotStatus:
    ledger, stats = line.ledger, line.stats
    what = mnemonic(request)
    last = Transient("no-echo", "never tried")
    cans = 0
    restored = False
    for attempt in range(line.config.attempts):
        if attempt:
            stats.resends += 1
        reply, receipt, clean, fault = _one_attempt(line, request, what)
        if fault is not None:
            last = fault
        elif reply == wire.NAK:
            last = Transient("checksum", "robot answered NAK")
        elif receipt is not None and reply is not None:
            settled = _by_receipt(line, request, n, count0, reply, receipt)
            if settled is not None:
                return settled
        elif reply == wire.ACK and clean:
            return _trust(ledger, stats, request, n, count0, base)
        ledger.in_doubt = n if line.payload_out else 0
        after = _count_after(line, n, count0)
        delta = (after.count - count0) % 256
        cancelled, ledger.cancel_in_doubt = ledger.cancel_in_doubt, False
        if delta == n:
            if reply != wire.ACK:
                stats.lost_acks += 1
            stats.delivered += n
            ledger.delivered(count0, n, after)
            if cancelled:  # it arrived, and the CANCEL came after it: the next rest
                if not ledger.course.can_settle_cancel(ledger.sending):  # settles it
                    raise forged_cancel(line.url, n)  # where it can tell, else say so now
                ledger.course.doubt = True
            return after
        if delta != 0:
            raise LinkFault("count", line.url,
                            f"{what}: accepted count moved by {delta}, expected {n} or 0")
        ledger.expected = count0
        if reply == wire.ACK:
            stats.false_acks += 1
            last = Transient("bad-reply", "ACK not borne out by the accepted count")
        if reply == wire.CAN:
            cans, restored = _after_can(line, what, after, n, cans, restored)
    raise last.fault(line.url, what, line.config.attempts)


def _after_can(line: Line, what: str, state: RobotStatus, n: int, cans: int,
               restored: bool) -> tuple[int, bool]:
    """A ``paper`` CAN (one byte: the count read ``state`` shows nothing arrived): (CANs that
    count, modes put back). The second that counts raises the refusal; a CAN after a mode
    change the master never saw is not counted once the modes are put back."""
    line.stats.cans += 1
    if not restored and _unseen_forgery(line, state):
        return cans, True
    if cans + 1 >= 2:
        raise refusal(line.url, what, state, False, n)
    return cans + 1, restored


def _unseen_forgery(line: Line, state: RobotStatus) -> bool:
    """After a CAN in ``paper``: did line noise change the robot's modes without the master
    seeing the echo (a forged LOGOFF is then known only by the refusal)? If so, and the
    robot is not in ERROR (LOGON would acknowledge that), put them back: True."""
    if not line.dialect.forgeable or state.status & Status.ERROR:
        return False
    return line.restore(state)


def _count_after(line: Line, n: int, count0: int) -> RobotStatus:
    """The state read that settles a doubtful try of n commands (the count was ``count0``
    before). A count that moved by neither 0 nor n is read once more before it is believed:
    no robot's count does that, but a check value passes a damaged reply now and then (the
    CRC-16 about 1 in 65,536). When a read fails the fate is unknown (``Ledger.unknown``,
    settled later by the count), unless a CANCEL may have been forged meanwhile: that is
    reported at once."""
    ledger = line.ledger
    for _ in range(2):
        try:
            after = line.state()
        except LinkFault:
            ledger.unknown = n  # it may have arrived: only the count can tell, later
            if ledger.cancel_in_doubt:  # and a CANCEL may have emptied it: say so now,
                ledger.cancel_in_doubt = False  # unless the rest after can tell
                if not ledger.course.can_settle_cancel(ledger.sending):
                    raise forged_cancel(line.url, n) from None
                ledger.course.doubt = True
            raise
        if (after.count - count0) % 256 in (0, n):
            break
    return after


def _one_attempt(line: Line, request: Request, what: str
                 ) -> tuple[int | None, Receipt | None, bool, Transient | None]:
    """One try: (reply byte, receipt, clean, None), or (None, None, False, fault) after a
    fault. Resyncs after faults and NAK."""
    try:
        reply, receipt, clean = line.attempt_packet(request)
    except Transient as t:
        line.stats.fault(t.reason)
        line.resync(what)
        return None, None, False, t
    if reply == wire.NAK:
        line.stats.naks += 1
    if reply == wire.NAK or (reply == wire.ACK and not clean):
        line.resync(what)  # the robot may be discarding the rest of a packet
    return reply, receipt, clean, None


def _by_receipt(line: Line, request: Params | Run, n: int, count0: int, reply: int,
                receipt: Receipt) -> RobotStatus | None:
    """A receipt under the CRC settles the delivery when its count says so; None if not."""
    after = RobotStatus(receipt.status, receipt.room)
    moved = (after.count - count0) % 256
    if reply == wire.ACK and moved == n:
        line.stats.delivered += n
        return line.ledger.delivered(count0, n, after)
    if reply == wire.CAN and moved == 0:
        line.stats.cans += 1
        raise refusal(line.url, mnemonic(request), after, False, n)
    return None


def _trust(ledger: Ledger, stats: LinkStats, request: Params | Run, n: int, count0: int,
           base: RobotStatus) -> RobotStatus:
    """Take a clean ACK as delivery; the next status word read checks it."""
    expected = (count0 + n) % 256
    ledger.expected = expected
    ledger.trusted = Trusted(request, n, count0)
    status = (base.status & 0x3F & ~int(Status.IDLE)) | (expected << 8)
    room = None if base.room is None else max(0, base.room - n)
    ledger.known = RobotStatus(status, room, observed=False)
    ledger.since_idle += n
    stats.delivered += n
    stats.trusted += n
    return ledger.known


def reconcile(line: Line) -> None:
    """Settle a count that contradicted the expected one: read it again (trusted); if a
    delivery taken on trust did not arrive, and nothing was sent after it, send it again;
    otherwise raise LinkFault("count")."""
    ledger = line.ledger
    if not ledger.mismatch:
        return
    ledger.mismatch = False
    state = line.state()
    if state.count == ledger.expected:
        ledger.trusted = None
        return
    trusted = ledger.trusted
    if trusted is not None and state.count == trusted.count0:
        line.stats.false_acks += 1
        line.stats.delivered -= trusted.n
        ledger.trusted = None
        ledger.expected = trusted.count0
        ledger.known = state
        cmds = ledger.course.retract(trusted.n)  # the robot never had them: a rest check
        if ledger.course.doubt:  # while they go again must not look for them; and they
            ledger.returned = Returned(cmds, trusted.count0, 0)  # must not go before a
            raise forged_cancel(line.url, ledger.at_risk())  # CANCEL in doubt is settled
        ledger.sending = cmds
        try:
            _send(line, trusted.request, trusted.n, trusted.count0, state)
        except LinkFault:
            ledger.returned = Returned(cmds, trusted.count0, ledger.unknown)
            raise
        ledger.course.delivered(cmds)
        return
    raise LinkFault("count", line.url,
                    f"the accepted count is {state.count}, expected {ledger.expected}: a "
                    "command the robot acknowledged has not arrived")
