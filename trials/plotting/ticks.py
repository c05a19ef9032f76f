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


def format_tick(value: float, step: float) -> str:
    """A tick label: as many decimals as the step needs, a true minus sign, never '-0'.

    Very large or very small magnitudes use a compact exponent form (``2.5e6``).
    """
    mag = max(abs(value), abs(step))
    if mag >= 1e6 or (0 < abs(step) < 1e-4):
        if value == 0:
            return "0"
        text = f"{value:.3g}".replace("e+0", "e").replace("e-0", "e-").replace("e+", "e")
    else:
        text = f"{value:.{decimals_for_step(step)}f}"
    if text.startswith("-"):
        body = text[1:]
        text = body if float(body.split("e")[0] or 0) == 0 else MINUS + body
    return text


def format_value(value: float, digits: int = 3) -> str:
    """A number for annotations (``digits`` significant figures, true minus sign)."""
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else MINUS + "inf")
    text = f"{value:.{digits}g}"
    if "e" not in text and abs(value) >= 10**digits:
        text = f"{value:.0f}"
    return text.replace("-", MINUS)
