"""The SVG backend: the same primitives as the PNG backend, written as SVG 1.1 elements.

Text uses the viewer's sans-serif font at the bitmap font's cap height, so labels look like
type rather than pixels; positions come from the same layout as the PNG.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from trials.plotting.colors import RGB, to_hex
from trials.plotting.figure import Figure
from trials.plotting.raster import ClipRect, _runs

_FONT = "DejaVu Sans, Verdana, Arial, Helvetica, sans-serif"
_CAP = 0.76  # cap height / font-size; a bit above real faces' ~0.72 so text fits the layout


def _n(v: float) -> str:
    text = f"{v:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _pts(pts: np.ndarray) -> str:
    return " ".join(f"{_n(x)},{_n(y)}" for x, y in pts)


def _paint(prefix: str, color: RGB | None, alpha: float) -> str:
    if color is None:
        return f' {prefix}="none"'
    out = f' {prefix}="{to_hex(color)}"'
    if alpha < 1.0:
        out += f' {prefix}-opacity="{_n(alpha) if alpha >= 0.01 else f"{alpha:.4f}"}"'
    return out


def _stroke(color: RGB, width: float, alpha: float, dash: tuple[float, ...] | None) -> str:
    out = _paint("stroke", color, alpha) + f' stroke-width="{_n(width)}"'
    out += ' stroke-linecap="round" stroke-linejoin="round"'
    if dash:
        out += f' stroke-dasharray="{" ".join(_n(d) for d in dash)}"'
    return out


Dash = tuple[float, ...] | None


class SvgSurface:
    """Collects SVG elements; ``document()`` gives the finished file."""

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height
        self.parts: list[str] = []
        self.defs: list[str] = []
        self.open_groups: list[bool] = []  # per open group: does it hold an open clip group?
        self.clip_open = False
        self._clip_ids = 0

    def document(self) -> str:
        while self.open_groups:
            self.end_group()
        self._close_clip()
        head = (
            '<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{self.width}" '
            f'height="{self.height}" viewBox="0 0 {self.width} {self.height}">\n'
        )
        defs = "<defs>\n" + "\n".join(self.defs) + "\n</defs>\n" if self.defs else ""
        return head + defs + "\n".join(self.parts) + "\n</svg>\n"

    def group(self, name: str) -> None:
        self.parts.append(f"<g class={quoteattr(name)}>")
        self.open_groups.append(False)

    def end_group(self) -> None:
        self._close_clip()
        if self.open_groups:
            self.open_groups.pop()
            self.parts.append("</g>")

    def _close_clip(self) -> None:
        if self.clip_open:
            self.parts.append("</g>")
            self.clip_open = False

    def set_clip(self, clip: ClipRect | None) -> None:
        self._close_clip()
        if clip is None:
            return
        self._clip_ids += 1
        cid = f"clip{self._clip_ids}"
        x0, y0, x1, y1 = clip
        self.defs.append(
            f'<clipPath id="{cid}"><rect x="{x0}" y="{y0}" width="{x1 - x0}" '
            f'height="{y1 - y0}"/></clipPath>'
        )
        self.parts.append(f'<g clip-path="url(#{cid})">')
        self.clip_open = True

    def rect(
        self, x0: float, y0: float, x1: float, y1: float, color: RGB, alpha: float = 1.0
    ) -> None:
        x0, x1 = sorted((x0, x1))
        y0, y1 = sorted((y0, y1))
        self.parts.append(
            f'<rect x="{_n(x0)}" y="{_n(y0)}" width="{_n(x1 - x0)}" height="{_n(y1 - y0)}"'
            f"{_paint('fill', color, alpha)}/>"
        )

    def polyline(
        self, pts: np.ndarray, width_px: float, color: RGB, alpha: float, dash: Dash
    ) -> None:
        style = _stroke(color, width_px, alpha, dash)
        for run in _runs(np.asarray(pts, dtype=float)):
            self.parts.append(f'<polyline points="{_pts(run)}" fill="none"{style}/>')

    def polygon(self, pts: np.ndarray, color: RGB, alpha: float) -> None:
        pts = np.asarray(pts, dtype=float)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) >= 3:
            self.parts.append(f'<polygon points="{_pts(pts)}"{_paint("fill", color, alpha)}/>')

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
        paint = _paint("fill", face, face_alpha)
        paint += _stroke(edge, width_px, alpha, dash) if edge is not None else ' stroke="none"'
        deg = math.degrees(angle_rad)
        self.parts.append(
            f'<ellipse cx="{_n(cx)}" cy="{_n(cy)}" rx="{_n(rx)}" ry="{_n(ry)}" '
            f'transform="rotate({_n(deg)} {_n(cx)} {_n(cy)})"{paint}/>'
        )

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
        cx, cy = np.asarray(cx, float), np.asarray(cy, float)
        ok = np.isfinite(cx) & np.isfinite(cy)
        if not ok.any():
            return
        r = 0.5 * size_px
        if marker in ("x", "+"):
            paint = ' fill="none"' + _stroke(face, max(edge_px, 1.5), alpha, None)
        else:
            paint = _paint("fill", face, alpha)
            if edge is not None:
                paint += _paint("stroke", edge, alpha) + f' stroke-width="{_n(edge_px)}"'
        self.parts.append(f'<g class="markers"{paint}>')
        for x, y in zip(cx[ok], cy[ok], strict=True):
            self.parts.append(_marker(marker, float(x), float(y), r))
        self.parts.append("</g>")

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
        from trials.plotting import font

        desc = size_px * font.DESCENT / font.ASCENT
        shift = {"top": size_px, "center": 0.5 * size_px, "baseline": 0.0, "bottom": -desc}[va]
        anchor = {"left": "start", "center": "middle", "right": "end"}[ha]
        size = size_px / _CAP
        if rotate:
            pos = f'x="{_n(x + shift)}" y="{_n(y)}" transform="rotate(-90 {_n(x + shift)} {_n(y)})"'
        else:
            pos = f'x="{_n(x)}" y="{_n(y + shift)}"'
        self.parts.append(
            f'<text {pos} font-family="{_FONT}" font-size="{_n(size)}" text-anchor="{anchor}"'
            f' fill="{to_hex(color)}">{escape(text)}</text>'
        )


def _marker(marker: str, x: float, y: float, r: float) -> str:
    if marker == "o":
        return f'<circle cx="{_n(x)}" cy="{_n(y)}" r="{_n(r)}"/>'
    if marker == "s":
        h = 0.886 * r
        return f'<rect x="{_n(x - h)}" y="{_n(y - h)}" width="{_n(2 * h)}" height="{_n(2 * h)}"/>'
    if marker == "D":
        h = 0.886 * r * math.sqrt(2)
        pts = [(x, y - h), (x + h, y), (x, y + h), (x - h, y)]
    elif marker in ("^", "v"):
        s = 1.0 if marker == "^" else -1.0
        c, a = y, 0.6 * r  # centroid on the point, as in the raster
        pts = [
            (x, c - s * 2 * a),
            (x + a * math.sqrt(3), c + s * a),
            (x - a * math.sqrt(3), c + s * a),
        ]
    else:
        d = r * (math.sqrt(0.5) if marker == "x" else 1.0)
        if marker == "x":
            return (
                f'<path d="M{_n(x - d)},{_n(y - d)}L{_n(x + d)},{_n(y + d)}'
                f'M{_n(x - d)},{_n(y + d)}L{_n(x + d)},{_n(y - d)}"/>'
            )
        return (
            f'<path d="M{_n(x - d)},{_n(y)}L{_n(x + d)},{_n(y)}'
            f'M{_n(x)},{_n(y - d)}L{_n(x)},{_n(y + d)}"/>'
        )
    return f'<polygon points="{_pts(np.array(pts))}"/>'


def render_svg(fig: Figure) -> str:
    """The figure as an SVG document."""
    from trials.plotting.draw import draw_figure

    surf = SvgSurface(fig.width_px, fig.height_px)
    draw_figure(fig, surf)
    return surf.document()
