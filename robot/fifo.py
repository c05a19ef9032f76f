"""The robot's FIFO command buffer for slow commands (paper 4.1.1)."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator

from robot.commands import Command
from robot.errors import FifoFull


class CommandFifo:
    """A bounded FIFO of slow commands, each numbered by the count of accepted commands.

    ``accepted`` counts every command ever accepted (the status word carries it mod 256), so
    a master that lost an ACK can tell whether its command arrived. A command offered to a
    full FIFO is refused with :class:`FifoFull`, never dropped.
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.accepted = 0
        self._items: deque[tuple[int, Command]] = deque()

    def push(self, command: Command) -> int:
        """Append ``command``; return its sequence number (1 for the first ever accepted)."""
        if len(self._items) >= self.capacity:
            raise FifoFull(
                f"FIFO full ({self.capacity} commands): {command.mnemonic} refused; "
                "wait for the robot to drain it"
            )
        self.accepted += 1
        self._items.append((self.accepted, command))
        return self.accepted

    def pop(self) -> tuple[int, Command]:
        """Remove and return the oldest (sequence number, command)."""
        return self._items.popleft()

    def peek(self) -> tuple[int, Command] | None:
        """The oldest entry without removing it, or None when empty."""
        return self._items[0] if self._items else None

    def clear(self) -> int:
        """Drop every queued command (CANCEL); return how many were dropped."""
        n = len(self._items)
        self._items.clear()
        return n

    @property
    def free(self) -> int:
        """Room left, in commands."""
        return self.capacity - len(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[tuple[int, Command]]:
        return iter(self._items)
