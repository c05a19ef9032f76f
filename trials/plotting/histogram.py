"""Bin edges for histograms of small samples (tens of trial runs), at nice numbers."""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np

from trials.plotting.errors import PlotArgumentError, PlotDataError
from trials.plotting.ticks import nice_step


def histogram_edges(values: np.ndarray, bins: int | object = "auto") -> np.ndarray:
    """Bin edges for the finite 1-D ``values``.

    ``bins="auto"``: about sqrt(n) bins (5..30), the width rounded to a nice number and the
    edges aligned to multiples of it. An int asks for that many equal bins over the data range.
    An array is taken as the edges. All values equal (or none): one bin of width 1 around them.
    """
    v = values[np.isfinite(values)]
    if isinstance(bins, Integral) and not isinstance(bins, bool):
        bins = int(bins)
    if not isinstance(bins, str | int):
        edges = np.asarray(bins, dtype=float)
        if edges.ndim != 1 or edges.size < 2 or (np.diff(edges) <= 0).any():
            raise PlotDataError("hist: explicit bins must be at least two increasing edges")
        return edges
    if v.size == 0:
        return np.array([-0.5, 0.5])
    lo, hi = float(v.min()), float(v.max())
    if hi - lo <= 1e-12 * max(1.0, abs(lo)):
        scale = 10.0 ** math.floor(math.log10(abs(lo))) if lo != 0 else 1.0
        return np.array([lo - 0.5 * scale, lo + 0.5 * scale])
    if isinstance(bins, int):
        if bins < 1:
            raise PlotArgumentError(f"hist: bins must be >= 1, got {bins}")
        return np.linspace(lo, hi, bins + 1)
    if bins != "auto":
        raise PlotArgumentError(f"hist: bins {bins!r}: expected 'auto', an int or edges")
    n_bins = int(np.clip(round(math.sqrt(v.size)), 5, 30))
    step = nice_step(hi - lo, n_bins)
    first = math.floor(lo / step) * step
    count = max(1, math.ceil((hi - first) / step + 1e-9))
    edges = first + step * np.arange(count + 1)
    if edges[-1] <= hi:
        edges = np.append(edges, edges[-1] + step)
    return edges
