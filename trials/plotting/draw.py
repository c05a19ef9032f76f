"""Walk a figure's panels and artists and issue drawing primitives to a ``Surface``."""

from __future__ import annotations

import math

import numpy as np

from trials.plotting.artists import Arrows, Bars, Ellipse, Line, RefLine, Scatter, Span, Text
from trials.plotting.figure import Figure
from trials.plotting.layout import LegendBox, Panel, layout
from trials.plotting.style import Style, text_size
from trials.plotting.surface import Surface


def draw_figure(fig: Figure, surf: Surface) -> list[Panel]:
    """Draw ``fig`` on ``surf``; returns the panel geometry used (for tests and callers)."""
    st = fig.style
    panels = layout(fig.axes, fig.nrows, fig.ncols, fig.width_px, fig.height_px, fig.title, st)
    surf.set_clip(None)
    surf.rect(0, 0, fig.width_px, fig.height_px, st.background)
    if fig.title:
        surf.group("suptitle")
        surf.text(fig.title, fig.width_px / 2, st.pad_px, st.suptitle_px, st.text, "center", "top")
        surf.end_group()
    for panel in panels:
        if panel.axes.visible:
            _draw_panel(panel, surf, st)
    return panels


def screen_ellipse(panel: Panel, art: Ellipse) -> tuple[float, float, float, float, float]:
    """A data ellipse mapped to pixels: (cx, cy, rx, ry, angle_rad) with y down."""
    c, s = math.cos(art.angle_rad), math.sin(art.angle_rad)
    rot = np.array([[c, -s], [s, c]])
    shape = rot @ np.diag([art.a**2, art.b**2]) @ rot.T
    scale = np.diag([panel.sx, -panel.sy])
    vals, vecs = np.linalg.eigh(scale @ shape @ scale)
    vals = np.clip(vals, 0, None)
    angle = math.atan2(vecs[1, 1], vecs[0, 1])
    cx, cy = float(panel.px(art.cx)), float(panel.py(art.cy))
    return cx, cy, math.sqrt(vals[1]), math.sqrt(vals[0]), angle


def _draw_panel(p: Panel, surf: Surface, st: Style) -> None:
    ax = p.axes
    x0, y0, x1, y1 = p.rect
    clip = (int(x0), int(y0), int(x1), int(y1))
    surf.group("panel")
    surf.set_clip(None)
    surf.rect(x0, y0, x1, y1, st.panel)
    if ax.grid:
        surf.group("grid")
        for t in p.xticks:
            gx = math.floor(float(p.px(t)))
            if x0 < gx < x1 - 1:
                surf.rect(gx, y0, gx + 1, y1, st.grid)
        for t in p.yticks:
            gy = math.floor(float(p.py(t)))
            if y0 < gy < y1 - 1:
                surf.rect(x0, gy, x1, gy + 1, st.grid)
        surf.end_group()
    surf.group("data")
    surf.set_clip(clip)
    for art in sorted(ax.artists, key=lambda a: a.zorder):
        _draw_artist(p, art, surf, st)
    surf.set_clip(None)
    surf.end_group()
    _draw_frame(p, surf, st)
    if p.legend is not None:
        _draw_legend(p.legend, surf, st)
    surf.end_group()


def _draw_artist(p: Panel, art: object, surf: Surface, st: Style) -> None:
    x0, y0, x1, y1 = p.rect
    if isinstance(art, Line):
        pts = np.column_stack((p.px(art.x), p.py(art.y)))
        surf.polyline(pts, art.width_px, art.color, art.alpha, art.dash)
    elif isinstance(art, Scatter):
        surf.markers(
            p.px(art.x),
            p.py(art.y),
            art.size_px,
            art.marker,
            art.color,
            art.edgecolor,
            art.edge_width_px,
            art.alpha,
        )
    elif isinstance(art, Ellipse):
        cx, cy, rx, ry, ang = screen_ellipse(p, art)
        surf.ellipse(
            cx,
            cy,
            rx,
            ry,
            ang,
            art.facecolor,
            art.face_alpha,
            art.edgecolor,
            art.width_px,
            art.alpha,
            art.dash,
        )
    elif isinstance(art, Bars):
        bottom = float(p.py(art.bottom))
        for left, right, h in zip(p.px(art.left), p.px(art.right), art.height, strict=True):
            if h == 0:
                continue
            top = float(p.py(art.bottom + h))
            surf.rect(float(left), top, float(right), bottom, art.color, art.alpha)
            if art.edgecolor is not None:
                outline = np.array([[left, bottom], [left, top], [right, top], [right, bottom]])
                surf.polyline(outline, 1.0, art.edgecolor, 1.0, None)
    elif isinstance(art, RefLine):
        if art.orientation == "v":
            v = float(p.px(art.value))
            pts = np.array([[v, y0], [v, y1]])
        else:
            v = float(p.py(art.value))
            pts = np.array([[x0, v], [x1, v]])
        surf.polyline(pts, art.width_px, art.color, art.alpha, art.dash)
    elif isinstance(art, Span):
        if art.orientation == "v":
            surf.rect(float(p.px(art.lo)), y0, float(p.px(art.hi)), y1, art.color, art.alpha)
        else:
            surf.rect(x0, float(p.py(art.hi)), x1, float(p.py(art.lo)), art.color, art.alpha)
    elif isinstance(art, Text):
        tx, ty = p.text_anchor(art)
        if art.background is not None:
            w, asc, desc = text_size(art.text, art.size_px)
            bx = tx - {"left": 0, "center": w / 2, "right": w}[art.ha]
            by = ty - {"top": 0, "center": asc / 2, "baseline": asc, "bottom": asc + desc}[art.va]
            surf.rect(bx - 4, by - 4, bx + w + 4, by + asc + desc + 3, art.background, 0.85)
        surf.text(art.text, tx, ty, art.size_px, art.color, art.ha, art.va)
    elif isinstance(art, Arrows):
        _draw_arrows(p, art, surf)


def _draw_arrows(p: Panel, art: Arrows, surf: Surface) -> None:
    sx, sy = p.px(art.x), p.py(art.y)
    dx, dy = np.cos(art.angle_rad) * p.sx, -np.sin(art.angle_rad) * p.sy
    norm = np.hypot(dx, dy)
    for i in range(sx.size):
        if not (np.isfinite([sx[i], sy[i], dx[i], dy[i]]).all() and norm[i] > 0):
            continue
        ux, uy = dx[i] / norm[i], dy[i] / norm[i]
        _arrow(
            surf,
            float(sx[i]),
            float(sy[i]),
            ux,
            uy,
            art.length_px,
            art.head_px,
            art.width_px,
            art.color,
            art.alpha,
        )


def _arrow(
    surf: Surface,
    x: float,
    y: float,
    ux: float,
    uy: float,
    length: float,
    head: float,
    width: float,
    color,
    alpha: float,
) -> None:
    tip = np.array([x + ux * length, y + uy * length])
    base = tip - np.array([ux, uy]) * head
    perp = np.array([-uy, ux]) * head * 0.45
    surf.polyline(np.array([[x, y], base + (tip - base) * 0.2]), width, color, alpha, None)
    surf.polygon(np.array([tip, base + perp, base - perp]), color, alpha)


def _draw_frame(p: Panel, surf: Surface, st: Style) -> None:
    x0, y0, x1, y1 = p.rect
    surf.group("frame")
    surf.rect(x0 - 1, y0 - 1, x1 + 1, y0, st.frame)
    surf.rect(x0 - 1, y1, x1 + 1, y1 + 1, st.frame)
    surf.rect(x0 - 1, y0, x0, y1, st.frame)
    surf.rect(x1, y0, x1 + 1, y1, st.frame)
    surf.end_group()
    surf.group("ticks")
    tl = st.tick_len_px
    for t, label in zip(p.xticks, p.xticklabels, strict=True):
        gx = math.floor(float(p.px(t)))
        surf.rect(gx, y1 + 1, gx + 1, y1 + 1 + tl, st.frame)
        surf.text(label, gx + 0.5, y1 + tl + 6, st.tick_px, st.text, "center", "top")
    for t, label in zip(p.yticks, p.yticklabels, strict=True):
        gy = math.floor(float(p.py(t)))
        surf.rect(x0 - 1 - tl, gy, x0 - 1, gy + 1, st.frame)
        surf.text(label, x0 - tl - 6, gy + 0.5, st.tick_px, st.text, "right", "center")
    surf.end_group()
    ax = p.axes
    surf.group("labels")
    if ax.title:
        surf.text(ax.title, (x0 + x1) / 2, y0 - 10, st.title_px, st.text, "center", "baseline")
    if ax.xlabel:
        _, tick_h, _ = text_size("0", st.tick_px)
        ly = y1 + tl + 6 + tick_h + 10
        surf.text(ax.xlabel, (x0 + x1) / 2, ly, st.label_px, st.text, "center", "top")
    if ax.ylabel:
        lx = p.cell[0] + st.pad_px
        surf.text(ax.ylabel, lx, (y0 + y1) / 2, st.label_px, st.text, "center", "top", rotate=True)
    surf.end_group()


def _draw_legend(box: LegendBox, surf: Surface, st: Style) -> None:
    lx0, ly0, lx1, ly1 = box.rect
    surf.group("legend")
    surf.rect(lx0, ly0, lx1, ly1, st.background, 0.9)
    outline = np.array([[lx0, ly0], [lx1, ly0], [lx1, ly1], [lx0, ly1], [lx0, ly0]])
    surf.polyline(outline + 0.5, 1.0, st.legend_edge, 1.0, None)
    for i, (art, label) in enumerate(box.entries):
        col, r = divmod(i, box.rows_per_col)
        cy = ly0 + 4 + box.row_px * (r + 0.5)
        sx0 = lx0 + col * box.col_px + 10
        sx1 = sx0 + box.swatch_px
        mid = 0.5 * (sx0 + sx1)
        if isinstance(art, Line | RefLine):
            surf.polyline(
                np.array([[sx0, cy], [sx1, cy]]), art.width_px, art.color, art.alpha, art.dash
            )
        elif isinstance(art, Scatter):
            surf.markers(
                np.array([mid]),
                np.array([cy]),
                art.size_px,
                art.marker,
                art.color,
                art.edgecolor,
                art.edge_width_px,
                art.alpha,
            )
        elif isinstance(art, Ellipse):
            surf.ellipse(
                mid,
                cy,
                0.5 * box.swatch_px - 2,
                6.0,
                0.0,
                art.facecolor,
                art.face_alpha,
                art.edgecolor,
                art.width_px,
                art.alpha,
                art.dash,
            )
        elif isinstance(art, Bars | Span):
            surf.rect(sx0, cy - 6, sx1, cy + 6, art.color, art.alpha)
        elif isinstance(art, Arrows):
            _arrow(
                surf,
                sx0,
                cy,
                1.0,
                0.0,
                box.swatch_px,
                art.head_px,
                art.width_px,
                art.color,
                art.alpha,
            )
        surf.text(label, sx1 + 8, cy + 0.5, st.legend_px, st.text, "left", "center")
    surf.end_group()
