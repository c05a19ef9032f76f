"""End points in the target's frame, one panel per maneuver at its own scale: every run's
measured end point (coloured by run number) with its heading as an arrow (one quiver), the
mean, the 1σ and 2σ ellipses of the points' covariance, and the target at the origin."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robot.units import deg_to_rad, rad_to_deg
from trials.figures.style import (
    COLORBAR_IN,
    RUN_CMAP,
    Margins,
    add_legend,
    add_title,
    color_of,
    new_figure,
    panel_grid,
    run_colorbar,
    run_norm,
    styled,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

ARROW_FRACTION = 0.07
"""Heading arrows are this fraction of the panel's span long."""
MAX_ARROWS = 200
"""Most heading arrows per panel (every k-th run beyond): more hide the points."""


@dataclass(frozen=True)
class EndPoints:
    """One maneuver's end points: ``x_cm``, ``y_cm`` (target frame), ``theta_deg`` (end
    heading minus the target's), ``runs`` (run numbers), each (R,), finished runs only."""

    maneuver: str
    title: str
    x_cm: np.ndarray
    y_cm: np.ndarray
    theta_deg: np.ndarray
    runs: np.ndarray


def covariance_ellipse(x: np.ndarray, y: np.ndarray, k: float
                       ) -> tuple[float, float, float, float, float] | None:
    """The k-σ ellipse of the points' sample covariance (ddof 1): (centre x, centre y, width,
    height, angle of the width axis in degrees, counter-clockwise from +x), or None with
    fewer than two points. Width and height are full axes, 2 k sqrt(eigenvalue)."""
    if len(x) < 2:
        return None
    cov = np.cov(np.vstack((x, y)), ddof=1)
    values, vectors = np.linalg.eigh(cov)  # ascending
    values = np.maximum(values, 0.0)
    major = vectors[:, 1]
    angle = rad_to_deg(math.atan2(major[1], major[0]))
    return (float(np.mean(x)), float(np.mean(y)), 2 * k * math.sqrt(values[1]),
            2 * k * math.sqrt(values[0]), angle)


def panel_limits(points: EndPoints) -> tuple[tuple[float, float], tuple[float, float]]:
    """Equal-span (x, y) limits holding the points, their 2σ ellipse and the target, with a
    margin: each panel at its own scale, one scale on both axes."""
    xs = [0.0, *points.x_cm.tolist()]
    ys = [0.0, *points.y_cm.tolist()]
    e = covariance_ellipse(points.x_cm, points.y_cm, 2.0)
    if e is not None:
        cx, cy, w, h, _ = e
        r = max(w, h) / 2
        xs += [cx - r, cx + r]
        ys += [cy - r, cy + r]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    span = max(x1 - x0, y1 - y0, 1e-3) * 1.25
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return (cx - span / 2, cx + span / 2), (cy - span / 2, cy + span / 2)


@styled
def endpoints_figure(panels: list[EndPoints], n: int) -> Figure:
    """The small multiples: one square panel per maneuver (two columns when there are more
    than one), one colour bar of the run numbers."""
    cols = 1 if len(panels) == 1 else 2
    rows = math.ceil(len(panels) / cols)
    margins = Margins(left=0.85, right=0.2 + COLORBAR_IN, bottom=1.0,
                      top=0.65 if cols > 1 else 0.85, wspace=1.0, hspace=0.85)
    fig = new_figure(4.2 * cols + margins.left + margins.right + (cols - 1) * margins.wspace,
                     4.2 * rows + margins.bottom + margins.top + (rows - 1) * margins.hspace)
    grid = panel_grid(fig, rows, cols, margins)
    axes = [fig.add_subplot(grid[i // cols, i % cols], label=p.maneuver)
            for i, p in enumerate(panels)]
    allruns = np.concatenate([p.runs for p in panels]) if panels else np.zeros(0)
    norm = run_norm(allruns)
    for ax, p in zip(axes, panels, strict=True):
        _panel(ax, p, norm)
    run_colorbar(fig, norm, margins)
    handles, labels = axes[0].get_legend_handles_labels() if axes else ([], [])
    add_legend(fig, handles, labels, rows=1 if cols > 1 else 2)
    add_title(fig, f"End points in the target's frame, {n} runs each,"
              + ("\n" if cols == 1 else " ") + "each panel at its own scale (measured end poses)")
    return fig


def _panel(ax: Axes, p: EndPoints, norm: Normalize) -> None:
    from matplotlib.patches import Ellipse

    color = color_of(p.maneuver)
    (x0, x1), (y0, y1) = panel_limits(p)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    for k, style in ((1.0, "-"), (2.0, "--")):
        e = covariance_ellipse(p.x_cm, p.y_cm, k)
        if e is not None:
            cx, cy, w, h, angle = e
            ax.add_patch(Ellipse((cx, cy), w, h, angle=angle, fill=False, ec=color, lw=1.4,
                                 ls=style, zorder=4, label=f"{k:g}σ ellipse of the covariance"))
    length = ARROW_FRACTION * (x1 - x0)
    step = max(1, -(-len(p.x_cm) // MAX_ARROWS))
    th = deg_to_rad(p.theta_deg[::step])
    ax.quiver(p.x_cm[::step], p.y_cm[::step], length * np.cos(th), length * np.sin(th),
              p.runs[::step], cmap=RUN_CMAP, norm=norm, angles="xy", scale_units="xy",
              scale=1.0, width=0.003, alpha=0.6,
              label="end heading (true angle)" + (f", every {step}th run" if step > 1 else ""))
    many = len(p.x_cm) > 300  # small marks without edges, or thousands of runs are a blot
    ax.scatter(p.x_cm, p.y_cm, c=p.runs, cmap=RUN_CMAP, norm=norm, s=5 if many else 16,
               edgecolors="none" if many else "black", linewidths=0.3, zorder=3,
               label="end points")
    if len(p.x_cm):
        ax.plot([np.mean(p.x_cm)], [np.mean(p.y_cm)], "x", color=color, ms=9, mew=2,
                zorder=5, label="mean")
    ax.plot([0.0], [0.0], "+", color="black", ms=14, mew=1.8, zorder=5, label="target")
    ax.set_title(f"{p.title} ({len(p.x_cm)} runs)", color=color)
    ax.set_xlabel("x_e, along the target heading (cm)")
    ax.set_ylabel("y_e, left of the target line (cm)")
