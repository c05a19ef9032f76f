"""The PNG backend: a ``Surface`` over the numpy ``Canvas``."""

from __future__ import annotations

import math

import numpy as np

from trials.plotting.colors import RGB
from trials.plotting.figure import Figure
from trials.plotting.raster import Canvas, ClipRect

Dash = tuple[float, ...] | None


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

    def rect(
        self, x0: float, y0: float, x1: float, y1: float, color: RGB, alpha: float = 1.0
    ) -> None:
        self.canvas.fill_rect(x0, y0, x1, y1, color, alpha, self.clip)

    def polyline(
        self, pts: np.ndarray, width_px: float, color: RGB, alpha: float, dash: Dash
    ) -> None:
        self.canvas.stroke(pts, width_px, color, alpha, dash, self.clip)

    def polygon(self, pts: np.ndarray, color: RGB, alpha: float) -> None:
        self.canvas.fill_polygon(pts, color, alpha, self.clip)

    def ellipse(
        self,
        cx: float,
        cy: float,
        rx: float,
        ry: float,
        angle_rad: float,
        face: RGB | None,
        face_alpha: float,
        edge: RGB | None,
        width_px: float,
        alpha: float,
        dash: Dash,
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

    def markers(
        self,
        cx: np.ndarray,
        cy: np.ndarray,
        size_px: float,
        marker: str,
        face: RGB,
        edge: RGB | None,
        edge_px: float,
        alpha: float,
    ) -> None:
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

    def text(
        self,
        text: str,
        x: float,
        y: float,
        size_px: float,
        color: RGB,
        ha: str,
        va: str,
        rotate: bool = False,
    ) -> None:
        self.canvas.text(text, x, y, size_px, color, ha, va, rotate, self.clip)


def render_rgb(fig: Figure) -> np.ndarray:
    """The figure as a uint8 (H, W, 3) image."""
    from trials.plotting.draw import draw_figure

    surf = RasterSurface(fig.width_px, fig.height_px, fig.style.background)
    draw_figure(fig, surf)
    return surf.canvas.to_uint8()
