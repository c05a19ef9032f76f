"""From a figure to pixel geometry: panel rectangles, resolved limits, ticks, legend boxes.

Both backends draw from the same ``Panel`` list, so a PNG and an SVG of a figure agree to the
pixel. Pixel y grows downwards; data y grows upwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trials.plotting.artists import Bars, Line, RefLine, Scatter, Span, Text
from trials.plotting.axes import Axes
from trials.plotting.style import Style, text_size
from trials.plotting.ticks import format_tick, nice_step, ticks_for_step

Rect = tuple[float, float, float, float]  # left, top, right, bottom in px


@dataclass
class LegendBox:
    """A legend's box; entries run down columns of ``rows_per_col``, each ``col_px`` wide."""

    rect: Rect
    entries: list[tuple[object, str]]  # (artist, label)
    row_px: float
    swatch_px: float
    rows_per_col: int
    col_px: float


@dataclass
class Panel:
    """An axes resolved onto the page: plot rectangle, limits, ticks and labels."""

    axes: Axes
    rect: Rect
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    xticks: np.ndarray
    yticks: np.ndarray
    xticklabels: list[str]
    yticklabels: list[str]
    cell: Rect
    legend: LegendBox | None = field(default=None)

    @property
    def sx(self) -> float:
        """Pixels per data unit along x."""
        return (self.rect[2] - self.rect[0]) / (self.xlim[1] - self.xlim[0])

    @property
    def sy(self) -> float:
        """Pixels per data unit along y."""
        return (self.rect[3] - self.rect[1]) / (self.ylim[1] - self.ylim[0])

    def px(self, x: np.ndarray | float) -> np.ndarray:
        return self.rect[0] + (np.asarray(x, dtype=float) - self.xlim[0]) * self.sx

    def py(self, y: np.ndarray | float) -> np.ndarray:
        return self.rect[3] - (np.asarray(y, dtype=float) - self.ylim[0]) * self.sy

    def text_anchor(self, art: Text) -> tuple[float, float]:
        """Pixel position of a text artist's anchor."""
        if art.coords == "axes":
            x0, y0, x1, y1 = self.rect
            return x0 + art.x * (x1 - x0), y1 - art.y * (y1 - y0)
        return float(self.px(art.x)), float(self.py(art.y))


def data_limits(ax: Axes) -> tuple[tuple[float, float], tuple[float, float]]:
    """Automatic limits from the artists' extents, padded by ``ax.margin`` (set limits win)."""
    xs: list[float] = []
    ys: list[float] = []
    sticky_y0 = False
    for art in ax.artists:
        ext = art.extent()
        if ext is None:
            continue
        xs += [v for v in ext[:2] if math.isfinite(v)]
        ys += [v for v in ext[2:] if math.isfinite(v)]
        if isinstance(art, Bars) and art.height.size and (art.height >= 0).all():
            sticky_y0 = True
    xlim = ax.xlim or _padded(xs, ax.margin, False)
    ylim = ax.ylim or _padded(ys, ax.margin, sticky_y0)
    return xlim, ylim


def _padded(values: list[float], margin: float, sticky_lo: bool) -> tuple[float, float]:
    if not values:
        return (0.0, 1.0)
    lo, hi = min(values), max(values)
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        half = max(1.0, abs(lo) * 0.1)
        return (lo - half, hi + half) if not sticky_lo else (lo, hi + 2 * half)
    pad = span * margin
    return (lo if sticky_lo and lo == 0 else lo - pad, hi + pad)


def _equalize(
    xlim: tuple[float, float], ylim: tuple[float, float], w: float, h: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Widen the looser axis so that one data unit is as many pixels on x as on y."""
    dx, dy = xlim[1] - xlim[0], ylim[1] - ylim[0]
    scale = min(w / dx, h / dy)
    cx, cy = 0.5 * (xlim[0] + xlim[1]), 0.5 * (ylim[0] + ylim[1])
    hx, hy = 0.5 * w / scale, 0.5 * h / scale
    return (cx - hx, cx + hx), (cy - hy, cy + hy)


def _ticks(
    lo: float,
    hi: float,
    length_px: float,
    style: Style,
    step: float | None = None,
    integer: bool = False,
):
    """Ticks, labels and step for [lo, hi] over ``length_px``.

    Without a given step: about one tick per ``style.tick_spacing_px``, made finer (while the
    labels still fit between ticks) until at least three ticks fall inside the range.
    ``integer``: whole-number steps only (for counts).
    """
    if step is None:
        base = max(3, int(length_px / style.tick_spacing_px))
        step = nice_step(hi - lo, base)
        for n in range(base + 1, base + 10):
            if len(ticks_for_step(lo, hi, step)) >= 3:
                break
            finer = nice_step(hi - lo, n)
            if finer >= step:
                continue
            labels = _labels(ticks_for_step(lo, hi, finer), finer, lo, hi)
            widest = max((text_size(t, style.tick_px)[0] for t in labels), default=0.0)
            if finer * length_px / (hi - lo) < widest + 12:
                break
            step = finer
    if integer:
        step = max(1.0, float(round(step)))
    ticks = ticks_for_step(lo, hi, step)
    return ticks, _labels(ticks, step, lo, hi), step


def _labels(ticks: np.ndarray, step: float, lo: float, hi: float) -> list[str]:
    top = max(abs(lo), abs(hi))
    return [format_tick(float(t), step, top) for t in ticks]


def legend_entries(ax: Axes) -> list[tuple[object, str]]:
    return [(a, a.label) for a in ax.artists if getattr(a, "label", None)]


def _legend_size(
    entries: list[tuple[object, str]], style: Style, max_h: float = math.inf
) -> tuple[float, float, float, int, float]:
    """Width, height, row height, rows per column and column width of a legend.

    Entries that would not fit in ``max_h`` px go into further columns.
    """
    _, asc, desc = text_size("Ag", style.legend_px)
    row = asc + desc + 8
    n = len(entries)
    per_col = n if not math.isfinite(max_h) else max(1, min(n, int((max_h - 8) // row)))
    ncols = math.ceil(n / per_col)
    per_col = math.ceil(n / ncols)  # balance the columns
    widest = max(text_size(label, style.legend_px)[0] for _, label in entries)
    col_w = 10 + _SWATCH + 8 + widest + 10
    return col_w * ncols, 8 + row * per_col, row, per_col, col_w


_SWATCH = 30.0


class _Crowding:
    """How much data a legend at some rectangle would cover (the artists' pixels cached)."""

    def __init__(self, ax: Axes, panel: Panel) -> None:
        self.points: list[tuple[np.ndarray, np.ndarray, float]] = []
        self.bars: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.boxes: list[Rect] = []
        for art in ax.artists:
            if isinstance(art, Line | Scatter):
                px, py = panel.px(art.x), panel.py(art.y)
                if isinstance(art, Line):
                    px, py = _densify(px, py, 6.0)
                self.points.append((px, py, 100.0 / max(1, px.size)))
            elif isinstance(art, Bars):
                top = panel.py(art.bottom + art.height)
                self.bars.append((panel.px(art.left), panel.px(art.right), top))
            elif not isinstance(art, RefLine | Span):
                ext = art.extent()
                if ext is not None:
                    self.boxes.append(
                        (
                            float(panel.px(ext[0])),
                            float(panel.py(ext[3])),
                            float(panel.px(ext[1])),
                            float(panel.py(ext[2])),
                        )
                    )

    def score(self, rect: Rect) -> float:
        """Percent of each line's / scatter's points under ``rect``, plus bars and shapes."""
        x0, y0, x1, y1 = rect
        total = 0.0
        for px, py, weight in self.points:
            inside = (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
            total += float(np.count_nonzero(inside)) * weight
        for left, right, top in self.bars:
            overlap = (np.minimum(right, x1) > np.maximum(left, x0)) & (top < y1)
            total += float(np.count_nonzero(overlap)) * 20.0
        for ex0, ey0, ex1, ey1 in self.boxes:
            if ex0 < x1 and ex1 > x0 and ey0 < y1 and ey1 > y0:
                total += 10.0
        return total


def _densify(px: np.ndarray, py: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along a polyline no more than about ``step`` px apart (NaN gaps stay gaps)."""
    if px.size < 2:
        return px, py
    seg = np.hypot(np.diff(px), np.diff(py))
    k = np.where(np.isfinite(seg), np.clip(np.ceil(seg / step), 1, 1000), 1).astype(int)
    idx = np.repeat(np.arange(seg.size), k)
    t = (np.arange(idx.size) - np.repeat(np.cumsum(k) - k, k)) / k[idx]
    x = px[idx] + (px[idx + 1] - px[idx]) * t
    y = py[idx] + (py[idx + 1] - py[idx]) * t
    return np.append(x, px[-1]), np.append(y, py[-1])


def _place_legend(ax: Axes, panel: Panel, style: Style) -> LegendBox | None:
    entries = legend_entries(ax)
    if ax.legend_place is None or not entries:
        return None
    x0, y0, x1, y1 = panel.rect
    m = 8.0
    w, h, row, per_col, col_w = _legend_size(entries, style, y1 - y0 - 2 * m)
    corners = {
        "upper right": (x1 - m - w, y0 + m),
        "upper left": (x0 + m, y0 + m),
        "lower left": (x0 + m, y1 - m - h),
        "lower right": (x1 - m - w, y1 - m - h),
    }
    if ax.legend_place == "outside":
        lx, ly = x1 + 14, y0
    elif ax.legend_place == "best":
        cx, cy = 0.5 * (x0 + x1 - w), 0.5 * (y0 + y1 - h)
        corners |= {  # after the four corners: edge middles and the centre, for loops
            "upper center": (cx, y0 + m),
            "lower center": (cx, y1 - m - h),
            "center left": (x0 + m, cy),
            "center right": (x1 - m - w, cy),
            "center": (cx, cy),
        }
        crowd = _Crowding(ax, panel)
        scores = {k: crowd.score((cx, cy, cx + w, cy + h)) for k, (cx, cy) in corners.items()}
        order = list(corners)  # corners first; others pay 1 % of an artist's points
        best = min(order, key=lambda k: (scores[k] + (order.index(k) >= 4), order.index(k)))
        lx, ly = corners[best]
    else:
        lx, ly = corners[ax.legend_place]
    return LegendBox((lx, ly, lx + w, ly + h), entries, row, _SWATCH, per_col, col_w)


def layout(
    axes: list[Axes],
    nrows: int,
    ncols: int,
    width: int,
    height: int,
    suptitle: str | None,
    style: Style,
) -> list[Panel]:
    """Pixel geometry of every panel on a ``width`` x ``height`` page, row-major grid."""
    top = 0.0
    if suptitle:
        top = style.pad_px + text_size(suptitle, style.suptitle_px)[1] + 4
    cell_w = width / ncols
    cell_h = (height - top) / nrows
    panels = []
    for i, ax in enumerate(axes):
        r, c = divmod(i, ncols)
        cell = (c * cell_w, top + r * cell_h, (c + 1) * cell_w, top + (r + 1) * cell_h)
        panels.append(_panel(ax, cell, style))
    return panels


def _panel(ax: Axes, cell: Rect, style: Style) -> Panel:
    pad = style.pad_px
    _, tick_asc, _ = text_size("0", style.tick_px)
    lab_h = sum(text_size("Ag", style.label_px)[1:])
    top = cell[1] + pad + (text_size("A", style.title_px)[1] + 10 if ax.title else 4)
    bottom = cell[3] - pad - style.tick_len_px - 7 - tick_asc - (lab_h + 10 if ax.xlabel else 0)
    right = cell[2] - pad - 10
    if ax.legend_place == "outside" and legend_entries(ax):
        right -= _legend_size(legend_entries(ax), style, cell[3] - cell[1] - 120)[0] + 14
    left_fixed = cell[0] + pad + (lab_h + 8 if ax.ylabel else 0) + style.tick_len_px + 6
    xlim0, ylim0 = data_limits(ax)
    room = 0.0  # px kept free of data at the top for the legend
    if ax.legend_room and legend_entries(ax):
        room = _legend_size(legend_entries(ax), style, 0.5 * (cell[3] - cell[1]))[1] + 16.0
    ytick_w = text_size("0000", style.tick_px)[0]
    for _ in range(2):  # tick labels' width decides the left margin, which changes the ticks
        left = math.floor(left_fixed + ytick_w)
        rect = (
            float(left),
            float(math.ceil(top)),
            float(math.floor(right)),
            float(math.floor(bottom)),
        )
        w, h = rect[2] - rect[0], rect[3] - rect[1]
        if w < 10 or h < 10:
            raise _too_small(ax, cell)
        xlim, ylim = xlim0, ylim0
        h_data = max(h - room, 0.5 * h)
        if ax.equal:
            xlim, ylim = _equalize(xlim, ylim, w, h_data)
        if room:
            per_px = (ylim[1] - ylim[0]) / h_data
            ylim = (ylim[0], ylim[1] + (h - h_data) * per_px)
        if ax.equal:
            sx = nice_step(xlim[1] - xlim[0], max(3, int(w / style.tick_spacing_px)))
            sy = nice_step(ylim[1] - ylim[0], max(3, int(h / style.tick_spacing_px)))
            step = max(sx, sy)
            xt, xl, _ = _ticks(*xlim, w, style, step)
            yt, yl, _ = _ticks(*ylim, h, style, step)
        else:
            xt, xl, _ = _ticks(*xlim, w, style)
            yt, yl, _ = _ticks(*ylim, h, style, integer=ax.integer_y)
        widest = max((text_size(s, style.tick_px)[0] for s in yl), default=0.0)
        if abs(widest - ytick_w) < 1:
            break
        ytick_w = widest
    panel = Panel(ax, rect, xlim, ylim, xt, yt, xl, yl, cell)
    panel.legend = _place_legend(ax, panel, style)
    return panel


def _too_small(ax: Axes, cell: Rect) -> Exception:
    from trials.plotting.errors import PlotArgumentError

    w, h = cell[2] - cell[0], cell[3] - cell[1]
    name = f" {ax.title!r}" if ax.title else ""
    return PlotArgumentError(f"figure: panel{name} of {w:.0f}x{h:.0f} px is too small to draw")
