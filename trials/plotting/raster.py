"""Anti-aliased drawing into a float RGB image with numpy: coverage maps, then alpha blending.

Every primitive computes how much of each pixel it covers (0..1) over its bounding box, clipped
to a pixel rectangle, and blends its color in once; overlapping parts of one polyline or one set
of markers are merged with max() first, so a translucent line does not darken at its joints.
Lines use the distance from each pixel center to the segment (round caps and joins); polygons
are filled by scanlines on a 4x4 supersampling grid; axis-aligned rectangles exactly.
Coordinates are pixels, (0, 0) the top-left corner of the top-left pixel.
"""

from __future__ import annotations

import math

import numpy as np

from trials.plotting import font
from trials.plotting.colors import RGB

ClipRect = tuple[int, int, int, int]  # x0, y0, x1, y1; pixels x0 <= x < x1, y0 <= y < y1
_SS = 4  # polygon supersampling per axis


class Canvas:
    """An RGB image of ``width`` x ``height`` pixels, float32 in [0, 1], being drawn on."""

    def __init__(self, width: int, height: int, background: RGB) -> None:
        self.width, self.height = int(width), int(height)
        self.img = np.empty((self.height, self.width, 3), dtype=np.float32)
        self.img[:] = np.asarray(background, dtype=np.float32)

    @property
    def full(self) -> ClipRect:
        return (0, 0, self.width, self.height)

    def to_uint8(self) -> np.ndarray:
        """The image as uint8 (H, W, 3)."""
        return (np.clip(self.img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)

    def _clip(self, clip: ClipRect | None) -> ClipRect:
        if clip is None:
            return self.full
        x0, y0, x1, y1 = clip
        return (max(0, x0), max(0, y0), min(self.width, x1), min(self.height, y1))

    def blend(
        self,
        cov: np.ndarray,
        x0: int,
        y0: int,
        color: RGB,
        alpha: float = 1.0,
        sparse: bool = False,
    ) -> None:
        """Blend ``color`` with opacity ``alpha * cov`` into the block whose corner is (x0, y0).

        ``sparse``: the block is mostly empty (a line's box); blend only the covered pixels.
        """
        h, w = cov.shape
        if h == 0 or w == 0 or alpha <= 0:
            return
        rgb = np.asarray(color, dtype=np.float32)
        if sparse:
            flat = np.flatnonzero(cov)
            if flat.size < 0.25 * cov.size:  # a thin line across a big box: touch only ink
                a = (cov.ravel()[flat] * np.float32(alpha))[:, None]
                ys, xs = np.divmod(flat, w)
                ys += y0
                xs += x0
                px = self.img[ys, xs]
                self.img[ys, xs] = px + (rgb - px) * a
                return
        region = self.img[y0 : y0 + h, x0 : x0 + w]
        region += (rgb - region) * (cov * np.float32(alpha))[:, :, None]

    # -- rectangles ------------------------------------------------------------------------
    def fill_rect(
        self,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        color: RGB,
        alpha: float = 1.0,
        clip: ClipRect | None = None,
    ) -> None:
        """An axis-aligned rectangle with exact area coverage at fractional edges."""
        cx0, cy0, cx1, cy1 = self._clip(clip)
        x0, x1 = sorted((x0, x1))
        y0, y1 = sorted((y0, y1))
        ix0, iy0 = max(cx0, math.floor(x0)), max(cy0, math.floor(y0))
        ix1, iy1 = min(cx1, math.ceil(x1)), min(cy1, math.ceil(y1))
        if ix1 <= ix0 or iy1 <= iy0:
            return
        cols = np.arange(ix0, ix1, dtype=np.float32)
        rows = np.arange(iy0, iy1, dtype=np.float32)
        covx = np.clip(np.minimum(x1, cols + 1) - np.maximum(x0, cols), 0, 1)
        covy = np.clip(np.minimum(y1, rows + 1) - np.maximum(y0, rows), 0, 1)
        self.blend(np.outer(covy, covx).astype(np.float32), ix0, iy0, color, alpha)

    # -- lines -----------------------------------------------------------------------------
    def stroke(
        self,
        pts: np.ndarray,
        width_px: float,
        color: RGB,
        alpha: float = 1.0,
        dash: tuple[float, ...] | None = None,
        clip: ClipRect | None = None,
    ) -> None:
        """A polyline through pixel points ``pts`` (N, 2); NaN rows break it."""
        pts = np.asarray(pts, dtype=np.float64)
        if dash:
            pts = dash_polyline(pts, dash)
        got = line_coverage(pts, width_px, self._clip(clip))
        if got is not None:
            cov, bx, by = got
            self.blend(cov, bx, by, color, alpha, sparse=True)

    # -- polygons --------------------------------------------------------------------------
    def fill_polygon(
        self, pts: np.ndarray, color: RGB, alpha: float = 1.0, clip: ClipRect | None = None
    ) -> None:
        """A filled polygon (nonzero winding) through pixel points ``pts`` (N, 2)."""
        got = polygon_coverage(np.asarray(pts, dtype=np.float64), self._clip(clip))
        if got is not None:
            cov, bx, by = got
            self.blend(cov, bx, by, color, alpha)

    # -- markers ---------------------------------------------------------------------------
    def markers(
        self,
        cx: np.ndarray,
        cy: np.ndarray,
        size_px: float,
        marker: str,
        face: RGB,
        edge: RGB | None,
        edge_px: float,
        alpha: float = 1.0,
        clip: ClipRect | None = None,
    ) -> None:
        """Markers of diameter ``size_px`` centred at pixel points (cx[i], cy[i])."""
        x0, y0, x1, y1 = self._clip(clip)
        r = 0.5 * size_px
        reach = r + edge_px + 2
        ok = np.isfinite(cx) & np.isfinite(cy)
        ok &= (cx > x0 - reach) & (cx < x1 + reach) & (cy > y0 - reach) & (cy < y1 + reach)
        cx, cy = np.asarray(cx, float)[ok], np.asarray(cy, float)[ok]
        if cx.size == 0:
            return
        k = math.ceil(2 * r + edge_px + 3)
        ox = np.floor(cx - 0.5 * k + 0.5).astype(np.int64)
        oy = np.floor(cy - 0.5 * k + 0.5).astype(np.int64)
        off = np.arange(k)
        gx = ox[:, None, None] + off[None, None, :]
        gy = oy[:, None, None] + off[None, :, None]
        dx = (gx + 0.5 - cx[:, None, None]).astype(np.float32)
        dy = (gy + 0.5 - cy[:, None, None]).astype(np.float32)
        d = _marker_distance(marker, dx, dy, r, edge_px)
        inside = (gx >= x0) & (gx < x1) & (gy >= y0) & (gy < y1)
        bx, by = int(max(x0, ox.min())), int(max(y0, oy.min()))
        bw = int(min(x1, ox.max() + k)) - bx
        bh = int(min(y1, oy.max() + k)) - by
        if bw <= 0 or bh <= 0:
            return
        flat = (gy - by) * bw + (gx - bx)
        layers = [(np.clip(0.5 - d, 0, 1), face)]
        if edge is not None and marker not in ("x", "+"):
            layers.append((np.clip(0.5 * edge_px + 0.5 - np.abs(d), 0, 1), edge))
        for cov, color in layers:
            buf = np.zeros(bh * bw, dtype=np.float32)
            m = inside & (cov > 0)
            np.maximum.at(buf, flat[m], cov[m])
            self.blend(buf.reshape(bh, bw), bx, by, color, alpha, sparse=True)

    # -- text ------------------------------------------------------------------------------
    def text(
        self,
        text: str,
        x: float,
        y: float,
        size_px: float,
        color: RGB,
        ha: str = "left",
        va: str = "baseline",
        rotate: bool = False,
        clip: ClipRect | None = None,
    ) -> None:
        """Bitmap-font text anchored at pixel (x, y); ``rotate`` turns it 90° counter-clockwise.

        ``ha``/``va`` place the anchor (va "baseline" is the baseline, "top" the cap top).
        """
        mask = font.text_mask(text)
        if mask.size == 0:
            return
        scale = size_px / font.ASCENT
        w, h = mask.shape[1] * scale, font.ASCENT * scale
        ox = {"left": 0.0, "center": -0.5 * w, "right": -w}[ha]
        oy = {"top": 0.0, "center": -0.5 * h, "baseline": -h, "bottom": -h - font.DESCENT * scale}[
            va
        ]
        if rotate:  # the string's left end goes to the bottom
            img = np.rot90(mask).astype(np.float32)
            left, top = x + oy, y - ox - w
        else:
            img = mask.astype(np.float32)
            left, top = x + ox, y + oy
        if float(scale).is_integer():  # snap to whole pixels: crisp glyphs
            left, top = round(left), round(top)
        cov, bx, by = _resample(img, left, top, scale)
        x0, y0, x1, y1 = self._clip(clip)
        cx0, cy0 = max(bx, x0), max(by, y0)
        cx1, cy1 = min(bx + cov.shape[1], x1), min(by + cov.shape[0], y1)
        if cx1 > cx0 and cy1 > cy0:
            self.blend(cov[cy0 - by : cy1 - by, cx0 - bx : cx1 - bx], cx0, cy0, color)


def _marker_distance(
    marker: str, dx: np.ndarray, dy: np.ndarray, r: float, edge_px: float
) -> np.ndarray:
    """Signed distance (px) from pixel centres to the marker outline (< 0 inside)."""
    if marker == "o":
        return np.hypot(dx, dy) - r
    if marker == "s":
        return np.maximum(np.abs(dx), np.abs(dy)) - 0.886 * r
    if marker == "D":
        return (np.abs(dx) + np.abs(dy)) * np.float32(math.sqrt(0.5)) - 0.886 * r
    if marker in ("^", "v"):
        sign = 1.0 if marker == "^" else -1.0
        apothem = 0.6 * r
        normals = [
            (0.0, sign),
            (math.cos(math.radians(-30)), -0.5 * sign),
            (-math.cos(math.radians(-30)), -0.5 * sign),
        ]
        return np.maximum.reduce([nx * dx + ny * dy for nx, ny in normals]) - apothem
    if marker == "x":
        dx, dy = (dx + dy) * np.float32(math.sqrt(0.5)), (dx - dy) * np.float32(math.sqrt(0.5))
    arm = r
    along_x = np.hypot(np.maximum(np.abs(dx) - arm, 0), dy)
    along_y = np.hypot(dx, np.maximum(np.abs(dy) - arm, 0))
    return np.minimum(along_x, along_y) - 0.5 * max(edge_px, 1.5)


def _resample(img: np.ndarray, left: float, top: float, scale: float):
    """Area-resample a font bitmap scaled by ``scale`` with its corner at (left, top)."""
    rows, cols = img.shape
    bx, by = math.floor(left), math.floor(top)
    w = math.ceil(left + cols * scale) - bx
    h = math.ceil(top + rows * scale) - by
    return (
        _area_matrix(h, by, top, rows, scale) @ img @ _area_matrix(w, bx, left, cols, scale).T,
        bx,
        by,
    )


def _area_matrix(n_out: int, start: int, origin: float, n_in: int, scale: float) -> np.ndarray:
    """M[i, j]: overlap of output pixel ``start + i`` with input cell j (scaled, at origin)."""
    out_lo = start + np.arange(n_out, dtype=np.float32)[:, None]
    in_lo = origin + np.arange(n_in, dtype=np.float32)[None, :] * scale
    return np.clip(np.minimum(out_lo + 1, in_lo + scale) - np.maximum(out_lo, in_lo), 0, 1)


def dash_polyline(pts: np.ndarray, pattern: tuple[float, ...]) -> np.ndarray:
    """The "on" pieces of a dash ``pattern`` (px lengths on, off, ...) along ``pts``, NaN-separated.

    The pattern restarts at every NaN break.
    """
    period = float(sum(pattern))
    bounds = np.cumsum((0.0, *pattern))  # on-intervals: [bounds[2i], bounds[2i+1]]
    pieces: list[np.ndarray] = []
    nan_row = np.full((1, 2), np.nan)
    for run in _runs(pts):
        seg = np.hypot(*np.diff(run, axis=0).T)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        total = s[-1]
        start = 0.0
        while start < total:
            for i in range(0, len(pattern), 2):
                a, b = start + bounds[i], min(start + bounds[i + 1], total)
                if a >= total:
                    break
                inner = (s > a) & (s < b)
                piece = np.vstack((_at(run, s, a), run[inner], _at(run, s, b)))
                pieces += [piece, nan_row]
            start += period
    return np.vstack(pieces) if pieces else np.empty((0, 2))


def _at(run: np.ndarray, s: np.ndarray, where: float) -> np.ndarray:
    return np.array([[np.interp(where, s, run[:, 0]), np.interp(where, s, run[:, 1])]])


def _runs(pts: np.ndarray) -> list[np.ndarray]:
    ok = np.isfinite(pts).all(axis=1)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    return [pts[g] for g in np.split(idx, breaks) if g.size >= 2]


def line_coverage(pts: np.ndarray, width_px: float, clip: ClipRect):
    """Coverage of a polyline of ``width_px`` over its clipped bounding box.

    Returns (cov (h, w) float32, x0, y0) or None if nothing is visible.
    """
    if pts.shape[0] < 2:
        return None
    ok = np.isfinite(pts).all(axis=1)
    seg_ok = ok[:-1] & ok[1:]
    a, b = pts[:-1][seg_ok], pts[1:][seg_ok]
    if a.shape[0] == 0:
        return None
    thin = width_px < 1.0
    r = 0.5 if thin else 0.5 * width_px
    x0, y0, x1, y1 = clip
    pad = r + 1.0
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    vis = (
        (hi[:, 0] >= x0 - pad)
        & (lo[:, 0] <= x1 + pad)
        & (hi[:, 1] >= y0 - pad)
        & (lo[:, 1] <= y1 + pad)
    )
    a, b = clip_segments(a[vis], b[vis], (x0 - pad, y0 - pad, x1 + pad, y1 + pad))
    if a.shape[0] == 0:
        return None
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    bx = int(max(x0, math.floor(lo[:, 0].min() - pad)))
    by = int(max(y0, math.floor(lo[:, 1].min() - pad)))
    bw = int(min(x1, math.ceil(hi[:, 0].max() + pad))) - bx
    bh = int(min(y1, math.ceil(hi[:, 1].max() + pad))) - by
    if bw <= 0 or bh <= 0:
        return None
    length = np.hypot(*(b - a).T)
    piece = float(np.clip(np.percentile(length, 90), 2.0, 16.0))
    k = np.maximum(1, np.ceil(length / piece)).astype(np.int64)
    idx = np.repeat(np.arange(a.shape[0]), k)
    j = np.arange(idx.size) - np.repeat(np.cumsum(k) - k, k)
    t0 = (j / k[idx])[:, None]
    t1 = ((j + 1) / k[idx])[:, None]
    d_ab = b - a
    pa = a[idx] + d_ab[idx] * t0
    pb = a[idx] + d_ab[idx] * t1
    win = math.ceil(piece + 2 * pad) + 1
    ox = np.floor(np.minimum(pa[:, 0], pb[:, 0]) - pad).astype(np.int64)
    oy = np.floor(np.minimum(pa[:, 1], pb[:, 1]) - pad).astype(np.int64)
    off = np.arange(win)
    gx = ox[:, None, None] + off[None, None, :]
    gy = oy[:, None, None] + off[None, :, None]
    qx = (gx + 0.5 - pa[:, 0, None, None]).astype(np.float32)
    qy = (gy + 0.5 - pa[:, 1, None, None]).astype(np.float32)
    vx = (pb[:, 0] - pa[:, 0]).astype(np.float32)[:, None, None]
    vy = (pb[:, 1] - pa[:, 1]).astype(np.float32)[:, None, None]
    vv = np.maximum(vx * vx + vy * vy, np.float32(1e-12))
    t = np.clip((qx * vx + qy * vy) / vv, 0, 1)
    dist = np.hypot(qx - t * vx, qy - t * vy)
    cov = np.clip(np.float32(r + 0.5) - dist, 0, 1)
    if thin:
        cov *= np.float32(max(width_px, 0.0))
    m = (cov > 0) & (gx >= bx) & (gx < bx + bw) & (gy >= by) & (gy < by + bh)
    buf = np.zeros(bh * bw, dtype=np.float32)
    np.maximum.at(buf, ((gy - by) * bw + (gx - bx))[m], cov[m])
    return buf.reshape(bh, bw), bx, by


def clip_segments(a: np.ndarray, b: np.ndarray, box: tuple[float, float, float, float]):
    """Segments a[i]-b[i] (each (N, 2)) cut to ``box`` (Liang-Barsky); those outside dropped."""
    d = b - a
    t0 = np.zeros(a.shape[0])
    t1 = np.ones(a.shape[0])
    keep = np.ones(a.shape[0], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for p, q in (
            (-d[:, 0], a[:, 0] - box[0]),
            (d[:, 0], box[2] - a[:, 0]),
            (-d[:, 1], a[:, 1] - box[1]),
            (d[:, 1], box[3] - a[:, 1]),
        ):
            r = q / p
            keep &= ~((p == 0) & (q < 0))
            t0 = np.where(p < 0, np.maximum(t0, r), t0)
            t1 = np.where(p > 0, np.minimum(t1, r), t1)
    keep &= t0 <= t1
    a2 = a[keep] + d[keep] * t0[keep, None]
    b2 = a[keep] + d[keep] * t1[keep, None]
    return a2, b2


def polygon_coverage(pts: np.ndarray, clip: ClipRect):
    """Coverage of a filled polygon (nonzero winding) on a 4x4 supersampling grid."""
    pts = pts[np.isfinite(pts).all(axis=1)]
    if pts.shape[0] < 3:
        return None
    x0, y0, x1, y1 = clip
    bx = int(max(x0, math.floor(pts[:, 0].min())))
    by = int(max(y0, math.floor(pts[:, 1].min())))
    bw = int(min(x1, math.ceil(pts[:, 0].max()))) - bx
    bh = int(min(y1, math.ceil(pts[:, 1].max()))) - by
    if bw <= 0 or bh <= 0:
        return None
    p0, p1 = pts, np.roll(pts, -1, axis=0)
    moving = p0[:, 1] != p1[:, 1]
    p0, p1 = p0[moving], p1[moving]
    sy = by + (np.arange(bh * _SS) + 0.5) / _SS  # sample row centres
    ylo = np.minimum(p0[:, 1], p1[:, 1])
    yhi = np.maximum(p0[:, 1], p1[:, 1])
    hit = (sy[:, None] >= ylo[None, :]) & (sy[:, None] < yhi[None, :])
    rows, edges = np.nonzero(hit)
    if rows.size == 0:
        return None
    e0, e1 = p0[edges], p1[edges]
    t = (sy[rows] - e0[:, 1]) / (e1[:, 1] - e0[:, 1])
    xc = e0[:, 0] + t * (e1[:, 0] - e0[:, 0])
    direction = np.where(e1[:, 1] > e0[:, 1], 1, -1).astype(np.int32)
    ncols = bw * _SS
    col = np.clip(np.ceil((xc - bx) * _SS - 0.5), 0, ncols).astype(np.int64)
    diff = np.zeros((bh * _SS, ncols + 1), dtype=np.int32)
    np.add.at(diff, (rows, col), direction)
    inside = np.cumsum(diff, axis=1)[:, :ncols] != 0
    cov = inside.reshape(bh, _SS, bw, _SS).mean(axis=(1, 3), dtype=np.float32)
    return cov, bx, by
