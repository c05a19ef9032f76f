"""The things drawn inside an axes panel, in data coordinates, independent of any output format.

Sizes that should not change with the data (line widths, marker sizes, arrow lengths, text
sizes) are in figure pixels; positions are in data units (cm, degrees, counts...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trials.plotting.colors import RGB

MARKERS = ("o", "s", "D", "^", "v", "x", "+")
DASHES: dict[str, tuple[float, ...] | None] = {
    "solid": None,
    "dashed": (7.0, 4.0),
    "dotted": (1.5, 3.0),
    "dashdot": (7.0, 3.0, 1.5, 3.0),
}

Extent = tuple[float, float, float, float]  # xmin, xmax, ymin, ymax (NaN where not constrained)


def _extent(x: np.ndarray, y: np.ndarray) -> Extent | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return None
    return (float(x[ok].min()), float(x[ok].max()), float(y[ok].min()), float(y[ok].max()))


@dataclass
class Line:
    """A polyline through (x[i], y[i]); NaN in x or y breaks it into pieces."""

    x: np.ndarray
    y: np.ndarray
    color: RGB
    width_px: float = 2.0
    alpha: float = 1.0
    dash: tuple[float, ...] | None = None
    label: str | None = None
    zorder: float = 2.0

    def extent(self) -> Extent | None:
        return _extent(self.x, self.y)


@dataclass
class Scatter:
    """Markers of diameter ``size_px`` at (x[i], y[i]); points with NaN are left out."""

    x: np.ndarray
    y: np.ndarray
    color: RGB
    size_px: float = 7.0
    marker: str = "o"
    edgecolor: RGB | None = None
    edge_width_px: float = 1.0
    alpha: float = 1.0
    label: str | None = None
    zorder: float = 3.0

    def extent(self) -> Extent | None:
        return _extent(self.x, self.y)


@dataclass
class Ellipse:
    """An ellipse: center, semi-axes ``a >= b`` in data units, ``angle_rad`` of the a-axis.

    ``facecolor`` None means outline only; ``edgecolor`` None means no outline.
    """

    cx: float
    cy: float
    a: float
    b: float
    angle_rad: float
    facecolor: RGB | None
    edgecolor: RGB | None
    width_px: float = 1.5
    alpha: float = 1.0
    face_alpha: float = 0.15
    dash: tuple[float, ...] | None = None
    label: str | None = None
    zorder: float = 1.5

    def points(self, n: int = 180) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points on the boundary in data units (closed: the last equals the first)."""
        t = np.linspace(0.0, 2.0 * math.pi, n)
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        u, v = self.a * np.cos(t), self.b * np.sin(t)
        return self.cx + c * u - s * v, self.cy + s * u + c * v

    def extent(self) -> Extent | None:
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        hx = math.hypot(self.a * c, self.b * s)
        hy = math.hypot(self.a * s, self.b * c)
        return (self.cx - hx, self.cx + hx, self.cy - hy, self.cy + hy)


@dataclass
class Bars:
    """Vertical bars from ``bottom`` to ``bottom + height`` between ``left[i]`` and ``right[i]``."""

    left: np.ndarray
    right: np.ndarray
    height: np.ndarray
    color: RGB
    bottom: float = 0.0
    edgecolor: RGB | None = (1.0, 1.0, 1.0)
    alpha: float = 1.0
    label: str | None = None
    zorder: float = 1.8

    def extent(self) -> Extent | None:
        if self.left.size == 0:
            return None
        top = self.bottom + self.height
        return (
            float(self.left.min()),
            float(self.right.max()),
            float(min(self.bottom, top.min())),
            float(max(self.bottom, top.max())),
        )


@dataclass
class RefLine:
    """A line across the whole panel: ``orientation`` "v" at x = value, "h" at y = value."""

    orientation: str
    value: float
    color: RGB
    width_px: float = 1.5
    alpha: float = 1.0
    dash: tuple[float, ...] | None = None
    label: str | None = None
    zorder: float = 2.5

    def extent(self) -> Extent | None:
        nan = math.nan
        v = self.value
        return (v, v, nan, nan) if self.orientation == "v" else (nan, nan, v, v)


@dataclass
class Span:
    """A shaded band across the panel: "v" between x = lo and hi, "h" between y = lo and hi."""

    orientation: str
    lo: float
    hi: float
    color: RGB
    alpha: float = 0.2
    label: str | None = None
    zorder: float = 0.5

    def extent(self) -> Extent | None:
        nan = math.nan
        if self.orientation == "v":
            return (self.lo, self.hi, nan, nan)
        return (nan, nan, self.lo, self.hi)


@dataclass
class Text:
    """Text at (x, y); ``coords`` "data" or "axes" (0..1 across the panel, y up).

    ``ha`` in left/center/right, ``va`` in top/center/baseline/bottom.
    """

    x: float
    y: float
    text: str
    color: RGB
    size_px: float = 14.0
    coords: str = "data"
    ha: str = "left"
    va: str = "baseline"
    background: RGB | None = None
    zorder: float = 5.0

    def extent(self) -> Extent | None:
        return None


@dataclass
class Arrows:
    """Arrows of fixed screen length starting at (x[i], y[i]) pointing along ``angle_rad[i]``.

    The angle is measured in data coordinates (counter-clockwise from +x), so with equal aspect
    it is the heading as seen on the plot.
    """

    x: np.ndarray
    y: np.ndarray
    angle_rad: np.ndarray
    color: RGB
    length_px: float = 22.0
    width_px: float = 1.5
    head_px: float = 7.0
    alpha: float = 1.0
    label: str | None = None
    zorder: float = 3.5

    def extent(self) -> Extent | None:
        return _extent(self.x, self.y)


Artist = Line | Scatter | Ellipse | Bars | RefLine | Span | Text | Arrows
