"""Colors: a color-blind-safe palette (Okabe & Ito 2008), named colors and a sequential map.

A color is given as ``"#rrggbb"``, ``"#rgb"``, a name from ``NAMED`` or an ``(r, g, b)`` tuple of
floats in [0, 1]. Internally colors are ``(r, g, b)`` float tuples in [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trials.plotting.errors import PlotArgumentError

RGB = tuple[float, float, float]

#: Okabe-Ito, ordered for cycling: strongest contrast on white first, yellow last.
PALETTE: tuple[str, ...] = (
    "#0072B2",  # blue
    "#D55E00",  # vermillion
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#E69F00",  # orange
    "#56B4E9",  # sky blue
    "#000000",  # black
    "#F0E442",  # yellow
)

NAMED: dict[str, str] = {
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "red": "#D55E00",
    "green": "#009E73",
    "purple": "#CC79A7",
    "orange": "#E69F00",
    "skyblue": "#56B4E9",
    "yellow": "#F0E442",
    "black": "#000000",
    "white": "#FFFFFF",
    "gray": "#808080",
    "grey": "#808080",
    "darkgray": "#404040",
    "lightgray": "#D9D9D9",
    "grid": "#E6E6E6",
    "text": "#222222",
}

# Viridis anchor points (perceptually uniform, color-blind safe); the bright yellow end is left
# off by ``sequential`` because it has little contrast on white.
_VIRIDIS = (
    np.array(
        [
            [0x44, 0x01, 0x54],
            [0x48, 0x28, 0x78],
            [0x3E, 0x49, 0x89],
            [0x31, 0x68, 0x8E],
            [0x26, 0x82, 0x8E],
            [0x1F, 0x9E, 0x89],
            [0x35, 0xB7, 0x79],
            [0x6E, 0xCE, 0x58],
            [0xB5, 0xDE, 0x2B],
            [0xFD, 0xE7, 0x25],
        ],
        dtype=float,
    )
    / 255.0
)


def to_rgb(color: str | Sequence[float]) -> RGB:
    """Parse a color into an ``(r, g, b)`` tuple of floats in [0, 1]."""
    if isinstance(color, str):
        text = NAMED.get(color.lower(), color)
        if text.startswith("#") and len(text) in (4, 7):
            digits = text[1:]
            if len(digits) == 3:
                digits = "".join(c * 2 for c in digits)
            try:
                value = int(digits, 16)
            except ValueError:
                pass
            else:
                return (
                    (value >> 16) / 255.0,
                    ((value >> 8) & 0xFF) / 255.0,
                    (value & 0xFF) / 255.0,
                )
        raise PlotArgumentError(
            f"color {color!r}: expected '#rrggbb', '#rgb' or one of {', '.join(sorted(NAMED))}"
        )
    try:
        r, g, b = (float(c) for c in color)
    except (TypeError, ValueError):
        raise PlotArgumentError(f"color {color!r}: expected a string or (r, g, b) floats") from None
    if not all(0.0 <= c <= 1.0 for c in (r, g, b)):
        raise PlotArgumentError(f"color {color!r}: (r, g, b) components must lie in [0, 1]")
    return (r, g, b)


def to_hex(color: str | Sequence[float]) -> str:
    """The ``#rrggbb`` form of a color (for SVG)."""
    r, g, b = to_rgb(color)
    return "#{:02x}{:02x}{:02x}".format(*(round(c * 255) for c in (r, g, b)))


def palette_color(index: int) -> str:
    """The ``index``-th color of the cycling palette (wraps around)."""
    return PALETTE[index % len(PALETTE)]


def sequential(n: int, *, start: float = 0.0, stop: float = 0.85) -> list[str]:
    """``n`` colors evenly spaced along viridis, ``start``..``stop`` as fractions of the map."""
    if n <= 0:
        return []
    where = np.linspace(start, stop, n) if n > 1 else np.array([start])
    pos = where * (len(_VIRIDIS) - 1)
    lo = np.clip(np.floor(pos).astype(int), 0, len(_VIRIDIS) - 2)
    frac = (pos - lo)[:, None]
    rgb = _VIRIDIS[lo] * (1 - frac) + _VIRIDIS[lo + 1] * frac
    return [to_hex(tuple(float(c) for c in row)) for row in rgb]
