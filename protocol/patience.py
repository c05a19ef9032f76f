"""Riding out failed status reads: a status poll that fails is a missed poll, not a dead robot.

On a noisy line an 11-byte status exchange (GET, GGET, W) fails all of its ``attempts`` now
and then (at 5 % damage per byte about 1 in 70 polls): the link raises a transient
:class:`protocol.errors.LinkFault` (no echo, wrong echo, checksum, no reply, bad reply byte).
Nothing was delivered by a status read, so nothing is in doubt: the session retries on the
next period. Only ``limit`` failed reads in a row (by default 5, about 5 s of a dead line)
mean the robot is unreachable: then the fault is raised, its message saying so. A robot that
has never answered a status read is not waited for: its first failure is raised as it is (a
wrong port, a dead line).

One :class:`Patience` per link (``MasterLink.patience``), shared by every reader of the
robot's status on it (the session's GGET poll, the feeder's count and room reads).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from protocol.errors import LinkFault

T = TypeVar("T")

RIDE_OUT_REASONS = frozenset({"no-echo", "wrong-echo", "checksum", "no-reply", "bad-reply"})
"""Link-fault reasons a status read may fail with and be retried on the next period."""


@dataclass
class Patience:
    """Consecutive failed status reads on the link to ``url``: ``in_row`` now, ``missed`` in
    all; ``limit`` in a row raise :class:`LinkFault` ("robot unreachable")."""

    url: str
    limit: int = 5
    in_row: int = 0
    missed: int = 0
    heard: bool = False

    def __post_init__(self) -> None:
        if self.limit < 1:
            raise ValueError("limit must be at least 1")

    def read(self, status_read: Callable[[], T]) -> T | None:
        """Run ``status_read`` (an exchange that delivers nothing: a query); its value, or
        None when it failed transiently, an earlier read succeeded and fewer than ``limit``
        reads in a row have failed. Raises the LinkFault otherwise (any other reason, or a
        robot never heard, at once)."""
        try:
            value = status_read()
        except LinkFault as fault:
            if (not self.heard or type(fault) is not LinkFault
                    or fault.reason not in RIDE_OUT_REASONS):
                raise
            self.missed += 1
            self.in_row += 1
            if self.in_row >= self.limit:
                self.in_row = 0
                raise LinkFault(fault.reason, self.url,
                                f"robot unreachable: {self.limit} status reads in a row "
                                f"failed (the last: {_without_port(fault, self.url)})"
                                ) from None
            return None
        self.in_row = 0
        self.heard = True
        return value


def _without_port(fault: LinkFault, url: str) -> str:
    text = str(fault)
    prefix = f"{url}: "
    return text[len(prefix):] if text.startswith(prefix) else text
