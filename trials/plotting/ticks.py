"""Tick positions at "nice" numbers (1, 2, 2.5, 5 times a power of ten) and their labels."""

from __future__ import annotations

import math

import numpy as np

_NICE = (1.0, 2.0, 2.5, 5.0, 10.0)
MINUS = "\u2212"


def nice_step(span: float, max_ticks: int) -> float:
    """The smallest nice step that puts at most ``max_ticks`` intervals into ``span`` (> 0)."""
    max_ticks = max(1, int(max_ticks))
    raw = span / max_ticks
    if not math.isfinite(raw) or raw <= 0:
        return 1.0
    power = 10.0 ** math.floor(math.log10(raw))
    for m in _NICE:
        if m * power >= raw * (1 - 1e-9):
            return m * power
    return 10.0 * power


def ticks_for_step(lo: float, hi: float, step: float) -> np.ndarray:
    """Multiples of ``step`` inside [lo, hi] (with a little tolerance at the ends)."""
    eps = step * 1e-6
    first = math.ceil((lo - eps) / step)
    last = math.floor((hi + eps) / step)
    ticks = np.arange(first, last + 1, dtype=float) * step
    ticks[np.abs(ticks) < step * 1e-9] = 0.0  # no "-0"
    return ticks


def nice_ticks(lo: float, hi: float, max_ticks: int = 6) -> tuple[np.ndarray, float]:
    """Nice tick positions in [lo, hi] and their step."""
    step = nice_step(hi - lo, max_ticks)
    return ticks_for_step(lo, hi, step), step


def decimals_for_step(step: float) -> int:
    """How many decimals the labels of ticks ``step`` apart need (0 for whole numbers)."""
    for d in range(0, 10):
        if abs(round(step, d) - step) <= abs(step) * 1e-6:
            return d
    return 10


def format_tick(value: float, step: float, axis_max: float | None = None) -> str:
    """A tick label: as many decimals as the step needs, a true minus sign, never '-0'.

    If the axis reaches 1e6 (``axis_max``, the largest magnitude on it; default ``value``) with
    a step to match, or everything is below 1e-2 with a step below 1e-4, every label of the
    axis uses the compact exponent form (``2.5e6``); otherwise fixed decimals.
    """
    mag = max(abs(value) if axis_max is None else abs(axis_max), abs(step))
    big = mag >= 1e6 and abs(step) >= 1e-3 * mag  # 1e6 .. 5e6, but not 1000001 .. 1000005
    tiny = 0 < abs(step) < 1e-4 and mag < 1e-2
    if big or tiny:
        if abs(value) < abs(step) * 1e-9:
            return "0"
        text = _compact_exponent(f"{value:.4g}")
    else:
        text = f"{value:.{decimals_for_step(step)}f}"
    if text.startswith("-"):
        body = text[1:]
        text = body if float(body.split("e")[0] or 0) == 0 else MINUS + body
    return text


def _compact_exponent(text: str) -> str:
    if "e" not in text:
        return text
    mant, exp = text.split("e")
    return f"{mant}e{int(exp)}"


def format_value(value: float, digits: int = 3) -> str:
    """A number for annotations (``digits`` significant figures, true minus sign)."""
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else MINUS + "inf")
    text = _compact_exponent(f"{value:.{digits}g}")
    return text.replace("-", MINUS)
