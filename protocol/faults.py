"""An in-memory serial line with fault injection and virtual time, for tests, trials and
benchmarks.

:class:`MemoryLine` looks like a pyserial port to a :class:`protocol.link.MasterLink` (``read``
with ``timeout``, ``write``, ``in_waiting``, ``reset_input_buffer``, ``close``) and drives a
robot-side poll function (e.g. :meth:`protocol.servant.RobotServant.poll`) once per poll
period of *virtual* time. Waiting costs no wall time: a read that must wait advances the
virtual clock, running the robot's polls on the way, so thousands of exchanges run in seconds.
With ``baud`` set, each direction carries one byte per 10 / baud seconds, as a real 8N1 line
(and as the emulator paces its port); without, bytes arrive at once.

Each direction passes through a :class:`FaultyChannel` that damages bytes in two ways:
- at random (:class:`FaultRates`, drawn from a seeded ``numpy.random.Generator``): per byte it
  flips one bit, drops the byte or inserts a random byte before it; per write it may stall
  the line (a delay that holds back everything after it); the line can vanish at a set time;
- by script (:class:`Edit`): a given byte of a direction's stream (counted from the line's
  start) is dropped, replaced, flipped, or has a byte inserted before it, for tests that must
  hit one exchange exactly.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from serial import SerialException

DIRECTIONS = ("to_robot", "to_master")
EDIT_ACTIONS = ("drop", "replace", "insert", "flip")


@dataclass(frozen=True, slots=True)
class FaultRates:
    """Fault probabilities: ``flip``, ``drop``, ``insert`` per byte; ``delay`` per write (the
    line stalls ``delay_s``); ``close_after_s``: the line vanishes at this virtual time."""

    flip: float = 0.0
    drop: float = 0.0
    insert: float = 0.0
    delay: float = 0.0
    delay_s: float = 0.03
    close_after_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("flip", "drop", "insert", "delay"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name}={value!r} must be a probability in 0..1")

    @property
    def damages(self) -> bool:
        """Any per-byte damage at all."""
        return bool(self.flip or self.drop or self.insert)


@dataclass
class FaultCounts:
    """Faults injected so far, and bytes carried."""

    bytes: int = 0
    flips: int = 0
    drops: int = 0
    inserts: int = 0
    delays: int = 0

    def total(self) -> int:
        return self.flips + self.drops + self.inserts + self.delays


def damage(data: bytes, rates: FaultRates, rng: np.random.Generator,
           counts: FaultCounts) -> bytes:
    """``data`` as a noisy line delivers it: per byte, maybe a random byte inserted before it,
    maybe dropped, maybe one bit flipped (each drawn from ``rng``: five uniforms per byte, one
    for each choice, the bit and the inserted byte). Counts what it did."""
    n = len(data)
    counts.bytes += n
    if not rates.damages:
        return data
    u = rng.random((n, 5))
    hit = np.flatnonzero((u[:, 0] < rates.flip) | (u[:, 1] < rates.drop)
                         | (u[:, 2] < rates.insert))
    if not hit.size:
        return data
    out = bytearray()
    done = 0
    for i in hit.tolist():
        out += data[done:i]
        flip, drop, insert, bit, garbage = u[i].tolist()
        if insert < rates.insert:
            out.append(int(garbage * 256))
            counts.inserts += 1
        if drop < rates.drop:
            counts.drops += 1
        elif flip < rates.flip:
            out.append(data[i] ^ (1 << int(bit * 8)))
            counts.flips += 1
        else:
            out.append(data[i])
        done = i + 1
    out += data[done:]
    return bytes(out)


@dataclass(frozen=True, slots=True)
class Edit:
    """A scripted fault: in ``direction`` (``to_robot`` or ``to_master``), the ``count`` bytes
    from index ``at`` (counted over everything carried that way since the line was made) are
    dropped, replaced by ``value``, have bit ``value`` flipped, or get byte ``value`` inserted
    before them (``action``)."""

    direction: str
    at: int
    action: str
    value: int = 0
    count: int = 1

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction {self.direction!r}: one of {', '.join(DIRECTIONS)}")
        if self.action not in EDIT_ACTIONS:
            raise ValueError(f"action {self.action!r}: one of {', '.join(EDIT_ACTIONS)}")
        if self.at < 0 or self.count < 1 or not 0 <= self.value <= 255:
            raise ValueError("at >= 0, count >= 1 and value 0..255, please")

    def hits(self, index: int) -> bool:
        return self.at <= index < self.at + self.count


def apply_edits(data: bytes, start: int, edits: list[Edit]) -> bytes:
    """``data`` (whose first byte has index ``start`` in its direction) after the edits."""
    out = bytearray()
    for i, byte in enumerate(data):
        keep: int | None = byte
        for edit in edits:
            if not edit.hits(start + i):
                continue
            if edit.action == "insert":
                out.append(edit.value)
            elif edit.action == "drop":
                keep = None
            elif edit.action == "replace":
                keep = edit.value
            elif keep is not None:
                keep ^= 1 << (edit.value & 7)
        if keep is not None:
            out.append(keep)
    return bytes(out)


TIME_EPS_S = 1e-9
"""Virtual times this close are the same instant: far above the rounding of a float time after
days of line time (1.5e-11 s at 1e5 s), far below a byte time (1.04e-4 s at 96,000 baud), so a
byte due at ``t`` has arrived at ``t`` however ``t`` was summed."""


class FaultyChannel:
    """One direction of a line: bytes in at a time, bytes out (maybe damaged) at arrival,
    one ``byte_s`` apart when ``byte_s`` > 0 (a chunk's byte i arrives at its start + i
    byte times)."""

    def __init__(self, rates: FaultRates, rng: np.random.Generator, byte_s: float = 0.0
                 ) -> None:
        self.rates = rates
        self.rng = rng
        self.byte_s = byte_s
        self.counts = FaultCounts()
        self.edits: list[Edit] = []
        self._queue: deque[list[Any]] = deque()  # [first arrival, bytes, how many taken]
        self._free_at = 0.0

    def carry(self, data: bytes, now: float) -> None:
        """Send ``data`` at ``now``; it arrives at once (or paced) unless the line stalls."""
        if not data:
            return
        start = self.counts.bytes
        out = damage(data, self.rates, self.rng, self.counts)
        if self.edits:
            out = apply_edits(out, start, self.edits)
        r = self.rates
        at = max(now, self._free_at)
        if r.delay and self.rng.random() < r.delay:
            at += r.delay_s
            self.counts.delays += 1
        if not out:
            return
        self._queue.append([at + self.byte_s, out, 0])
        self._free_at = at + len(out) * self.byte_s

    def next_arrival(self) -> float | None:
        if not self._queue:
            return None
        first, _, taken = self._queue[0]
        return float(first + taken * self.byte_s)

    def take(self, now: float) -> bytes:
        """Every byte that has arrived by ``now``."""
        parts = []
        queue = self._queue
        while queue:
            head = queue[0]
            first, data, taken = head
            if now < first + taken * self.byte_s - TIME_EPS_S:
                break
            arrived = (len(data) if self.byte_s <= 0.0 else min(
                len(data), int((now - first + TIME_EPS_S) / self.byte_s) + 1))
            parts.append(data[taken:arrived])
            if arrived < len(data):
                head[2] = arrived
                break
            queue.popleft()
        return b"".join(parts)


@dataclass
class VirtualClock:
    """Seconds of virtual time; call it to read."""

    t: float = 0.0

    def __call__(self) -> float:
        return self.t


@dataclass
class MemoryLine:
    """A master-side port wired in memory to a robot poll function, in virtual time.

    - ``robot_poll(data) -> bytes``: called once per ``poll_s`` with the bytes that arrived.
    - ``rng``: the fault stream (both directions draw from it); ``rates``: how often.
    - ``baud``: pace both directions to this line speed (None: bytes arrive at once).
    - ``name``: the port's name in messages.
    - ``quiet() -> bool``: optional; True when a poll with no input would change nothing on
      the robot (it has nothing to do and no packet half received). Such polls are counted,
      not run, until the next byte arrives: the same line, much faster in long waits.
    """

    robot_poll: Callable[[bytes], bytes]
    rng: np.random.Generator
    rates: FaultRates = field(default_factory=FaultRates)
    poll_s: float = 0.01
    name: str = "memory://robot"
    timeout: float | None = 0.02
    clock: VirtualClock = field(default_factory=VirtualClock)
    baud: int | None = None
    quiet: Callable[[], bool] | None = None

    def __post_init__(self) -> None:
        byte_s = 10.0 / self.baud if self.baud else 0.0
        self.to_robot = FaultyChannel(self.rates, self.rng, byte_s)
        self.to_master = FaultyChannel(self.rates, self.rng, byte_s)
        self._rx = bytearray()
        self._next_poll = self.poll_s
        self._closed = False
        self.polls = 0

    def script(self, *edits: Edit) -> None:
        """Add scripted faults (indices: see :meth:`carried`)."""
        for edit in edits:
            channel = self.to_robot if edit.direction == "to_robot" else self.to_master
            channel.edits.append(edit)

    def carried(self, direction: str) -> int:
        """Bytes written into ``direction`` so far: the index the next byte will have."""
        channel = self.to_robot if direction == "to_robot" else self.to_master
        return channel.counts.bytes

    # ---------------------------------------------------------------- time

    def _vanished(self) -> bool:
        limit = self.rates.close_after_s
        return self._closed or (limit is not None and self.clock.t >= limit)

    def _skip_quiet_polls(self, until: float) -> None:
        """Count, without running, the polls up to ``until`` that come before the next byte
        for the robot while the robot is quiet: the same poll times, added up one by one as
        :meth:`_advance` adds them, so that skipping changes no poll's time."""
        arrival = self.to_robot.next_arrival()
        last = None
        while self._next_poll <= until and (arrival is None
                                            or self._next_poll < arrival - TIME_EPS_S):
            last = self._next_poll
            self._next_poll += self.poll_s
            self.polls += 1
        if last is not None:
            self.clock.t = max(self.clock.t, last)

    def _advance(self, until: float) -> None:
        """Run the robot's polls up to virtual time ``until``, then collect what arrived."""
        while self._next_poll <= until:
            if self.quiet is not None and self.quiet():
                before = self._next_poll
                self._skip_quiet_polls(until)
                if self._next_poll != before:
                    continue
            self.clock.t = max(self.clock.t, self._next_poll)
            self._next_poll += self.poll_s
            self.polls += 1
            out = self.robot_poll(self.to_robot.take(self.clock.t))
            if not self._vanished():
                self.to_master.carry(out, self.clock.t)
        self.clock.t = max(self.clock.t, until)
        self._rx += self.to_master.take(self.clock.t)

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of virtual time pass."""
        self._advance(self.clock.t + max(0.0, seconds))

    # ---------------------------------------------------------------- port API

    def write(self, data: bytes) -> int:
        if self._vanished():
            raise SerialException(f"{self.name}: line closed")
        self.to_robot.carry(bytes(data), self.clock.t)
        return len(data)

    def read(self, size: int = 1) -> bytes:
        if self._vanished():
            raise SerialException(f"{self.name}: line closed")
        deadline = self.clock.t + (self.timeout or 0.0)
        while len(self._rx) < size:
            arrival = self.to_master.next_arrival()
            t_next = self._next_poll if arrival is None else min(self._next_poll, arrival)
            if t_next > deadline:
                self._advance(deadline)
                break
            self._advance(t_next)
            if self._vanished():
                raise SerialException(f"{self.name}: line closed")
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    @property
    def in_waiting(self) -> int:
        """Bytes that have arrived and not been read."""
        if self._vanished():
            raise SerialException(f"{self.name}: line closed")
        self._rx += self.to_master.take(self.clock.t)
        return len(self._rx)

    def reset_input_buffer(self) -> None:
        self._rx += self.to_master.take(self.clock.t)
        self._rx.clear()

    def close(self) -> None:
        self._closed = True

    @property
    def faults(self) -> FaultCounts:
        """Faults injected in both directions together."""
        a, b = self.to_robot.counts, self.to_master.counts
        return FaultCounts(a.bytes + b.bytes, a.flips + b.flips, a.drops + b.drops,
                           a.inserts + b.inserts, a.delays + b.delays)
