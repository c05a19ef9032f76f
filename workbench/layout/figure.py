"""Draw a layout with matplotlib (Agg, imported here only) and write it as a PNG.

What a reader sees: a light 50 cm grid, darker every metre, with the axes in cm; walls
(segments, polylines, polygon, rectangle and circle outlines: what the sonar sees) as thick
dark lines; polygons filled light grey; circles (pillars) filled dark grey; text labels as a
red cross with the text beside it; named poses as a blue disc with a heading arrow and the
name; each item's id in small grey type (``#3``); the layout's name as the title and a 1 m
scale bar bottom left. +y points up, one scale on both axes: ``px_per_cm`` pixels per cm of
the plot area exactly (the margins hold the axes' labels).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from robot.units import deg_to_rad, mm_to_cm
from workbench.errors import LayoutError
from workbench.layout.model import Circle, Label, Layout, NamedPose, Polygon, anchor

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

WALL = "#191919"
POLY_FILL = "#bebebe"
PILLAR_FILL = "#696969"
LABEL = "#c81e1e"
POSE = "#1e5ad2"
ID_TEXT = "#7d7d7d"
MAX_PIXELS = 4000
"""Largest plot area side, pixels."""
DPI = 100
MARGIN_PX = (70, 20, 50, 40)
"""Room around the plot area, pixels: left, right, bottom, top."""


def plot_bounds(layout: Layout) -> tuple[float, float, float, float]:
    """The drawn area (x0, y0, x1, y1), cm: the items' bounds padded by 5% (at least 20 cm);
    a 1 m square for an empty layout."""
    b = layout.bounds() or (0.0, 0.0, 100.0, 100.0)
    pad = max(20.0, 0.05 * max(b[2] - b[0], b[3] - b[1]))
    return (b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad)


def scale_px_per_cm(layout: Layout, px_per_cm: float | None, max_px: int = 1200) -> float:
    """The scale: ``px_per_cm`` if given (checked), else what fits the longer side in
    ``max_px`` pixels, at most 10. Raises LayoutError for a bad or too large scale."""
    x0, y0, x1, y1 = plot_bounds(layout)
    span = max(x1 - x0, y1 - y0, 1.0)
    scale = min(10.0, max_px / span) if px_per_cm is None else px_per_cm
    if not (np.isfinite(scale) and scale > 0):
        raise LayoutError(f"pixels per cm must be > 0, got {px_per_cm}")
    if span * scale > MAX_PIXELS:
        raise LayoutError(f"the picture would be {span * scale:.0f} px wide; "
                          f"at most {MAX_PIXELS} (use fewer pixels per cm)")
    return float(scale)


def layout_figure(layout: Layout, px_per_cm: float | None = None, max_px: int = 1200,
                  show_ids: bool = True) -> Figure:
    """The layout drawn (see the module docstring); raises LayoutError for a bad scale."""
    from matplotlib.figure import Figure

    scale = scale_px_per_cm(layout, px_per_cm, max_px)
    x0, y0, x1, y1 = plot_bounds(layout)
    w_px, h_px = (x1 - x0) * scale, (y1 - y0) * scale
    left, right, bottom, top = MARGIN_PX
    fig_w, fig_h = w_px + left + right, h_px + bottom + top
    fig = Figure(figsize=(fig_w / DPI, fig_h / DPI), dpi=DPI)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, w_px / fig_w, h_px / fig_h),
                      label="layout")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    _grid(ax, scale)
    _shapes(ax, layout)
    _texts(ax, layout, show_ids)
    _scale_bar(ax)
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")
    if layout.name:
        ax.set_title(layout.name, loc="left", fontsize=11)
    return fig


def _grid(ax: Axes, scale: float) -> None:
    from matplotlib.ticker import MultipleLocator

    major = 100.0 if 100.0 * scale >= 40 else 500.0
    ax.xaxis.set_major_locator(MultipleLocator(major))
    ax.yaxis.set_major_locator(MultipleLocator(major))
    ax.grid(True, which="major", color="#d4d4d4", lw=0.8)
    if 50.0 * scale >= 6:
        ax.xaxis.set_minor_locator(MultipleLocator(50.0))
        ax.yaxis.set_minor_locator(MultipleLocator(50.0))
        ax.grid(True, which="minor", color="#eeeeee", lw=0.6)
    ax.set_axisbelow(True)
    ax.tick_params(labelsize=8)


def _shapes(ax: Axes, layout: Layout) -> None:
    from matplotlib.collections import LineCollection, PatchCollection, PolyCollection
    from matplotlib.patches import Circle as CirclePatch

    polygons = [np.array(it.points_cm) for it in layout.items if isinstance(it, Polygon)]
    if polygons:
        ax.add_collection(PolyCollection(polygons, facecolors=POLY_FILL, edgecolors="none",
                                         label="polygons"))
    circles = [it for it in layout.items if isinstance(it, Circle)]
    if circles:
        ax.add_collection(PatchCollection(
            [CirclePatch((c.x_cm, c.y_cm), c.radius_cm) for c in circles],
            facecolors=PILLAR_FILL, edgecolors=WALL, linewidths=1.2, label="pillars"))
    walls = mm_to_cm(layout.to_obstacles().segments)  # mm -> cm: every straight wall
    if len(walls):
        ax.add_collection(LineCollection(list(walls.reshape(-1, 2, 2)), colors=WALL, linewidths=2.5,
                                         capstyle="round", label="walls"))


def _texts(ax: Axes, layout: Layout, show_ids: bool) -> None:
    labels = [it for it in layout.items if isinstance(it, Label)]
    if labels:
        ax.scatter([lb.x_cm for lb in labels], [lb.y_cm for lb in labels], marker="x", s=40,
                   color=LABEL, linewidths=1.5, zorder=4, label="labels")
        for lb in labels:
            ax.annotate(lb.text, (lb.x_cm, lb.y_cm), xytext=(7, -4), textcoords="offset points",
                        color=LABEL, fontsize=10, zorder=5)
    poses = [it for it in layout.items if isinstance(it, NamedPose)]
    if poses:
        x = np.array([p.x_cm for p in poses])
        y = np.array([p.y_cm for p in poses])
        th = deg_to_rad(np.array([p.theta_deg for p in poses]))
        ax.scatter(x, y, s=50, color=POSE, zorder=4, label="poses")
        ax.quiver(x, y, np.cos(th), np.sin(th), color=POSE, angles="xy", scale_units="inches",
                  scale=2.5, width=0.0025, headwidth=4.0, headlength=5.0, zorder=4,
                  label="headings")
        for p in poses:
            ax.annotate(p.name, (p.x_cm, p.y_cm), xytext=(7, -14), textcoords="offset points",
                        color=POSE, fontsize=10, zorder=5)
    if show_ids:
        for it in layout.items:
            ix, iy = anchor(it)
            if isinstance(it, Circle):  # beside the disc, not on it
                ix, iy = ix + 0.8 * it.radius_cm, iy + 0.6 * it.radius_cm
            ax.annotate(f"#{it.id}", (ix, iy), xytext=(4, 4), textcoords="offset points",
                        color=ID_TEXT, fontsize=7, zorder=5)


def _scale_bar(ax: Axes) -> None:
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    ax.add_artist(AnchoredSizeBar(ax.transData, 100.0, "1 m", "lower left", pad=0.6,
                                  color="black", frameon=True, size_vertical=0.0,
                                  label_top=True, borderpad=0.5))


def write_png(path: Path, fig: Figure) -> None:
    """Write ``fig`` as the PNG ``path`` (atomically); a write failure is a LayoutError
    naming the file."""
    from trials.figures.style import save

    save(fig, Path(path), svg=False, error=LayoutError)
