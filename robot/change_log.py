"""Values that change now and then, kept once per change (a telemetry's state and sonar
columns: ``robot.telemetry``)."""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np


class ChangeLog:
    """Values that change now and then, kept once per change: entry ``i`` holds for rows
    ``rows[i]`` up to the next entry's."""

    def __init__(self, width: int) -> None:
        self.width = width
        self.rows: list[int] = []
        self.values: list[bytes] = []  # packed, so that equal means the same bits

    def note(self, row: int, packed: bytes) -> None:
        """The values ``packed`` (``width`` float64s) hold from row ``row`` on (a no-op when
        they hold already)."""
        rows, values = self.rows, self.values
        if values and packed == values[-1]:
            return
        if rows and rows[-1] == row:  # noted again before the row came
            rows.pop()
            values.pop()
            if values and packed == values[-1]:
                return
        rows.append(row)
        values.append(packed)

    def at(self, first: int, n: int) -> np.ndarray:
        """The values of rows ``first`` .. ``first + n - 1``, (n, width) float64 (new)."""
        values, counts = self._entries(first, n)
        return np.repeat(values, counts, axis=0)

    def columns_at(self, first: int, n: int, which: Sequence[int]) -> list[np.ndarray]:
        """Columns ``which`` of :meth:`at`, each (n,) float64 (new, contiguous)."""
        values, counts = self._entries(first, n)
        return [np.repeat(values[:, j], counts) for j in which]

    def _entries(self, first: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The entries that hold for rows ``first`` .. ``first + n - 1``, (k, width), and
        how many of those rows each holds for, (k,)."""
        rows = self.rows
        if not rows:  # nothing noted (rows appended to the inbox alone)
            return np.full((1, self.width), np.nan), np.array([n])
        k0 = max(bisect.bisect_right(rows, first) - 1, 0)
        k1 = max(bisect.bisect_left(rows, first + n), k0 + 1)  # the entries of the rows
        values = np.frombuffer(b"".join(self.values[k0:k1]), dtype=np.float64)
        starts = [max(row - first, 0) for row in rows[k0 + 1:k1]]
        return values.reshape(-1, self.width), np.diff([0, *starts, n])

    def release(self, before: int) -> None:
        """Let go of the entries that hold only for rows before row ``before``."""
        keep = bisect.bisect_right(self.rows, before) - 1
        if keep > 0:
            del self.rows[:keep], self.values[:keep]

    def entries(self, first: int, stop: int, *, holding: bool = False
                ) -> list[tuple[int, bytes]]:
        """The entries noted for rows ``first`` .. ``stop - 1`` (row, packed values), oldest
        first (``holding``: and the one noted before them that holds at row ``first``); an
        entry for row ``stop`` or later may still be noted again."""
        rows = self.rows
        k0 = (max(bisect.bisect_right(rows, first) - 1, 0) if holding
              else bisect.bisect_left(rows, first))
        k1 = bisect.bisect_left(rows, stop)
        return list(zip(rows[k0:k1], self.values[k0:k1], strict=True))

    def extend(self, entries: Sequence[tuple[int, bytes]]) -> None:
        """Add ``entries`` (of :meth:`entries`, for rows after every row noted so far)."""
        for row, packed in entries:
            self.rows.append(row)
            self.values.append(packed)

    def copy(self) -> ChangeLog:
        other = ChangeLog(self.width)
        other.rows, other.values = list(self.rows), list(self.values)
        return other
