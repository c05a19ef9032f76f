"""The recorder's thinning and trail, batch by batch: however a session's rows are cut into
batches, and whether a batch is read with the row before it or joined to it, the rows sent
are the same, and read back latest-at they give every row (workbench.recording.changes)."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from workbench.recording.changes import ChangeFilter, Rows
from workbench.recording.geometry import TrailSegments


def _runs(draw_values: list[int], lengths: list[int]) -> np.ndarray:
    """(n, 2) float64 rows: runs of equal values (one of a few, NaN among them)."""
    palette = np.array([[0.0, 1.0], [np.nan, 1.0], [2.5, -0.0], [2.5, 0.0], [7.0, np.inf]])
    return np.concatenate([np.repeat(palette[v][None], k, axis=0)
                           for v, k in zip(draw_values, lengths, strict=True)])


def _cuts(n: int, cut_at: list[int]) -> list[tuple[int, int]]:
    edges = sorted({0, n, *(c % (n + 1) for c in cut_at)})
    return list(itertools.pairwise(edges))


def _sent_by_take(values: np.ndarray, cuts: list[tuple[int, int]]) -> list[float]:
    """The times sent when each batch is handed over alone (polled robots)."""
    f, out = ChangeFilter(), []
    t = np.arange(len(values), dtype=np.float64)
    for a, b in cuts:
        out += f.take(Rows(t[a:b], None, (values[a:b, 0], values[a:b, 1]))).sim_s.tolist()
    tail = f.close()
    return out + ([] if tail is None else tail.sim_s.tolist())


def _sent_by_block(values: np.ndarray, cuts: list[tuple[int, int]]) -> list[float]:
    """The times sent when each batch is read with the row before it (telemetry)."""
    f, out = ChangeFilter(), []
    t = np.arange(len(values), dtype=np.float64)
    for a, b in cuts:
        start = a - 1 if a else 0
        block = Rows(t[start:b], None, (values[start:b, 0], values[start:b, 1]))
        out += f.take_block(block, repeats_last=a > 0).sim_s.tolist()
    tail = f.close()
    return out + ([] if tail is None else tail.sim_s.tolist())


@given(st.lists(st.tuples(st.integers(0, 4), st.integers(1, 6)), min_size=1, max_size=12),
       st.lists(st.integers(0, 80), max_size=6))
def test_the_rows_sent_do_not_depend_on_where_batches_are_cut(runs, cut_at):
    values = _runs([v for v, _ in runs], [k for _, k in runs])
    n = len(values)
    whole = _sent_by_take(values, [(0, n)])
    cuts = _cuts(n, cut_at)
    assert _sent_by_take(values, cuts) == whole
    assert _sent_by_block(values, cuts) == whole
    # latest-at, the rows sent give every row, bit for bit; and the last row is there
    sent = np.array(whole, dtype=np.intp)
    at = sent[np.searchsorted(sent, np.arange(n), side="right") - 1]
    assert np.array_equal(values[at].view(np.int64), values.view(np.int64))
    assert sent[-1] == n - 1
    # a row is sent only where the value changes or a run ends
    bits = values.view(np.int64)
    changed = np.ones(n, dtype=bool)
    changed[1:] = (bits[1:] != bits[:-1]).any(axis=1)
    ends = np.ones(n, dtype=bool)
    ends[:-1] = changed[1:]
    assert set(sent.tolist()) == set(np.flatnonzero(changed | ends).tolist())


@given(st.lists(st.integers(0, 40), max_size=5), st.integers(0, 2**32 - 1))
def test_trail_stretches_keep_a_point_per_cm_and_each_batch_end(cut_at, seed):
    rng = np.random.default_rng(seed)
    n = 60
    xy = np.cumsum(rng.choice([0.0, 0.3, 0.7, 1.9], size=(n, 2)), axis=0)
    xy[20:30] = xy[19]  # standing still for a while
    trail = TrailSegments()
    cuts = _cuts(n, cut_at)
    parts = [trail.extend(xy[a:b, 0], xy[a:b, 1]) for a, b in cuts]
    for part, (a, _) in zip(parts[1:], cuts[1:], strict=True):  # each from the last end
        assert len(part) == 0 or np.array_equal(part[0], xy[a - 1])
    joined = np.concatenate([parts[0]] + [p[1:] for p in parts[1:] if len(p)])
    travel = np.cumsum(np.hypot(np.diff(xy[:, 0], prepend=xy[0, 0]),
                                np.diff(xy[:, 1], prepend=xy[0, 1])))
    keep = np.ones(n, dtype=bool)  # the start, each whole cm passed, each batch's end
    keep[1:] = np.floor(travel[1:]) > np.floor(travel[:-1])
    for a, b in cuts:
        moved = a == 0 or travel[b - 1] > travel[a - 1]
        keep[b - 1] |= moved  # a batch in which nothing moved hands out nothing
    assert np.array_equal(joined, xy[keep])
