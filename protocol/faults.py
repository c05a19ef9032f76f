"""An in-memory serial line with fault injection and virtual time, for tests and trials.

:class:`MemoryLine` looks like a pyserial port to a :class:`protocol.link.MasterLink` (``read``
with ``timeout``, ``write``, ``reset_input_buffer``, ``close``) and drives a robot-side poll
function (e.g. :meth:`protocol.servant.RobotServant.poll`) once per poll period of *virtual*
time. Waiting costs no wall time: a read that must wait advances the virtual clock, running the
robot's polls on the way, so thousands of exchanges run in seconds.

Each direction passes through a :class:`FaultyChannel` that, per byte and drawn from a seeded
``numpy.random.Generator``, flips one bit, drops the byte or inserts a random byte before it;
per write it may stall the line (a delay that holds back everything after it, as a real line
would), and the line can vanish at a set time.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from serial import SerialException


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
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be a probability")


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


class FaultyChannel:
    """One direction of a line: bytes in at a time, bytes out (maybe damaged) at arrival."""

    def __init__(self, rates: FaultRates, rng: np.random.Generator) -> None:
        self.rates = rates
        self.rng = rng
        self.counts = FaultCounts()
        self._queue: deque[tuple[float, bytes]] = deque()
        self._free_at = 0.0

    def carry(self, data: bytes, now: float) -> None:
        """Send ``data`` at ``now``; it arrives at once unless the line stalls."""
        if not data:
            return
        r = self.rates
        n = len(data)
        self.counts.bytes += n
        out = bytearray()
        if r.flip or r.drop or r.insert:
            u = self.rng.random((n, 3))
            bits = self.rng.integers(0, 8, n)
            garbage = self.rng.integers(0, 256, n)
            for i, byte in enumerate(data):
                if u[i, 2] < r.insert:
                    out.append(int(garbage[i]))
                    self.counts.inserts += 1
                if u[i, 1] < r.drop:
                    self.counts.drops += 1
                    continue
                if u[i, 0] < r.flip:
                    byte ^= 1 << int(bits[i])
                    self.counts.flips += 1
                out.append(byte)
        else:
            out += data
        at = max(now, self._free_at)
        if r.delay and self.rng.random() < r.delay:
            at += r.delay_s
            self.counts.delays += 1
        self._free_at = at
        self._queue.append((at, bytes(out)))

    def next_arrival(self) -> float | None:
        return self._queue[0][0] if self._queue else None

    def take(self, now: float) -> bytes:
        """Every byte that has arrived by ``now``."""
        parts = []
        while self._queue and self._queue[0][0] <= now:
            parts.append(self._queue.popleft()[1])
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
    - ``name``: the port's name in messages.
    """

    robot_poll: Callable[[bytes], bytes]
    rng: np.random.Generator
    rates: FaultRates = field(default_factory=FaultRates)
    poll_s: float = 0.01
    name: str = "memory://robot"
    timeout: float | None = 0.02
    clock: VirtualClock = field(default_factory=VirtualClock)

    def __post_init__(self) -> None:
        self.to_robot = FaultyChannel(self.rates, self.rng)
        self.to_master = FaultyChannel(self.rates, self.rng)
        self._rx = bytearray()
        self._next_poll = self.poll_s
        self._closed = False
        self.polls = 0

    # ---------------------------------------------------------------- time

    def _vanished(self) -> bool:
        limit = self.rates.close_after_s
        return self._closed or (limit is not None and self.clock.t >= limit)

    def _advance(self, until: float) -> None:
        """Run the line and the robot's polls up to virtual time ``until``."""
        while True:
            arrival = self.to_master.next_arrival()
            t_next = self._next_poll if arrival is None else min(self._next_poll, arrival)
            if t_next > until:
                break
            self.clock.t = max(self.clock.t, t_next)
            self._rx += self.to_master.take(self.clock.t)
            if self._next_poll <= self.clock.t:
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
