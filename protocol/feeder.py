"""Keeping a robot's FIFO fed from a master-side outbox, exactly once and in order.

:class:`Feeder` sits on one :class:`protocol.link.MasterLink`. Each :meth:`Feeder.step` sends
as many queued slow commands as the robot has room for (one B packet, or one RUN batch),
verified by the robot's accepted-command count (:mod:`protocol.delivery`). A batch whose fate
is unknown (the link failed while verifying) is settled by the count before anything else is
sent, so a command is never sent twice. Under line noise the batch shrinks (long packets are
likelier to be hit) and grows back while deliveries succeed.

The room comes from the robot where the dialect tells it (``checked``: W and every receipt).
A ``paper`` robot has no room query: the feeder sends batches of its current size and learns
a full FIFO from CAN, then halves the batch, and at one command waits ``full_retry_s`` before
it asks again (a full FIFO holds seconds of driving).
"""

from __future__ import annotations

import math
from collections import deque

from protocol import wire
from protocol.errors import LinkFault
from protocol.link import MasterLink
from protocol.port import RobotStatus
from robot.commands import Command
from robot.errors import FifoFull

FATAL_REASONS = ("port-closed", "count", "dialect")
"""Link faults a retry cannot cure: the feeder raises them at once."""
REPORTED_REASONS = ("noise",)
"""Link faults the session must hear of (a forged CANCEL: what it emptied is gone), raised
once the batch in doubt is kept for the accepted count to settle, so that it is never sent
twice."""


class Feeder:
    """The outbox of one robot and the logic that drains it into the robot's FIFO.

    ``max_batch``: most commands per RUN packet. ``max_failures``: consecutive failed
    deliveries at batch size 1 before the link fault is raised to the caller.
    ``full_retry_s``: after a ``paper`` robot refused one command as FIFO full, how long to
    wait before offering it again."""

    def __init__(self, link: MasterLink, max_batch: int = 16, max_failures: int = 2,
                 full_retry_s: float = 0.5) -> None:
        if not 1 <= max_batch <= wire.MAX_RUN:
            raise ValueError(f"max_batch must be in 1..{wire.MAX_RUN}")
        self.link = link
        self.outbox: deque[Command] = deque()
        self.max_batch = max_batch
        self.batch = max_batch
        self.max_failures = max_failures
        self.full_retry_s = full_retry_s
        self._unverified = 0
        self._count0 = 0
        self._failures = 0
        self._retry_at = -math.inf
        self._stale = False

    @property
    def known(self) -> RobotStatus | None:
        """The link's last known state of the robot (status word, room where known)."""
        return self.link.known

    def pending(self) -> int:
        """Commands not yet confirmed in the robot's FIFO."""
        return len(self.outbox)

    @property
    def unsettled(self) -> bool:
        """A batch whose arrival the accepted count has not yet confirmed or refuted."""
        return self._unverified > 0

    def settle(self) -> bool:
        """Find out, from the accepted count, whether a batch of unknown fate arrived; False
        while it stays unknown (the count read failed: a missed poll, tried again next
        step, :mod:`protocol.patience`)."""
        self._take_back()
        k = self._unverified
        if not k:
            return True
        state = self.link.patience.read(self.link.state)
        if state is not None and (state.count - self._count0) % 256 not in (0, k):
            state = self.link.patience.read(self.link.state)  # no robot's count does that:
            # a check value passed a damaged reply (the CRC-16 about 1 in 65,536)? read again
        if state is None:
            return False
        delta = (state.count - self._count0) % 256
        if delta == k:
            self.link.ledger.course.delivered([self.outbox.popleft() for _ in range(k)])
            self.link.stats.lost_acks += 1
            self.link.stats.delivered += k
            self.link.ledger.delivered(self._count0, k, state)
        elif delta != 0:
            raise LinkFault("count", self.link.url,
                            f"accepted count moved by {delta}, expected {k} or 0")
        else:
            self.link.ledger.expected = self._count0
        self._unverified = 0
        self.link.ledger.unknown = 0
        self.link.ledger.unknown_cmds = []
        return True

    def _take_back(self) -> bool:
        """A delivery the link took on trust, the count refuted and its resend failed
        (``Ledger.returned``): its commands go back to the front of the outbox, their fate
        left for the count to settle when the resend's is open. True if there was one."""
        back = self.link.ledger.returned
        if back is None:
            return False
        self.link.ledger.returned = None
        self.outbox.extendleft(reversed(back.cmds))
        if back.unknown:
            self._unverified = len(back.cmds)
            self._count0 = back.count0
            self.link.ledger.unknown_cmds = list(back.cmds)
        return True

    def _room(self, refresh: bool) -> tuple[int, int]:
        """(room to fill, the accepted count before) from the link's knowledge, read afresh
        when asked or when it says there is none; no room when that read failed (a missed
        poll)."""
        known = self.link.known
        if (known is None or self.link.ledger.expected is None or refresh or self._stale
                or known.room == 0):
            read = self.link.patience.read(self.link.state)
            if read is None:
                return 0, 0
            known = read
            self._stale = False
        expected = self.link.ledger.expected
        count0 = known.count if expected is None else expected
        return (self.batch if known.room is None else known.room), count0

    def step(self, refresh: bool = False) -> int:
        """Deliver one batch if there is room; return how many commands went into the FIFO.

        ``refresh``: ask for the room even if the last known state says there is none (the
        robot drains its FIFO as it drives). Raises LinkFault when the link is beyond repair,
        robot.errors.CommandRefused when the robot refuses (e.g. not logged on)."""
        if not self.settle() or not self.outbox or self.link.now() < self._retry_at:
            return 0
        if self.link.ledger.course.doubt:  # a CANCEL in doubt: nothing goes before the
            self.link.patience.read(self.link.state)  # rest settles it (the status read
            if self.link.ledger.course.doubt:  # checks it when the robot rests)
                return 0
        room, count0 = self._room(refresh)
        k = min(len(self.outbox), room, self.batch)
        if k == 0 or self.link.ledger.course.doubt:  # (that read may have seen a 'C')
            return 0
        batch = [self.outbox[i] for i in range(k)]
        try:
            self.link.deliver(batch)
        except FifoFull:
            if self.link.known is None or self.link.known.room is not None:
                raise
            self.batch = max(1, k // 2)  # paper: a full FIFO learned from CAN
            if k == 1:
                self._retry_at = self.link.now() + self.full_retry_s
            return 0
        except LinkFault as fault:
            if fault.reason in FATAL_REASONS:
                raise
            if self._take_back():  # settling an earlier delivery failed: this batch
                if fault.reason in REPORTED_REASONS:  # never went out
                    raise
                return 0
            self._unverified = k  # its fate is open: the count settles it before a resend
            self._count0 = count0
            self.link.ledger.unknown_cmds = batch
            if fault.reason in REPORTED_REASONS:
                raise
            self._failures = self._failures + 1 if self.batch == 1 else 0
            self.batch = max(1, self.batch // 2)
            if self._failures >= self.max_failures:
                raise
            return 0
        for _ in range(k):
            self.outbox.popleft()
        self._failures = 0
        self.batch = min(self.max_batch, self.batch + 1)
        return k

    def discard(self) -> None:
        """Drop every command still waiting on the PC (the robot's CANCEL empties its FIFO,
        and the outbox is the FIFO's master-side part). A batch of unknown fate is forgotten
        with it, and the room is read afresh before the next delivery."""
        self.outbox.clear()
        self._unverified = 0
        self.link.ledger.unknown = 0
        self.link.ledger.unknown_cmds = []
        self._stale = True
