"""The forward ultrasonic range sensor of paper 2.2.2, as pure vectorised geometry.

The robot fires its sonar every 5 ms and pauses when an obstacle lies in its way. Here the
workspace is a set of line segments and circles (``Obstacles``, in mm). ``cast_cone`` models
the beam as the exact cone: the nearest point of any obstacle inside the wedge
``[heading - half_angle, heading + half_angle]``, like the first echo of the whole beam.
``cast_beam`` models it as a fan of ``n_rays`` rays spread evenly across the same wedge
(both edges included; one ray means the axis only): each ray reports the nearest point where
it meets a segment or enters a circle, and the beam's range is the nearest of those; a thin
obstacle between two rays is missed. Hits farther than ``max_range_mm`` are not seen.

Nothing in range gives ``range_mm = math.inf`` and an echo point of ``(nan, nan)``: an
explicit "no echo" that a caller cannot mistake for an object at the range limit. A sensor
inside a circle (or touching a segment) reads 0.

Range noise is the caller's: ``noisy_range(range_mm, sigma_mm, rng)`` adds Gaussian noise
from a ``numpy.random.Generator`` that is passed in (inf stays inf; the result is never
negative).

This module imports nothing from the other packages.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from robot.frames import compose

__all__ = [
    "Obstacles",
    "cast_beam",
    "cast_cone",
    "noisy_range",
    "polygon_segments",
    "rectangle_segments",
]

_SLACK_MM = 1e-6  # segments are hit up to this far beyond their ends


def _as_array(values: object, width: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, width), dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (n, {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must hold finite numbers")
    arr = np.ascontiguousarray(arr)
    arr.setflags(write=False)
    return arr


def polygon_segments(points_mm: Sequence[Sequence[float]], closed: bool = True) -> np.ndarray:
    """The edges of a polyline or polygon.

    ``points_mm``: (K, 2) vertices in mm. Returns (K, 4) segments ``x0 y0 x1 y1`` for a closed
    polygon (the last vertex joins the first), (K - 1, 4) for an open polyline.
    """
    pts = np.asarray(points_mm, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return np.zeros((0, 4))
    ends = np.roll(pts, -1, axis=0) if closed else pts[1:]
    starts = pts if closed else pts[:-1]
    if closed and len(pts) == 2:
        starts, ends = pts[:1], pts[1:]
    return np.hstack([starts, ends])


def rectangle_segments(x_mm: float, y_mm: float, width_mm: float, height_mm: float) -> np.ndarray:
    """The four sides, (4, 4) segments in mm, of the axis-aligned rectangle with one corner at
    (x_mm, y_mm) and the given signed width and height."""
    x1, y1 = x_mm + width_mm, y_mm + height_mm
    return polygon_segments([(x_mm, y_mm), (x1, y_mm), (x1, y1), (x_mm, y1)], closed=True)


@dataclass(frozen=True)
class Obstacles:
    """What the sonar can see, in mm.

    ``segments``: (N, 4) float64, rows ``x0 y0 x1 y1``. ``circles``: (M, 3) float64, rows
    ``cx cy r`` with r >= 0. Polygons and rectangles are given as their edge segments (see
    ``from_shapes``). The arrays are read-only; the matrices ``cast_beam`` needs are computed
    once, here.

    ``segment_names`` and ``circle_names`` name each row for people (``item 3 (circle)``);
    where they are not given, ``segment 1``, ``circle 1``, ... by row. ``layout_pose`` is
    the pose (mm, rad) of the frame these coordinates are in, in the layout's own frame
    (not the origin once :meth:`in_frame` moved them), so that a point can be told in the
    layout's coordinates.
    """

    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    segment_names: tuple[str, ...] = ()
    circle_names: tuple[str, ...] = ()
    layout_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # Derived, for speed (see cast_beam): the (3, 2N + M) matrix
    # [[ey | ay | -cx], [-ex | -ax | -cy], [a x e | 0 | |c|^2 - r^2]].
    _mat: np.ndarray = field(init=False, repr=False, compare=False)
    _starts: np.ndarray = field(init=False, repr=False, compare=False)
    _edges: np.ndarray = field(init=False, repr=False, compare=False)
    _inv_len2: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        seg = _as_array(self.segments, 4, "segments")
        cir = _as_array(self.circles, 3, "circles")
        if np.any(cir[:, 2] < 0):
            raise ValueError("circle radii must be >= 0")
        # Each segment is lengthened by _SLACK_MM at both ends (in the derived matrix only),
        # so that a ray through a shared corner of two walls cannot slip between them by
        # round-off.
        ex, ey = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
        length = np.hypot(ex, ey)
        grow = np.divide(_SLACK_MM, length, out=np.zeros_like(length), where=length > 0)
        ax, ay = seg[:, 0] - grow * ex, seg[:, 1] - grow * ey
        ex, ey = ex * (1.0 + 2.0 * grow), ey * (1.0 + 2.0 * grow)
        cx, cy, r = cir[:, 0], cir[:, 1], cir[:, 2]
        mat = np.vstack(
            [
                np.concatenate([ey, ay, -cx]),
                np.concatenate([-ex, -ax, -cy]),
                np.concatenate([ax * ey - ay * ex, np.zeros(len(seg)), cx * cx + cy * cy - r * r]),
            ]
        )
        mat.setflags(write=False)
        put = object.__setattr__
        put(self, "segments", seg)
        put(self, "circles", cir)
        for name, names, rows in (("segment_names", self.segment_names, len(seg)),
                                  ("circle_names", self.circle_names, len(cir))):
            if names and len(names) != rows:
                raise ValueError(f"{name} must name every row: {len(names)} names for "
                                 f"{rows} rows")
            put(self, name, tuple(names))
        put(self, "layout_pose", tuple(float(v) for v in self.layout_pose))
        put(self, "_mat", mat)
        # for cast_cone: start points and edge vectors (2, N), and 1 / |e|^2 (0 for a point)
        starts = np.ascontiguousarray(seg[:, 0:2].T)
        edges = np.ascontiguousarray((seg[:, 2:4] - seg[:, 0:2]).T)
        len2 = (edges * edges).sum(axis=0)
        inv_len2 = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0.0)
        for name, arr in (("_starts", starts), ("_edges", edges), ("_inv_len2", inv_len2)):
            arr.setflags(write=False)
            put(self, name, arr)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Obstacles):
            return NotImplemented
        return np.array_equal(self.segments, other.segments) and np.array_equal(
            self.circles, other.circles
        )

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def empty(cls) -> Obstacles:
        """No obstacles: every beam reads inf."""
        return cls()

    @classmethod
    def from_shapes(
        cls,
        segments: Iterable[Sequence[float]] = (),
        circles: Iterable[Sequence[float]] = (),
        polylines: Iterable[Sequence[Sequence[float]]] = (),
        polygons: Iterable[Sequence[Sequence[float]]] = (),
        rectangles: Iterable[Sequence[float]] = (),
    ) -> Obstacles:
        """Build from shapes in mm: segments ``(x0, y0, x1, y1)``, circles ``(cx, cy, r)``,
        polylines and polygons as vertex lists ``[(x, y), ...]``, rectangles
        ``(x, y, width, height)`` (axis-aligned, corner at x, y)."""
        parts = [np.asarray(list(segments), dtype=np.float64).reshape(-1, 4)]
        parts += [polygon_segments(p, closed=False) for p in polylines]
        parts += [polygon_segments(p, closed=True) for p in polygons]
        parts += [rectangle_segments(*r) for r in rectangles]
        cir = np.asarray(list(circles), dtype=np.float64).reshape(-1, 3)
        return cls(segments=np.vstack(parts), circles=cir)

    def name_of(self, kind: str, index: int) -> str:
        """What row ``index`` of ``kind`` ("segment" or "circle") is called."""
        names = self.segment_names if kind == "segment" else self.circle_names
        return names[index] if names else f"{kind} {index + 1}"

    @property
    def is_empty(self) -> bool:
        """True when there is nothing to see."""
        return len(self.segments) == 0 and len(self.circles) == 0

    def in_frame(self, x_mm: float, y_mm: float, theta_rad: float) -> Obstacles:
        """The same obstacles expressed in the frame whose origin is at (x_mm, y_mm) with
        heading ``theta_rad`` in the present one (eq 3-14 applied to every point)."""
        c, s = math.cos(theta_rad), math.sin(theta_rad)

        def points(xy: np.ndarray) -> np.ndarray:
            dx, dy = xy[:, 0] - x_mm, xy[:, 1] - y_mm
            return np.column_stack((c * dx + s * dy, -s * dx + c * dy))

        seg = self.segments
        segments = np.hstack((points(seg[:, 0:2]), points(seg[:, 2:4]))) if len(seg) else seg
        cir = self.circles
        circles = np.column_stack((points(cir[:, 0:2]), cir[:, 2])) if len(cir) else cir
        at = compose(self.layout_pose, (x_mm, y_mm, theta_rad))
        return Obstacles(segments=segments, circles=circles,
                         segment_names=self.segment_names, circle_names=self.circle_names,
                         layout_pose=at)


@lru_cache(maxsize=64)
def _ray_table(half_angle_rad: float, n_rays: int) -> tuple[np.ndarray, np.ndarray]:
    """Ray offsets (R,) from the axis, and the (R + 2, 4) matrix ``T`` that ``cast_beam``
    multiplies by its pose matrix: rows ``(cos o, sin o, 0, 0)`` per ray, then ``(0, 0, 1, 0)``
    and ``(0, 0, 0, 1)``."""
    off = np.zeros(1) if n_rays == 1 else np.linspace(-half_angle_rad, half_angle_rad, n_rays)
    table = np.zeros((n_rays + 2, 4))
    table[:n_rays, 0] = np.cos(off)
    table[:n_rays, 1] = np.sin(off)
    table[n_rays, 2] = 1.0
    table[n_rays + 1, 3] = 1.0
    off.setflags(write=False)
    table.setflags(write=False)
    return off, table


def cast_beam(
    obstacles: Obstacles,
    x_mm: float,
    y_mm: float,
    heading_rad: float,
    half_angle_rad: float,
    max_range_mm: float,
    n_rays: int,
) -> tuple[float, float, float]:
    """Cast the sonar cone from the sensor pose and return ``(range_mm, echo_x_mm, echo_y_mm)``.

    The cone has ``n_rays`` rays (>= 1) evenly spaced over ``heading_rad +- half_angle_rad``
    (edges included; one ray is the axis alone). ``range_mm`` is the distance from the sensor
    to the nearest hit of any ray, at most ``max_range_mm``; the echo point is that hit.
    Nothing within range: ``(inf, nan, nan)``. A sensor inside a circle reads 0 (echo at the
    sensor). A ray that runs exactly along a segment does not see that segment (the walls
    at its ends still do).

    Cost: two small matrix products and about twenty array operations on (R, N + M) arrays,
    whatever the pose; no Python loop over obstacles or rays.
    """
    if n_rays < 1:
        raise ValueError("n_rays must be >= 1")
    mat = obstacles._mat
    n_seg = len(obstacles.segments)
    n_all = mat.shape[1] - n_seg
    if n_all == 0:
        return math.inf, math.nan, math.nan
    off, table = _ray_table(float(half_angle_rad), int(n_rays))
    r = len(off)
    x, y = float(x_mm), float(y_mm)
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    # v = table @ pose: rows 0..R-1 are (dx, dy, 0, d x p, d . p) of each ray, row R is
    # (-x, -y, 1, ...) and row R + 1 is (2x, 2y, 1, ...).
    pose = np.array(
        (
            (c, s, 0.0, c * y - s * x, c * x + s * y),
            (-s, c, 0.0, -s * y - c * x, -s * x + c * y),
            (-x, -y, 1.0, 0.0, 0.0),
            (2.0 * x, 2.0 * y, 1.0, 0.0, 0.0),
        )
    )
    v = table @ pose
    # prod rows 0..R-1: d x e | d x a | -d . c ; row R: w x e (w = a - p) in the segment
    # block; row R + 1: |p - c|^2 - r^2 - |p|^2 in the circle block.
    prod = v[:, :3] @ mat
    t_all = np.full((r, n_all), np.inf)
    if n_seg:
        # Ray p + t d meets segment a + u e at t = (w x e)/(d x e), u = (w x d)/(d x e),
        # where w x d = d x p - d x a. Parallel rays (|den| <= 1e-290: within 1e-290 rad of
        # the line, where a division would overflow) are not divided and keep t = inf. u is
        # divided out, not tested as num (num - den) <= 0: for a ray within about 1e-150 rad
        # of a segment's line that product underflows to 0, and a segment behind the sensor
        # read as a hit at t = -0.0.
        den = prod[:r, :n_seg]
        t_seg = t_all[:, :n_seg]
        nonzero = np.abs(den) > 1e-290
        np.divide(prod[r, :n_seg], den, out=t_seg, where=nonzero)
        u = v[:r, 3:4] - prod[:r, n_seg : 2 * n_seg]
        np.divide(u, den, out=u, where=nonzero)
        np.putmask(t_seg, (u < 0.0) | (u > 1.0), np.inf)
    if n_all > n_seg:
        # b = d . (p - c), c0 = |p - c|^2 - r^2, entry at t = -b - sqrt(b^2 - c0); a miss
        # (b^2 < c0) takes sqrt(inf) and so t = -inf.
        c0 = prod[r + 1, 2 * n_seg :] + (x * x + y * y)
        if c0.min() <= 0.0:
            return 0.0, x, y
        b = prod[:r, 2 * n_seg :] + v[:r, 4:5]
        disc = b * b
        disc -= c0
        np.putmask(disc, disc < 0.0, np.inf)
        np.sqrt(disc, out=disc)
        disc += b
        np.negative(disc, out=t_all[:, n_seg:])
    np.putmask(t_all, t_all < 0.0, np.inf)  # behind the sensor
    k = int(t_all.argmin())
    t_best = float(t_all.flat[k])
    if not t_best <= max_range_mm:
        return math.inf, math.nan, math.nan
    a = heading_rad + float(off[k // n_all])
    return t_best, x + t_best * math.cos(a), y + t_best * math.sin(a)


def cast_cone(
    obstacles: Obstacles,
    x_mm: float,
    y_mm: float,
    heading_rad: float,
    half_angle_rad: float,
    max_range_mm: float,
) -> tuple[float, float, float]:
    """The exact cone: ``(range_mm, echo_x_mm, echo_y_mm)`` of the nearest point of any
    obstacle inside the wedge ``heading_rad +- half_angle_rad`` (0 <= half angle < 90 deg)
    from the sensor at (x_mm, y_mm), like the first echo of a sonar's whole beam. Unlike
    :func:`cast_beam`'s fan of rays, nothing inside the cone slips between rays: a pillar of
    any size within the half angle is seen. Nothing within ``max_range_mm``: ``(inf, nan,
    nan)``; a sensor inside a circle (or on a segment) reads 0, the echo at the sensor.

    Each segment is clipped to the wedge (three half-planes through the sensor: right of the
    left edge, left of the right edge, ahead of it), then its nearest point to the sensor is
    taken; a circle whose centre lies in the wedge is nearest along the line to its centre,
    any other is nearest where an edge of the wedge enters it. Vectorised over obstacles.
    """
    if not 0.0 <= half_angle_rad < math.pi / 2:
        raise ValueError("the cone's half angle must be in [0, 90) degrees")
    x, y = float(x_mm), float(y_mm)
    cl, sl = math.cos(heading_rad + half_angle_rad), math.sin(heading_rad + half_angle_rad)
    cr, sr = math.cos(heading_rad - half_angle_rad), math.sin(heading_rad - half_angle_rad)
    ca, sa = math.cos(heading_rad), math.sin(heading_rad)
    # inside the wedge: n . (q - p) >= 0 for the three normals (right of the left edge, left
    # of the right edge, ahead of the sensor)
    normals = np.array(((sl, -cl), (-sr, cr), (ca, sa)))
    offsets = normals @ (x, y)
    best, best_x, best_y = math.inf, math.nan, math.nan
    seg = obstacles.segments
    if len(seg):
        starts, edges = obstacles._starts, obstacles._edges  # (2, N) each
        f0 = normals @ starts
        f0 -= offsets[:, None]
        f1 = normals @ edges
        # along the segment q(u) = a + u e each condition is f0 + u f1 >= 0
        bound = np.divide(-f0, f1, out=np.zeros_like(f0), where=f1 != 0.0)
        lo = np.where(f1 > 0.0, bound, 0.0).max(axis=0)
        hi = np.where(f1 < 0.0, bound, 1.0).min(axis=0)
        np.maximum(lo, 0.0, out=lo)
        np.minimum(hi, 1.0, out=hi)
        shut = ((f1 == 0.0) & (f0 < -1e-9)).any(axis=0) | (lo > hi + 1e-12)
        wx, wy = starts[0] - x, starts[1] - y
        u = -(wx * edges[0] + wy * edges[1])
        u *= obstacles._inv_len2
        np.clip(u, lo, np.maximum(lo, hi), out=u)
        qx = wx + u * edges[0]
        qy = wy + u * edges[1]
        dist = np.hypot(qx, qy)
        dist[shut] = np.inf
        k = int(dist.argmin())
        if dist[k] < best:
            best, best_x, best_y = float(dist[k]), x + float(qx[k]), y + float(qy[k])
    cir = obstacles.circles
    if len(cir):
        w = cir[:, 0:2].T - ((x,), (y,))  # (2, M) from the sensor to each centre
        r = cir[:, 2]
        centre = np.hypot(w[0], w[1])
        if (centre <= r).any():
            return 0.0, x, y
        ahead: np.ndarray = np.asarray(((normals @ w) >= 0.0).all(axis=0))
        # nearest along the line to the centre when the centre is in the wedge; otherwise
        # where an edge of the wedge enters the circle: t = b - sqrt(b^2 - (|w|^2 - r^2))
        b = np.array(((cl, sl), (cr, sr))) @ w  # (2 edges, M)
        disc = b * b - (centre * centre - r * r)
        disc[(disc < 0.0) | (b <= 0.0)] = np.inf  # a miss, or behind the sensor
        t = b - np.sqrt(disc)  # -inf where disc is inf: set to inf below
        t[np.isinf(disc)] = np.inf
        dist = np.where(ahead, centre - r, t.min(axis=0))
        k = int(dist.argmin())
        if dist[k] < best:
            best = float(dist[k])
            if ahead[k]:
                scale = 1.0 - r[k] / centre[k]
                best_x, best_y = x + scale * float(w[0, k]), y + scale * float(w[1, k])
            else:
                edge = int(t[:, k].argmin())
                dx, dy = ((cl, sl), (cr, sr))[edge]
                best_x, best_y = x + best * dx, y + best * dy
    if not best <= max_range_mm:
        return math.inf, math.nan, math.nan
    return best, best_x, best_y


def noisy_range(range_mm: float, sigma_mm: float, rng: np.random.Generator) -> float:
    """``range_mm`` plus Gaussian noise of standard deviation ``sigma_mm`` drawn from ``rng``,
    clipped at 0. An inf range (no echo) stays inf and draws nothing."""
    if not math.isfinite(range_mm) or sigma_mm <= 0.0:
        return range_mm
    return max(0.0, range_mm + float(rng.normal(0.0, sigma_mm)))
