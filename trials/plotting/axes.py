"""One panel of a figure: its artists, limits, labels, aspect, grid and legend settings."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trials.plotting.arrays import MAX_MAGNITUDE, as_1d, same_length
from trials.plotting.artists import (
    DASHES,
    MARKERS,
    Arrows,
    Artist,
    Bars,
    Ellipse,
    Line,
    RefLine,
    Scatter,
    Span,
    Text,
)
from trials.plotting.colors import RGB, palette_color, to_rgb
from trials.plotting.errors import PlotArgumentError, PlotDataError
from trials.plotting.histogram import histogram_edges

LEGEND_PLACES = ("best", "upper right", "upper left", "lower left", "lower right", "outside")
ColorLike = str | Sequence[float] | None


def covariance_ellipse(cov: object, n_sigma: float = 1.0) -> tuple[float, float, float]:
    """Semi-axes ``a >= b`` and angle (rad) of the ``n_sigma`` contour of a 2x2 covariance.

    The contour is where the Mahalanobis distance equals ``n_sigma``: a = n * sqrt(largest
    eigenvalue), b = n * sqrt(smallest); the angle is that of the largest eigenvector.
    """
    c = np.asarray(cov, dtype=float)
    if c.shape != (2, 2):
        raise PlotDataError(f"ellipse: cov must be a 2x2 matrix, got shape {c.shape}")
    if not np.isfinite(c).all():
        raise PlotDataError("ellipse: cov holds NaN or infinity")
    if abs(c[0, 1] - c[1, 0]) > 1e-9 * max(1.0, abs(c).max()):
        raise PlotDataError("ellipse: cov is not symmetric")
    vals, vecs = np.linalg.eigh(0.5 * (c + c.T))
    if vals[0] < -1e-9 * max(1.0, abs(vals).max()):
        raise PlotDataError(f"ellipse: cov is not positive semi-definite (eigenvalue {vals[0]:g})")
    vals = np.clip(vals, 0.0, None)
    a, b = n_sigma * math.sqrt(vals[1]), n_sigma * math.sqrt(vals[0])
    angle = math.atan2(vecs[1, 1], vecs[0, 1])
    return a, b, angle


def _dash(dash: str | Sequence[float] | None) -> tuple[float, ...] | None:
    if dash is None or isinstance(dash, str):
        key = dash or "solid"
        if key not in DASHES:
            raise PlotArgumentError(f"dash {dash!r}: expected one of {', '.join(DASHES)}")
        return DASHES[key]
    pattern = tuple(float(v) for v in dash)
    if len(pattern) % 2 or any(v <= 0 for v in pattern):
        raise PlotArgumentError(f"dash {dash!r}: need an even number of positive lengths in px")
    return pattern


def _number(value: object, name: str, where: str) -> float:
    """``value`` as a float; PlotDataError naming ``where: name`` if it is not a number."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise PlotDataError(f"{where}: {name} must be a number, got {value!r}") from None


def _alpha(alpha: float) -> float:
    if not 0.0 <= alpha <= 1.0:
        raise PlotArgumentError(f"alpha {alpha!r}: must lie in [0, 1]")
    return float(alpha)


class Axes:
    """A panel: artists in data coordinates plus how to frame them.

    Limits are automatic (data extent plus a margin) unless set; ``equal`` makes one cm on x as
    long as one cm on y by widening the looser axis's limits.
    """

    def __init__(self) -> None:
        self.artists: list[Artist] = []
        self.title: str | None = None
        self.xlabel: str | None = None
        self.ylabel: str | None = None
        self.xlim: tuple[float, float] | None = None
        self.ylim: tuple[float, float] | None = None
        self.equal: bool = False
        self.grid: bool = True
        self.legend_place: str | None = None
        self.legend_room: bool = False
        self.integer_y: bool = False  # y ticks at whole numbers only (counts); set by hist()
        self.margin: float = 0.05
        self.visible: bool = True  # False leaves the panel's cell blank (spare grid cells)
        self._next_color = 0

    # -- framing ---------------------------------------------------------------------------
    def set_title(self, title: str | None) -> Axes:
        self.title = title
        return self

    def set_xlabel(self, label: str | None) -> Axes:
        self.xlabel = label
        return self

    def set_ylabel(self, label: str | None) -> Axes:
        self.ylabel = label
        return self

    def set_xlim(self, lo: float, hi: float) -> Axes:
        self.xlim = self._limits(lo, hi, "set_xlim")
        return self

    def set_ylim(self, lo: float, hi: float) -> Axes:
        self.ylim = self._limits(lo, hi, "set_ylim")
        return self

    def set_equal_aspect(self, equal: bool = True) -> Axes:
        self.equal = bool(equal)
        return self

    def set_grid(self, grid: bool = True) -> Axes:
        self.grid = bool(grid)
        return self

    def legend(self, place: str = "best", *, make_room: bool = False) -> Axes:
        """Show a legend of the labelled artists; ``place`` one of ``LEGEND_PLACES``.

        ``make_room``: raise the top y limit (automatic or set) so the data stay below a
        legend at the top of the panel ("best" then finds a free upper corner).
        """
        if place not in LEGEND_PLACES:
            raise PlotArgumentError(f"legend place {place!r}: expected one of {LEGEND_PLACES}")
        self.legend_place = place
        self.legend_room = bool(make_room) and place in ("best", "upper right", "upper left")
        return self

    @staticmethod
    def _limits(lo: float, hi: float, where: str) -> tuple[float, float]:
        lo, hi = _number(lo, "lo", where), _number(hi, "hi", where)
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            raise PlotArgumentError(f"{where}: need finite lo < hi, got ({lo}, {hi})")
        if max(abs(lo), abs(hi)) > MAX_MAGNITUDE or hi - lo < 1e-12 * max(abs(lo), abs(hi)):
            raise PlotArgumentError(f"{where}: ({lo:g}, {hi:g}) is beyond what can be drawn")
        return lo, hi

    def _color(self, color: ColorLike) -> RGB:
        if color is None:
            color = palette_color(self._next_color)
            self._next_color += 1
        return to_rgb(color)

    # -- artists ---------------------------------------------------------------------------
    def plot(
        self,
        x: object,
        y: object,
        *,
        color: ColorLike = None,
        width_px: float = 2.0,
        alpha: float = 1.0,
        dash: str | Sequence[float] | None = None,
        label: str | None = None,
        zorder: float = 2.0,
    ) -> Line:
        """A polyline through the points; NaN breaks it. x, y: 1-D, same length."""
        xa, ya = as_1d(x, "x", "plot"), as_1d(y, "y", "plot")
        same_length("plot", x=xa, y=ya)
        line = Line(
            xa, ya, self._color(color), float(width_px), _alpha(alpha), _dash(dash), label, zorder
        )
        self.artists.append(line)
        return line

    def scatter(
        self,
        x: object,
        y: object,
        *,
        color: ColorLike = None,
        size_px: float = 7.0,
        marker: str = "o",
        edgecolor: ColorLike = None,
        edge_width_px: float = 1.0,
        alpha: float = 1.0,
        label: str | None = None,
        zorder: float = 3.0,
    ) -> Scatter:
        """Markers (``MARKERS``) of diameter ``size_px`` at the points; NaN points are left out."""
        xa, ya = as_1d(x, "x", "scatter"), as_1d(y, "y", "scatter")
        same_length("scatter", x=xa, y=ya)
        if marker not in MARKERS:
            raise PlotArgumentError(f"scatter: marker {marker!r}: expected one of {MARKERS}")
        edge = None if edgecolor is None else to_rgb(edgecolor)
        art = Scatter(
            xa,
            ya,
            self._color(color),
            float(size_px),
            marker,
            edge,
            float(edge_width_px),
            _alpha(alpha),
            label,
            zorder,
        )
        self.artists.append(art)
        return art

    def ellipse(
        self,
        center: Sequence[float],
        *,
        cov: object = None,
        n_sigma: float = 1.0,
        semi_axes: Sequence[float] | None = None,
        angle_deg: float = 0.0,
        facecolor: ColorLike = None,
        edgecolor: ColorLike = None,
        width_px: float = 1.5,
        alpha: float = 1.0,
        face_alpha: float = 0.15,
        dash: str | Sequence[float] | None = None,
        label: str | None = None,
        zorder: float = 1.5,
    ) -> Ellipse:
        """An ellipse from a 2x2 covariance (``n_sigma`` contour) or from semi-axes + angle.

        With neither facecolor nor edgecolor given the outline takes the next palette color.
        """
        cxy = as_1d(center, "center", "ellipse")
        if cxy.size != 2 or not np.isfinite(cxy).all():
            raise PlotDataError(f"ellipse: center must be two finite numbers, got {center!r}")
        if (cov is None) == (semi_axes is None):
            raise PlotArgumentError("ellipse: give exactly one of cov= or semi_axes=")
        if cov is not None:
            a, b, ang = covariance_ellipse(cov, float(n_sigma))
        else:
            ab = as_1d(semi_axes, "semi_axes", "ellipse")
            if ab.size != 2 or not np.isfinite(ab).all() or (ab < 0).any():
                raise PlotDataError(f"ellipse: semi_axes must be two numbers >= 0, got {semi_axes}")
            a, b, ang = float(ab[0]), float(ab[1]), math.radians(float(angle_deg))
        if facecolor is None and edgecolor is None:
            edgecolor = self._color(None)
        face = None if facecolor is None else to_rgb(facecolor)
        edge = None if edgecolor is None else to_rgb(edgecolor)
        art = Ellipse(
            float(cxy[0]),
            float(cxy[1]),
            a,
            b,
            ang,
            face,
            edge,
            float(width_px),
            _alpha(alpha),
            _alpha(face_alpha),
            _dash(dash),
            label,
            zorder,
        )
        self.artists.append(art)
        return art

    def bars(
        self,
        edges: object,
        heights: object,
        *,
        color: ColorLike = None,
        edgecolor: ColorLike = "white",
        alpha: float = 1.0,
        label: str | None = None,
    ) -> Bars:
        """Histogram bars: ``edges`` (n + 1 increasing bin edges), ``heights`` (n counts)."""
        e, h = as_1d(edges, "edges", "bars"), as_1d(heights, "heights", "bars")
        if e.size != h.size + 1:
            raise PlotDataError(
                f"bars: need len(edges) == len(heights) + 1, got {e.size}, {h.size}"
            )
        if not (np.isfinite(e).all() and np.isfinite(h).all()):
            raise PlotDataError("bars: edges and heights must be finite")
        if (np.diff(e) <= 0).any():
            raise PlotDataError("bars: edges must increase")
        edge = None if edgecolor is None else to_rgb(edgecolor)
        art = Bars(e[:-1], e[1:], h, self._color(color), 0.0, edge, _alpha(alpha), label)
        self.artists.append(art)
        return art

    def hist(
        self,
        values: object,
        *,
        bins: int | object = "auto",
        color: ColorLike = None,
        alpha: float = 1.0,
        label: str | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """A histogram of the finite values; returns (counts, edges). See ``histogram_edges``."""
        v = as_1d(values, "values", "hist")
        v = v[np.isfinite(v)]
        edges = histogram_edges(v, bins)
        counts = np.histogram(v, bins=edges)[0].astype(float)
        self.integer_y = True
        self.bars(edges, counts, color=color, alpha=alpha, label=label)
        return counts, edges

    def axvline(self, x: float, **kw: object) -> RefLine:
        """A vertical reference line at data x (kw: color, width_px, alpha, dash, label)."""
        return self._refline("v", x, **kw)

    def axhline(self, y: float, **kw: object) -> RefLine:
        """A horizontal reference line at data y (kw: color, width_px, alpha, dash, label)."""
        return self._refline("h", y, **kw)

    def _refline(
        self,
        orientation: str,
        value: float,
        *,
        color: ColorLike = "darkgray",
        width_px: float = 1.5,
        alpha: float = 1.0,
        dash: str | Sequence[float] | None = None,
        label: str | None = None,
    ) -> RefLine:
        v = _number(value, "position", f"ax{orientation}line")
        if not math.isfinite(v):
            raise PlotDataError(f"ax{orientation}line: position must be finite, got {value!r}")
        art = RefLine(
            orientation, v, self._color(color), float(width_px), _alpha(alpha), _dash(dash), label
        )
        self.artists.append(art)
        return art

    def axvspan(self, lo: float, hi: float, **kw: object) -> Span:
        """A shaded vertical band between data x = lo and hi (kw: color, alpha, label)."""
        return self._span("v", lo, hi, **kw)

    def axhspan(self, lo: float, hi: float, **kw: object) -> Span:
        """A shaded horizontal band between data y = lo and hi (kw: color, alpha, label)."""
        return self._span("h", lo, hi, **kw)

    def _span(
        self,
        orientation: str,
        lo: float,
        hi: float,
        *,
        color: ColorLike = "gray",
        alpha: float = 0.2,
        label: str | None = None,
    ) -> Span:
        where = f"ax{orientation}span"
        lo_f, hi_f = sorted((_number(lo, "lo", where), _number(hi, "hi", where)))
        if not (math.isfinite(lo_f) and math.isfinite(hi_f)):
            raise PlotDataError(f"ax{orientation}span: limits must be finite, got {lo!r}, {hi!r}")
        art = Span(orientation, lo_f, hi_f, self._color(color), _alpha(alpha), label)
        self.artists.append(art)
        return art

    def text(
        self,
        x: float,
        y: float,
        text: str,
        *,
        coords: str = "data",
        size_px: float = 14.0,
        color: ColorLike = "text",
        ha: str = "left",
        va: str = "baseline",
        background: ColorLike = None,
    ) -> Text:
        """Text at (x, y) in ``coords`` "data" or "axes" (fractions of the panel, y up)."""
        if coords not in ("data", "axes"):
            raise PlotArgumentError(f"text: coords {coords!r}: expected 'data' or 'axes'")
        if ha not in ("left", "center", "right"):
            raise PlotArgumentError(f"text: ha {ha!r}: expected left, center or right")
        if va not in ("top", "center", "baseline", "bottom"):
            raise PlotArgumentError(f"text: va {va!r}: expected top, center, baseline or bottom")
        x, y = _number(x, "x", "text"), _number(y, "y", "text")
        if not (math.isfinite(x) and math.isfinite(y)):
            raise PlotDataError(f"text: position must be finite, got ({x}, {y})")
        bg = None if background is None else to_rgb(background)
        art = Text(
            float(x), float(y), str(text), self._color(color), float(size_px), coords, ha, va, bg
        )
        self.artists.append(art)
        return art

    def arrows(
        self,
        x: object,
        y: object,
        angle_deg: object,
        *,
        color: ColorLike = None,
        length_px: float = 22.0,
        width_px: float = 1.5,
        head_px: float = 7.0,
        alpha: float = 1.0,
        label: str | None = None,
    ) -> Arrows:
        """Heading arrows of fixed screen length from (x, y) along ``angle_deg`` (CCW from +x)."""
        xa, ya = as_1d(x, "x", "arrows"), as_1d(y, "y", "arrows")
        ang = as_1d(angle_deg, "angle_deg", "arrows")
        if ang.size == 1 and xa.size != 1:
            ang = np.full(xa.size, ang[0])
        same_length("arrows", x=xa, y=ya, angle_deg=ang)
        art = Arrows(
            xa,
            ya,
            np.radians(ang),
            self._color(color),
            float(length_px),
            float(width_px),
            float(head_px),
            _alpha(alpha),
            label,
        )
        self.artists.append(art)
        return art
