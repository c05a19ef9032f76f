"""The drawing primitives a backend offers; ``draw`` speaks only to this interface."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from trials.plotting.colors import RGB
from trials.plotting.raster import ClipRect


class Surface(Protocol):
    """Pixel coordinates, y down. Every call draws inside the current clip rectangle."""

    def group(self, name: str) -> None: ...  # start a named group (SVG <g class=name>)

    def end_group(self) -> None: ...

    def set_clip(self, clip: ClipRect | None) -> None: ...

    def rect(
        self, x0: float, y0: float, x1: float, y1: float, color: RGB, alpha: float = 1.0
    ) -> None: ...

    def polyline(
        self,
        pts: np.ndarray,
        width_px: float,
        color: RGB,
        alpha: float,
        dash: tuple[float, ...] | None,
    ) -> None: ...

    def polygon(self, pts: np.ndarray, color: RGB, alpha: float) -> None: ...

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
        dash: tuple[float, ...] | None,
    ) -> None: ...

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
    ) -> None: ...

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
    ) -> None: ...
