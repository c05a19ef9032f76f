"""The three plots of an accuracy report; each writes one file (.png or .svg) and returns it.

All take numpy arrays in cm (positions) and degrees (headings). Points with NaN are left out and
counted in the legend; empty data gives a plot that says so rather than an error; arrays of
different lengths or of non-numbers raise ``PlotDataError`` naming the argument.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from trials.plotting.arrays import as_1d, as_xy, finite_pairs, same_length
from trials.plotting.axes import Axes, covariance_ellipse
from trials.plotting.colors import palette_color, sequential
from trials.plotting.errors import PlotDataError
from trials.plotting.figure import Figure
from trials.plotting.ticks import format_value

PathLike = str | os.PathLike[str]
Point = tuple[float, float]


def _no_data(ax: Axes, message: str) -> None:
    ax.text(0.5, 0.5, message, coords="axes", ha="center", va="center", color="gray")


def _target_of(target: Point | Mapping[object, Point], group: object, where: str) -> Point:
    value = target.get(group) if isinstance(target, Mapping) else target
    if value is None:
        raise PlotDataError(f"{where}: target has no entry for group {group!r}")
    t = as_1d(value, "target", where)
    if t.size != 2 or not np.isfinite(t).all():
        raise PlotDataError(f"{where}: target must be two finite numbers (x_cm, y_cm)")
    return float(t[0]), float(t[1])


def endpoint_scatter(
    path: PathLike,
    x_cm: object,
    y_cm: object,
    *,
    target: Point | Mapping[object, Point] = (0.0, 0.0),
    title: str = "End points",
    by_group: Sequence[object] | None = None,
    theta_deg: object | None = None,
    width_px: int = 900,
    height_px: int = 760,
) -> Path:
    """End points of repeated runs with their 1σ and 2σ error ellipses, per group, equal aspect.

    x_cm, y_cm: shape (n,), end positions in cm. by_group: n labels (e.g. the maneuver of each
    run); None puts all points in one group. target: the commanded end point (x_cm, y_cm), or a
    mapping group -> point. theta_deg: optional end headings, drawn as short arrows.
    The n-σ ellipse is the contour at Mahalanobis distance n of the sample covariance
    (ddof=1); it needs at least 3 finite points of a group.
    """
    where = "endpoint_scatter"
    x, y = as_1d(x_cm, "x_cm", where), as_1d(y_cm, "y_cm", where)
    n = same_length(where, x_cm=x, y_cm=y)
    theta = None
    if theta_deg is not None:
        theta = as_1d(theta_deg, "theta_deg", where)
        same_length(where, x_cm=x, theta_deg=theta)
    groups = np.array(["end points"] * n, dtype=object) if by_group is None else None
    if by_group is not None:
        groups = np.asarray(list(by_group), dtype=object)
        if groups.shape != (n,):
            raise PlotDataError(f"{where}: by_group has {groups.size} labels but x_cm has {n}")
    fig = Figure(width_px, height_px, title=title)
    ax = fig.axes[0]
    ax.set_xlabel("x (cm)").set_ylabel("y (cm)").set_equal_aspect()
    order = list(dict.fromkeys(groups.tolist()))
    targets_drawn: set[Point] = set()
    finite_total = 0
    for i, group in enumerate(order):  # points first, so the legend lists the groups first
        sel = groups == group
        ok = finite_pairs(x, y) & sel
        finite_total += int(ok.sum())
        tgt = _target_of(target, group, where)
        if tgt not in targets_drawn:
            targets_drawn.add(tgt)
            ax.scatter(
                [tgt[0]],
                [tgt[1]],
                marker="+",
                size_px=18,
                color="black",
                edge_width_px=2.0,
                label="target" if len(targets_drawn) == 1 else None,
                zorder=4.0,
            )
        dropped = int(sel.sum() - ok.sum())
        notes = [f"n={int(ok.sum())}"]
        if dropped:
            notes.append(f"{dropped} NaN/inf left out")
        if 0 < ok.sum() < 3:
            notes.append("too few for ellipses")
        elif ok.sum() >= 3 and np.ptp(x[ok]) == 0 and np.ptp(y[ok]) == 0:
            notes.append("all equal")
        label = f"{group} ({', '.join(notes)})"
        if ok.any():
            ax.scatter(
                x[ok], y[ok], color=palette_color(i), size_px=7, edgecolor="white", label=label
            )
    for i, group in enumerate(order):
        ok = finite_pairs(x, y) & (groups == group)
        if theta is not None:
            ok_t = ok & np.isfinite(theta)
            ax.arrows(
                x[ok_t],
                y[ok_t],
                theta[ok_t],
                color=palette_color(i),
                length_px=20,
                width_px=1.2,
                head_px=6,
                alpha=0.8,
                label="heading" if i == 0 else None,
            )
        if ok.sum() >= 3:
            _ellipses(ax, x[ok], y[ok], palette_color(i), first=(i == 0))
    if finite_total == 0:
        _no_data(ax, "no finite end points")
    ax.legend("best", make_room=True)
    return fig.save(path)


def _ellipses(ax: Axes, gx: np.ndarray, gy: np.ndarray, color: str, *, first: bool) -> None:
    mean = (float(gx.mean()), float(gy.mean()))
    cov = np.cov(np.vstack((gx, gy)), ddof=1)
    a1, _b1, _ = covariance_ellipse(cov, 1.0)
    if a1 <= 0:  # all points identical: no spread to draw
        return
    ax.ellipse(
        mean,
        cov=cov,
        n_sigma=1.0,
        facecolor=color,
        edgecolor=color,
        face_alpha=0.12,
        width_px=1.8,
        label="1σ ellipse" if first else None,
    )
    ax.ellipse(
        mean,
        cov=cov,
        n_sigma=2.0,
        edgecolor=color,
        width_px=1.4,
        dash="dashed",
        label="2σ ellipse" if first else None,
    )
    ax.scatter(
        [mean[0]],
        [mean[1]],
        marker="x",
        size_px=10,
        color=color,
        edge_width_px=2.0,
        label="mean" if first else None,
        zorder=3.5,
    )


def trajectories(
    path: PathLike,
    runs: Sequence[object],
    *,
    reference_path: Sequence[object] | None = None,
    title: str = "Trajectories",
    width_px: int = 1000,
    height_px: int = 700,
) -> Path:
    """Every run's trajectory over the reference path, equal aspect, runs colored in order.

    runs: each an (N, 2) array of (x_cm, y_cm) or a tuple (x_cm, y_cm) of 1-D arrays; NaN
    breaks a line. Run colors go along viridis from the first run (dark) to the last (green),
    so drift over runs (wheel wear) shows. reference_path: polylines in the same forms, or one
    (N, 2) array. Each run's last finite point is marked, and the start (the reference path's
    first point, else the first run's) by a hollow circle.
    """
    where = "trajectories"
    if isinstance(runs, np.ndarray) and runs.ndim == 2:
        runs = [runs]
    lines = [as_xy(r, f"runs[{i}]", where) for i, r in enumerate(runs)]
    refs: list[tuple[np.ndarray, np.ndarray]] = []
    if reference_path is not None:
        if isinstance(reference_path, np.ndarray) and reference_path.ndim == 2:
            reference_path = [reference_path]
        refs = [as_xy(p, f"reference_path[{i}]", where) for i, p in enumerate(reference_path)]
    fig = Figure(width_px, height_px, title=title)
    ax = fig.axes[0]
    ax.set_xlabel("x (cm)").set_ylabel("y (cm)").set_equal_aspect()
    colors = sequential(len(lines)) if len(lines) > 1 else [palette_color(0)] * len(lines)
    any_data = False
    ends_x, ends_y, ends_c = [], [], []
    for i, ((rx, ry), color) in enumerate(zip(lines, colors, strict=True)):
        ok = finite_pairs(rx, ry)
        if not ok.any():
            continue
        any_data = True
        label = None
        if i == 0:
            label = "run 1" if len(lines) > 1 else "run"
        elif i == len(lines) - 1:
            label = f"run {len(lines)}"
        ax.plot(rx, ry, color=color, width_px=1.4, alpha=0.75, label=label)
        last = np.flatnonzero(ok)[-1]
        ends_x.append(rx[last])
        ends_y.append(ry[last])
        ends_c.append(color)
    for j, (px, py) in enumerate(refs):
        if finite_pairs(px, py).any():
            any_data = True
            ax.plot(
                px,
                py,
                color="black",
                width_px=2.0,
                dash="dashed",
                label="reference path" if j == 0 else None,
                zorder=2.5,
            )
    for k, (ex, ey, color) in enumerate(zip(ends_x, ends_y, ends_c, strict=True)):
        ax.scatter(
            [ex],
            [ey],
            color=color,
            size_px=6,
            edgecolor="white",
            label="end points" if k == 0 else None,
            zorder=3.0,
        )
    start = _start_point(refs) or _start_point(lines)
    if start is not None:
        ax.scatter(
            [start[0]],
            [start[1]],
            color="white",
            edgecolor="black",
            edge_width_px=1.5,
            size_px=11,
            label="start",
            zorder=3.5,
        )
    if not any_data:
        _no_data(ax, "no trajectory data")
    ax.legend("best")
    return fig.save(path)


def _start_point(lines: list[tuple[np.ndarray, np.ndarray]]) -> Point | None:
    """The first finite point of the first polyline that has one."""
    for x, y in lines:
        ok = np.flatnonzero(finite_pairs(x, y))
        if ok.size:
            return float(x[ok[0]]), float(y[ok[0]])
    return None


def _unit_for(name: str) -> str:
    low = name.lower()
    return "°" if ("theta" in low or "θ" in low or "heading" in low or "deg" in low) else "cm"


def error_histograms(
    path: PathLike,
    errors: Mapping[str, object],
    *,
    title: str = "End-point errors",
    units: Mapping[str, str] | None = None,
    width_px: int = 1000,
    panel_height_px: int = 380,
) -> Path:
    """One panel per error (e.g. x_e, y_e, theta_e): histogram, mean line and the ±1σ band.

    errors: name -> 1-D array (cm for positions, degrees for headings; NaN left out). units:
    name -> unit text; by default "°" for names with theta/heading/deg, else "cm". Three
    panels per row. The standard deviation is the sample one (ddof=1), as in the report.
    """
    where = "error_histograms"
    if not isinstance(errors, Mapping) or not errors:
        raise PlotDataError(f"{where}: errors must be a non-empty mapping name -> values")
    data = {str(k): as_1d(v, f"errors[{k!r}]", where) for k, v in errors.items()}
    ncols = min(3, len(data))
    nrows = math.ceil(len(data) / ncols)
    top = 50 if title else 0
    fig = Figure(width_px, top + panel_height_px * nrows, nrows=nrows, ncols=ncols, title=title)
    for ax, (name, values) in zip(fig.axes, data.items(), strict=False):
        unit = (units or {}).get(name, _unit_for(name))
        _error_panel(ax, name, values, unit)
    for ax in fig.axes[len(data) :]:
        ax.visible = False
    return fig.save(path)


def _error_panel(ax: Axes, name: str, values: np.ndarray, unit: str) -> None:
    sep = "" if unit == "°" else " "
    v = values[np.isfinite(values)]
    dropped = values.size - v.size
    note = f"n = {v.size}" + (f" + {dropped} NaN/inf" if dropped else "")
    ax.set_title(f"{name}  ({note})").set_xlabel(f"{name} ({unit})").set_ylabel("runs")
    if v.size == 0:
        _no_data(ax, "no finite values")
        return
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if v.size >= 2 else math.nan
    _counts, edges = ax.hist(v, color=palette_color(0), alpha=0.85)
    if math.isfinite(std) and std > 0:
        ax.axvspan(
            mean - std,
            mean + std,
            color=palette_color(1),
            alpha=0.12,
            label=f"±1σ = {format_value(std)}{sep}{unit}",
        )
    ax.axvline(
        mean, color=palette_color(1), width_px=2.0, label=f"mean = {format_value(mean)}{sep}{unit}"
    )
    if edges[0] <= 0.0 <= edges[-1]:  # zero error, if it is in view; never widens the view
        ax.axvline(0.0, color="darkgray", width_px=1.0, dash="dotted")
    if not (math.isfinite(std) and std > 0):
        ax.text(
            0.03,
            0.96,
            "σ = n/a" if not math.isfinite(std) else "σ = 0",
            coords="axes",
            ha="left",
            va="top",
        )
    ax.legend("best", make_room=True)
