"""The UMBmark figure: the return position errors of both directions before and after the
calibration, each direction's centre of gravity with the 1σ and 2σ ellipses of its points,
the circle of radius E_max,syst around the origin, and (on a simulated robot) where the
systematic errors alone bring the robot back. The panels before and after share one scale
(the reduction shows); a third panel shows the after test at its own scale."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from trials.figures.endpoints import covariance_ellipse
from trials.figures.style import Margins, add_legend, add_title, new_figure, panel_grid, styled

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

DIRECTION_COLORS = {"cw": "#0072B2", "ccw": "#D55E00"}
"""Okabe-Ito blue for clockwise, vermilion for counter-clockwise."""
DIRECTION_LABELS = {"cw": "clockwise", "ccw": "counter-clockwise"}


@dataclass(frozen=True)
class ReturnPoints:
    """One test's return errors in cm: ``points`` direction -> (k, 2); ``systematic``
    direction -> (x_cm, y_cm) of the systematic twin's mean return (None where unknown)."""

    title: str
    points: dict[str, np.ndarray]
    systematic: dict[str, tuple[float, float]] | None = None

    def cg(self, direction: str) -> tuple[float, float]:
        p = self.points[direction]
        return (float(np.mean(p[:, 0])), float(np.mean(p[:, 1]))) if len(p) else (0.0, 0.0)

    @property
    def e_max_syst_cm(self) -> float:
        return max(math.hypot(*self.cg(d)) for d in self.points)


def limits(panels: list[ReturnPoints]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Equal-span (x, y) limits (cm) that hold the origin, every point, every 2σ ellipse and
    every E_max,syst circle of ``panels``, with a margin."""
    xs, ys = [0.0], [0.0]
    for p in panels:
        r = p.e_max_syst_cm
        xs += [-r, r]
        ys += [-r, r]
        for d, pts in p.points.items():
            xs += pts[:, 0].tolist()
            ys += pts[:, 1].tolist()
            e = covariance_ellipse(pts[:, 0], pts[:, 1], 2.0)
            if e is not None:
                half = max(e[2], e[3]) / 2
                xs += [e[0] - half, e[0] + half]
                ys += [e[1] - half, e[1] + half]
            if p.systematic is not None:
                xs.append(p.systematic[d][0])
                ys.append(p.systematic[d][1])
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-3) * 1.15
    cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
    return (cx - span / 2, cx + span / 2), (cy - span / 2, cy + span / 2)


@styled
def umbmark_figure(before: ReturnPoints, after: ReturnPoints | None,
                   title: tuple[str, str]) -> Figure:
    """Before and after at one scale, and the after test at its own (one panel for a test
    without an after). ``title``: its two parts, on one line or (one panel) two."""
    panels = [before] if after is None else [before, after, after]
    rows = 2 if after is not None else 6
    margins = Margins(left=0.8, right=0.3, bottom=0.65 + 0.2 * rows,
                      top=0.85 if after is not None else 1.05, wspace=0.85)
    fig = new_figure(4.2 * len(panels) + margins.left + margins.right
                     + (len(panels) - 1) * margins.wspace,
                     4.2 + margins.bottom + margins.top)
    grid = panel_grid(fig, 1, len(panels), margins)
    shared = limits(panels[:2])
    for k, p in enumerate(panels):
        ax = fig.add_subplot(grid[0, k], label=f"panel{k}")
        own = k == 2
        _panel(ax, p, limits([p]) if own else shared,
               p.title + (", at its own scale" if own else ""))
    handles, labels = fig.axes[0].get_legend_handles_labels()
    add_legend(fig, handles, labels, rows=rows)
    add_title(fig, (" " if after is not None else "\n").join(title))
    return fig


def _panel(ax: Axes, p: ReturnPoints,
           lims: tuple[tuple[float, float], tuple[float, float]], title: str) -> None:
    from matplotlib.patches import Circle, Ellipse

    (x0, x1), (y0, y1) = lims
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    r = p.e_max_syst_cm
    ax.add_patch(Circle((0.0, 0.0), r, fill=False, ec="0.35", lw=1.0, ls=":", zorder=2,
                        label="E_max,syst around the start"))
    for d, pts in p.points.items():
        color, word = DIRECTION_COLORS[d], DIRECTION_LABELS[d]
        ax.scatter(pts[:, 0], pts[:, 1], s=22, color=color, edgecolors="black",
                   linewidths=0.3, zorder=3, label=f"{word} returns")
        for k, style in ((1.0, "-"), (2.0, "--")):
            e = covariance_ellipse(pts[:, 0], pts[:, 1], k)
            if e is not None:
                cx, cy, w, h, angle = e
                ax.add_patch(Ellipse((cx, cy), w, h, angle=angle, fill=False, ec=color,
                                     lw=1.2, ls=style, zorder=4,
                                     label=f"{word} {k:g}σ ellipse"))
        ax.plot(*p.cg(d), "X", color=color, ms=10, mec="black", mew=0.6, zorder=5,
                label=f"{word} centre of gravity")
        if p.systematic is not None:
            ax.plot(*p.systematic[d], "D", mfc="none", mec=color, ms=8, mew=1.6, zorder=5,
                    label=f"{word}, systematic errors alone")
    ax.plot([0.0], [0.0], "+", color="black", ms=14, mew=1.8, zorder=6, label="start")
    ax.set_title(f"{title}\nE_max,syst {r:.2f} cm")
    ax.set_xlabel("x error (cm), along the start heading")
    ax.set_ylabel("y error (cm), to its left")
