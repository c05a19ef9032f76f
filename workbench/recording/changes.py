"""Rows worth sending: an entity's row goes into the recording only where its value changes.

The viewer shows the latest value at or before its time cursor, and draws a plot as straight
lines between the rows it has; a row equal to both of its neighbours adds nothing to either.
So of each run of equal rows only the first and the last are sent: the first because the value
changed there, the last because the next row differs (without it a plot would draw a slope
from the first to the next change). A run's last row is not known to be last until the next
row arrives, so it is held back and sent with the next batch, or at :meth:`ChangeFilter.close`.
Read back with latest-at (each value is the one of the newest row at or before a time), the
thinned rows give exactly the values of every row that was left out.

An idle robot's rows are all equal: nothing is sent until it moves again.

Rows are columns (a tuple of 1-D arrays, one per value), so that an entity's values are
views into the batch they came from: nothing is stacked or copied to be compared, and rows
that are all kept are passed on as they are (a slice when a run of them is).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def changed_rows(columns: Sequence[np.ndarray]) -> np.ndarray:
    """(n,) bool: True where row i differs from row i - 1 in any of ``columns`` (1-D
    float64 arrays of length n, views allowed) bit for bit, so a NaN equals the same NaN
    (0.0 and -0.0 differ, which only sends a row more); row 0 is True."""
    n = len(columns[0])
    out = np.empty(n, dtype=bool)
    out[0] = True
    if n < 2:
        return out
    rest = out[1:]
    scratch = np.empty(n - 1, dtype=bool)
    for i, column in enumerate(columns):
        bits = np.asarray(column, dtype=np.float64).view(np.int64)
        np.not_equal(bits[1:], bits[:-1], out=rest if i == 0 else scratch)
        if i:
            rest |= scratch
    return out


def kept_rows(changed: np.ndarray, before: bool | None) -> tuple[np.ndarray, bool]:
    """Which rows of a block to send, and whether its last row is held back.

    ``changed`` is :func:`changed_rows` of the block. ``before`` says what row 0 is: None,
    the first row ever (sent: the value starts there); else the last row of the block before,
    repeated, which was held back (True: it is sent now if the value changes after it) or
    already sent (False: it is not sent again)."""
    if before is not None and len(changed) < 2:  # nothing new: as it was
        return np.zeros(len(changed), dtype=bool), before
    keep = changed.copy()
    keep[:-1] |= changed[1:]  # the last of a run, where the next row differs
    if before is not None:
        keep[0] = before and bool(changed[1])
    held = not changed[-1]
    if held:
        keep[-1] = False
    return keep, held


@dataclass
class Rows:
    """Rows of one entity: ``sim_s`` (n,) session or robot time (s, or ``timedelta64``),
    ``wall_s`` (n,) (s since the epoch, or ``datetime64``) or None, ``values`` its columns,
    each (n,) float64."""

    sim_s: np.ndarray
    wall_s: np.ndarray | None
    values: tuple[np.ndarray, ...]

    def __len__(self) -> int:
        return len(self.sim_s)

    def take(self, keep: np.ndarray) -> Rows:
        """The rows where ``keep`` (n,) bool is True: the rows themselves when all are, a
        slice (views) when the kept ones are one run, else copies."""
        where = np.flatnonzero(keep)
        if len(where) and where[-1] - where[0] + 1 == len(where):
            return self.slice(int(where[0]), int(where[-1]) + 1)
        return Rows(self.sim_s[where], None if self.wall_s is None else self.wall_s[where],
                    tuple(v[where] for v in self.values))

    def slice(self, start: int, stop: int) -> Rows:
        """Rows ``start`` to ``stop`` (views)."""
        if start == 0 and stop == len(self):
            return self
        return Rows(self.sim_s[start:stop],
                    None if self.wall_s is None else self.wall_s[start:stop],
                    tuple(v[start:stop] for v in self.values))

    @staticmethod
    def join(first: Rows, second: Rows) -> Rows:
        wall = None if first.wall_s is None or second.wall_s is None else \
            np.concatenate([first.wall_s, second.wall_s])
        return Rows(np.concatenate([first.sim_s, second.sim_s]), wall,
                    tuple(np.concatenate([a, b]) for a, b in
                          zip(first.values, second.values, strict=True)))


class ChangeFilter:
    """The rows of one entity, batch after batch, thinned to the first and last of each run
    of equal values (module docstring)."""

    def __init__(self) -> None:
        self._tail: Rows | None = None  # the last row seen (one row)
        self._held = False  # the last row seen was not sent

    def take(self, rows: Rows) -> Rows:
        """The rows of this batch (the rows after the last ones seen) to send now: a row held
        from the last batch first, when the value changed after it."""
        if len(rows) == 0:
            return rows
        if self._tail is None:
            return self.take_block(rows, repeats_last=False)
        return self.take_block(Rows.join(self._tail, rows), repeats_last=True)

    def take_block(self, block: Rows, *, repeats_last: bool) -> Rows:
        """Like :meth:`take`, for a block whose row 0 repeats the last row seen
        (``repeats_last``; a reader that reads one row back, which costs no copy) or is
        the first row ever."""
        before = self._held if repeats_last else None
        keep, self._held = kept_rows(changed_rows(block.values), before)
        last = block.slice(len(block) - 1, len(block))  # copied: not to pin the batch
        self._tail = Rows(last.sim_s.copy(), None if last.wall_s is None else
                          last.wall_s.copy(), tuple(v.copy() for v in last.values))
        return block.take(keep)

    def close(self) -> Rows | None:
        """The held row, if any: the end of the last run (the recording ends there)."""
        held, self._held = self._held, False
        return self._tail if held else None
