"""A grid with labelled lines and a scale bar, in cm, for the 2D views of a recording.

Rerun's 2D views have no grid of their own, so the recording carries one: lines every
``step_cm`` (1, 2 or 5 times a power of ten, so that the area spans about 4 to 10 steps)
over the area to show, a coordinate label at each line along the lower and left edges, and
a bar one step long below the lower left corner labelled with its length. Pure numpy here;
:func:`workbench.recording.entities.log_grid` logs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

NICE_STEPS = (1.0, 2.0, 5.0)
DECADE = 10.0
"""The grid steps repeat 1-2-5 in every power of ten (a count, not a unit)."""
MIN_SPAN_CM = 50.0
"""The smallest area a grid covers (a robot standing still still gets a few lines)."""


@dataclass
class Bounds:
    """An axis-aligned box in cm, grown to hold what is added; empty until then."""

    x_min: float = math.inf
    y_min: float = math.inf
    x_max: float = -math.inf
    y_max: float = -math.inf

    @property
    def empty(self) -> bool:
        return self.x_min > self.x_max

    def add(self, xy_cm: np.ndarray) -> bool:
        """Grow to hold the points (k, 2) (NaN ignored); True when the box grew."""
        pts = np.asarray(xy_cm, dtype=np.float64).reshape(-1, 2)
        x, y = pts[:, 0], pts[:, 1]  # a column at a time: numpy's axis-0 reductions of
        finite = np.isfinite(x) & np.isfinite(y)  # (k, 2) are several times slower
        if not finite.all():
            x, y = x[finite], y[finite]
        if not len(x):
            return False
        lo, hi = (float(x.min()), float(y.min())), (float(x.max()), float(y.max()))
        grown = (lo[0] < self.x_min or lo[1] < self.y_min or hi[0] > self.x_max
                 or hi[1] > self.y_max)
        self.x_min, self.y_min = min(self.x_min, lo[0]), min(self.y_min, lo[1])
        self.x_max, self.y_max = max(self.x_max, hi[0]), max(self.y_max, hi[1])
        return grown

    def corners(self) -> np.ndarray:
        """(2, 2): the lower left and upper right corner ((0, 2) when empty)."""
        if self.empty:
            return np.zeros((0, 2))
        return np.array([[self.x_min, self.y_min], [self.x_max, self.y_max]])

    def contains(self, other: Bounds) -> bool:
        return other.empty or (not self.empty and self.x_min <= other.x_min and
                               self.y_min <= other.y_min and self.x_max >= other.x_max
                               and self.y_max >= other.y_max)


def nice_step(span_cm: float, lines: int = 8) -> float:
    """The 1-2-5 step (cm) that divides ``span_cm`` into about ``lines`` parts."""
    raw = max(span_cm, 1e-9) / lines
    power = 10.0 ** math.floor(math.log10(raw))
    for factor in (*NICE_STEPS, DECADE):
        if factor * power >= raw:
            return factor * power
    return DECADE * power  # pragma: no cover - the loop always returns


@dataclass
class Grid:
    """Grid lines (each a (2, 2) strip, cm), their labels (positions (n, 2) and text), and
    the scale bar (a (2, 2) strip and its label's position and text)."""

    step_cm: float
    extent: Bounds
    lines: list[np.ndarray] = field(default_factory=list)
    label_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    labels: list[str] = field(default_factory=list)
    bar: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    bar_label_xy: np.ndarray = field(default_factory=lambda: np.zeros((1, 2)))
    bar_label: str = ""


def length_text(cm: float) -> str:
    """``50 cm``, ``2 m``, ``0.5 cm``."""
    if cm >= 100.0:
        return f"{cm / 100.0:g} m"
    return f"{cm:g} cm"


def make_grid(area: Bounds, margin: float = 0.08) -> Grid:
    """The grid over ``area`` (grown by ``margin`` of its size on each side, and to at least
    :data:`MIN_SPAN_CM`), its lines on multiples of the step."""
    box = Bounds(area.x_min, area.y_min, area.x_max, area.y_max) if not area.empty else \
        Bounds(0.0, 0.0, 0.0, 0.0)
    cx, cy = (box.x_min + box.x_max) / 2, (box.y_min + box.y_max) / 2
    half_w = max(box.x_max - box.x_min, MIN_SPAN_CM) * (0.5 + margin)
    half_h = max(box.y_max - box.y_min, MIN_SPAN_CM) * (0.5 + margin)
    step = nice_step(2 * max(half_w, half_h))
    x0, x1 = math.floor((cx - half_w) / step) * step, math.ceil((cx + half_w) / step) * step
    y0, y1 = math.floor((cy - half_h) / step) * step, math.ceil((cy + half_h) / step) * step
    xs = np.arange(round((x1 - x0) / step) + 1) * step + x0
    ys = np.arange(round((y1 - y0) / step) + 1) * step + y0
    grid = Grid(step, Bounds(x0, y0, x1, y1))
    grid.lines = [np.array([[x, y0], [x, y1]]) for x in xs] + \
        [np.array([[x0, y], [x1, y]]) for y in ys]
    pad = step * 0.12
    ys_labelled = ys[1:]  # the lowest line's label would sit on the corner's x label
    grid.label_xy = np.vstack([np.column_stack([xs, np.full(len(xs), y0 - pad)]),
                               np.column_stack([np.full(len(ys_labelled), x0 - pad),
                                                ys_labelled])])
    grid.labels = [f"{x + 0.0:g}" for x in xs] + [f"{y + 0.0:g}" for y in ys_labelled]
    bar_y = y0 - 4.2 * pad
    grid.bar = np.array([[x0, bar_y], [x0 + step, bar_y]])
    grid.bar_label_xy = np.array([[x0 + step / 2, bar_y - 1.5 * pad]])
    grid.bar_label = length_text(step)
    return grid
