"""The PNG backend: a ``Surface`` over the numpy ``Canvas``."""

from __future__ import annotations

import math

import numpy as np

from trials.plotting.colors import RGB
from trials.plotting.figure import Figure
from trials.plotting.raster import Canvas, ClipRect


class RasterSurface:
    """Draws primitives into a ``Canvas``; groups mean nothing here."""

    def __init__(self, width: int, height: int, background: RGB) -> None:
        self.canvas = Canvas(width, height, background)
        self.clip: ClipRect | None = None

    def group(self, name: str) -> None:
        pass

    def end_group(self) -> None:
        pass

    def set_clip(self, clip: ClipRect | None) -> None:
        self.clip = clip

    def rect(self, x0, y0, x1, y1, color, alpha=1.0) -> None:
        self.canvas.fill_rect(x0, y0, x1, y1, color, alpha, self.clip)

    def polyline(self, pts, width_px, color, alpha, dash) -> None:
        self.canvas.stroke(pts, width_px, color, alpha, dash, self.clip)

    def polygon(self, pts, color, alpha) -> None:
        self.canvas.fill_polygon(pts, color, alpha, self.clip)

    def ellipse(
        self, cx, cy, rx, ry, angle_rad, face, face_alpha, edge, width_px, alpha, dash
    ) -> None:
        n = int(np.clip(2 * math.pi * max(rx, ry) / 3, 24, 720))
        t = np.linspace(0.0, 2 * math.pi, n + 1)
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        u, v = rx * np.cos(t), ry * np.sin(t)
        pts = np.column_stack((cx + c * u - s * v, cy + s * u + c * v))
        if face is not None:
            self.canvas.fill_polygon(pts[:-1], face, face_alpha, self.clip)
        if edge is not None:
            self.canvas.stroke(pts, width_px, edge, alpha, dash, self.clip)

    def markers(self, cx, cy, size_px, marker, face, edge, edge_px, alpha) -> None:
        self.canvas.markers(
            np.asarray(cx, float),
            np.asarray(cy, float),
            size_px,
            marker,
            face,
            edge,
            edge_px,
            alpha,
            self.clip,
        )

    def text(self, text, x, y, size_px, color, ha, va, rotate=False) -> None:
        self.canvas.text(text, x, y, size_px, color, ha, va, rotate, self.clip)


def render_rgb(fig: Figure) -> np.ndarray:
    """The figure as a uint8 (H, W, 3) image."""
    from trials.plotting.draw import draw_figure

    surf = RasterSurface(fig.width_px, fig.height_px, fig.style.background)
    draw_figure(fig, surf)
    return surf.canvas.to_uint8()
