"""A figure: a page of ``width_px`` x ``height_px`` holding a grid of axes panels."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trials.plotting.axes import Axes
from trials.plotting.errors import PlotArgumentError, PlotWriteError
from trials.plotting.style import Style

if TYPE_CHECKING:
    from trials.plotting.layout import Panel


MAX_PIXELS = 20_000_000  # the float32 RGB canvas of this is 240 MB


class Figure:
    """A page with ``nrows`` x ``ncols`` panels (``fig.axes``, row-major) and an optional title.

    The model knows nothing of output formats: ``save`` picks PNG or SVG by the file suffix.
    """

    def __init__(
        self,
        width_px: int = 1000,
        height_px: int = 700,
        *,
        nrows: int = 1,
        ncols: int = 1,
        title: str | None = None,
        style: Style | None = None,
    ) -> None:
        w, h = int(width_px), int(height_px)
        if not (16 <= w <= 8000 and 16 <= h <= 8000) or w * h > MAX_PIXELS:
            raise PlotArgumentError(
                f"figure: size {width_px}x{height_px} px: each side must be in 16..8000 and "
                f"the area at most {MAX_PIXELS:,} px"
            )
        if int(nrows) < 1 or int(ncols) < 1:
            raise PlotArgumentError(f"figure: need nrows, ncols >= 1, got {nrows}, {ncols}")
        self.width_px, self.height_px = int(width_px), int(height_px)
        self.nrows, self.ncols = int(nrows), int(ncols)
        self.title = title
        self.style = style or Style()
        self.axes: list[Axes] = [Axes() for _ in range(self.nrows * self.ncols)]

    def ax(self, row: int = 0, col: int = 0) -> Axes:
        """The panel at (row, col)."""
        if not (0 <= row < self.nrows and 0 <= col < self.ncols):
            raise PlotArgumentError(f"figure: no panel ({row}, {col}) in {self.nrows}x{self.ncols}")
        return self.axes[row * self.ncols + col]

    def set_title(self, title: str | None) -> Figure:
        self.title = title
        return self

    def panels(self) -> list[Panel]:
        """The pixel geometry the backends will use: one ``Panel`` per axes (rect, limits, ticks).

        ``panel.px(x)``, ``panel.py(y)`` map data coordinates to pixel coordinates (y down).
        """
        from trials.plotting.layout import layout

        with _quiet_numbers():
            return layout(
                self.axes,
                self.nrows,
                self.ncols,
                self.width_px,
                self.height_px,
                self.title,
                self.style,
            )

    def render_rgb(self) -> np.ndarray:
        """The figure rasterised: uint8 array of shape (height_px, width_px, 3)."""
        from trials.plotting.render_png import render_rgb

        with _quiet_numbers():
            return render_rgb(self)

    def to_png(self) -> bytes:
        """PNG file bytes (8-bit RGB)."""
        from trials.plotting.png import encode_png

        return encode_png(self.render_rgb())

    def to_svg(self) -> str:
        """SVG document text."""
        from trials.plotting.render_svg import render_svg

        with _quiet_numbers():
            return render_svg(self)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``path`` (.png or .svg, by suffix; parent folders are made) and return it."""
        out = Path(path)
        suffix = out.suffix.lower()
        if suffix not in (".png", ".svg"):
            raise PlotArgumentError(f"figure: {out}: suffix must be .png or .svg")
        data = self.to_png() if suffix == ".png" else self.to_svg().encode("utf-8")
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            tmp = out.with_name(out.name + ".tmp")
            tmp.write_bytes(data)
            tmp.replace(out)
        except OSError as exc:
            raise PlotWriteError(f"figure: cannot write {out}: {exc.strerror or exc}") from None
        return out


def _quiet_numbers() -> np.errstate:
    """Inf/NaN in the data are masked out where drawn; numpy need not warn on the way there."""
    return np.errstate(invalid="ignore", over="ignore", divide="ignore")
