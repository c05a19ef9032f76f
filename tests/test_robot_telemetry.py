"""Telemetry: columns in numpy arrays, read back from any row, never aliased."""

from __future__ import annotations

import numpy as np
import pytest

from robot.telemetry import BLOCK_ROWS, COLUMNS, WIDTH, Telemetry


@pytest.fixture
def filled() -> tuple[Telemetry, np.ndarray]:
    rows = np.arange((2 * BLOCK_ROWS + 37) * WIDTH, dtype=np.float64).reshape(-1, WIDTH)
    t = Telemetry()
    for row in rows:
        t.append(tuple(row))
    return t, rows


@pytest.mark.parametrize("start", [0, 5, BLOCK_ROWS - 1, BLOCK_ROWS, BLOCK_ROWS + 3,
                                   2 * BLOCK_ROWS, 2 * BLOCK_ROWS + 36, 2 * BLOCK_ROWS + 37,
                                   10**6])
def test_rows_from_any_start_come_back_exactly(filled, start):
    t, rows = filled
    assert np.array_equal(t.table(start), rows[start:])
    assert len(t) == len(rows)


def test_columns_are_named_and_reads_do_not_alias_the_store(filled):
    t, rows = filled
    cols = t.columns()
    assert list(cols) == list(COLUMNS)
    assert np.array_equal(cols["time_s"], rows[:, 0])
    cols["time_s"][0] = -1.0
    assert t.table()[0, 0] == 0.0
    copy = t.copy()
    t.append(tuple(np.zeros(WIDTH)))
    assert len(copy) == len(rows) and len(t) == len(rows) + 1
