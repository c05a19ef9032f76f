"""Sizes and colors of the frame around the data, shared by both backends (all in pixels)."""

from __future__ import annotations

from dataclasses import dataclass

from trials.plotting import font
from trials.plotting.colors import RGB, to_rgb

_TEXT = to_rgb("#222222")
_FRAME = to_rgb("#555555")
_GRID = to_rgb("#E3E3E3")
_LEGEND_EDGE = to_rgb("#BBBBBB")


@dataclass(frozen=True)
class Style:
    """Text sizes are cap heights in px; multiples of 7 keep the bitmap font crisp in PNGs."""

    background: RGB = (1.0, 1.0, 1.0)
    panel: RGB = (1.0, 1.0, 1.0)
    text: RGB = _TEXT
    frame: RGB = _FRAME
    grid: RGB = _GRID
    legend_edge: RGB = _LEGEND_EDGE
    suptitle_px: float = 21.0
    title_px: float = 14.0
    label_px: float = 14.0
    tick_px: float = 14.0
    legend_px: float = 14.0
    tick_len_px: float = 5.0
    pad_px: float = 12.0
    tick_spacing_px: float = 90.0  # aim for about one tick per this many pixels


def text_size(text: str, size_px: float) -> tuple[float, float, float]:
    """Width, ascent (cap height) and descent of ``text`` in px at cap height ``size_px``."""
    scale = size_px / font.ASCENT
    return font.text_width(text) * scale, font.ASCENT * scale, font.DESCENT * scale
