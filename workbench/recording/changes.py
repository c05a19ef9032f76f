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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per row, True where any column of float64 ``a`` differs from ``b`` bit for bit (so a
    NaN equals the same NaN; 0.0 and -0.0 differ, which only sends a row more); ``a`` and
    ``b`` (n, k), the result is (n,)."""
    a64 = np.ascontiguousarray(a, dtype=np.float64).view(np.int64)
    b64 = np.ascontiguousarray(b, dtype=np.float64).view(np.int64)
    return np.any(a64 != b64, axis=-1)


@dataclass
class Rows:
    """Rows of one entity: ``sim_s`` (n,) session or robot time, ``wall_s`` (n,) or None,
    ``values`` (n, k) float64."""

    sim_s: np.ndarray
    wall_s: np.ndarray | None
    values: np.ndarray

    def __len__(self) -> int:
        return len(self.sim_s)

    def take(self, keep: np.ndarray) -> Rows:
        return Rows(self.sim_s[keep], None if self.wall_s is None else self.wall_s[keep],
                    self.values[keep])

    @staticmethod
    def join(first: Rows, second: Rows) -> Rows:
        wall = None if first.wall_s is None or second.wall_s is None else \
            np.concatenate([first.wall_s, second.wall_s])
        return Rows(np.concatenate([first.sim_s, second.sim_s]), wall,
                    np.concatenate([first.values, second.values]))


class ChangeFilter:
    """The rows of one entity, batch after batch, thinned to the first and last of each run
    of equal values (module docstring)."""

    def __init__(self) -> None:
        self._last: np.ndarray | None = None  # the value of the last row seen
        self._held: Rows | None = None  # a row equal to its predecessor, not yet sent

    def take(self, rows: Rows) -> Rows:
        """The rows of this batch to send now (a row held from the last batch first, when
        the value changed after it)."""
        if len(rows) == 0:
            return rows
        held, self._held = self._held, None
        batch = rows if held is None else Rows.join(held, rows)
        v = batch.values
        prev = np.empty_like(v)
        prev[1:] = v[:-1]
        if self._last is not None:
            prev[0] = self._last
        changed = differs(v, prev)
        if self._last is None:
            changed[0] = True
        if held is not None:
            changed[0] = False  # equal to the row before it, by why it was held
        keep = changed.copy()
        keep[:-1] |= changed[1:]  # the last of a run, where the next row differs
        if not changed[-1]:
            keep[-1] = False
            self._held = batch.take(np.array([len(batch) - 1]))
        self._last = v[-1].copy()
        return batch.take(keep)

    def close(self) -> Rows | None:
        """The held row, if any: the end of the last run (the recording ends there)."""
        held, self._held = self._held, None
        return held
