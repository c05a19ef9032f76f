"""A ring of sonars: several sensors, each with its own mounting pose and cone, read in one
vectorised pass, and the rule of which of them the robot heeds.

``cast_cones`` is ``robot.sonar.cast_cone`` for K sensors at once: the same exact cone
(the nearest point of any obstacle inside each wedge), computed as (K, obstacles) arrays,
so that reading three sonars twice a period costs about what one reading did (the cost of
a reading is numpy's per-call overhead, not arithmetic; docs/layout.md).

``heeded`` says which sonars look where the robot is going: the path tracker only ever
drives forward, so those whose axis lies within :data:`HEED_HALF_ANGLE_DEG` of the heading.
The paper's single forward sonar is always heeded.

This module imports nothing from the other packages.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robot.profile import SonarMount
    from robot.sonar import Obstacles

HEED_HALF_ANGLE_DEG = 45.0
"""A sonar whose axis is at most this far from the direction of travel guards the way."""


def heeded(mounts: Sequence[SonarMount]) -> tuple[int, ...]:
    """Indexes of the sonars the stop rule uses while the robot drives forward: those whose
    axis lies within :data:`HEED_HALF_ANGLE_DEG` of the heading (all of them if none does)."""
    out = tuple(i for i, m in enumerate(mounts)
                if abs(math.remainder(m.heading_deg, 360.0)) <= HEED_HALF_ANGLE_DEG)
    return out or tuple(range(len(mounts)))


@lru_cache(maxsize=16)
def _signs(k: int) -> tuple[np.ndarray, np.ndarray]:
    """Masks (3K,) that turn cos and sin of the angles [left edges, right edges, axes] of K
    wedges into their inward normals: n = (s m1 + c m2, -c m1 + s m2)."""
    m1 = np.concatenate((np.ones(k), -np.ones(k), np.zeros(k)))
    m2 = np.concatenate((np.zeros(k), np.zeros(k), np.ones(k)))
    m1.setflags(write=False)
    m2.setflags(write=False)
    return m1, m2


def cast_cones(obstacles: Obstacles, x_mm: np.ndarray, y_mm: np.ndarray,
               heading_rad: np.ndarray, half_angle_rad: np.ndarray, max_range_mm: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact cone of each of K sensors: sensor positions, headings and half angles are
    (K,) arrays (mm, rad; half angles in [0, 90) degrees); returns (K,) arrays ``range_mm``
    (inf: no echo within ``max_range_mm``), ``echo_x_mm``, ``echo_y_mm`` (NaN without an
    echo). Each row equals ``robot.sonar.cast_cone`` for that sensor; the cost is about that
    of one such call, whatever K (a few dozen numpy operations on (3K, obstacles) arrays)."""
    x = np.asarray(x_mm, dtype=np.float64)
    y = np.asarray(y_mm, dtype=np.float64)
    head = np.asarray(heading_rad, dtype=np.float64)
    half = np.asarray(half_angle_rad, dtype=np.float64)
    if half.min() < 0.0 or half.max() >= math.pi / 2:
        raise ValueError("the cone's half angle must be in [0, 90) degrees")
    k = len(x)
    angles = np.concatenate((head + half, head - half, head))  # left, right edges, axes
    cos, sin = np.cos(angles), np.sin(angles)
    m1, m2 = _signs(k)
    # inside wedge w: n . (q - p) >= 0 for its three inward normals (right of the left
    # edge, left of the right edge, ahead of the sensor); rows [left | right | axis] x K
    normals = np.empty((3 * k, 2))
    normals[:, 0] = sin * m1 + cos * m2
    normals[:, 1] = sin * m2 - cos * m1
    px, py = np.tile(x, 3), np.tile(y, 3)
    offsets = normals[:, 0] * px + normals[:, 1] * py
    best = np.full(k, np.inf)
    ex, ey = np.full(k, np.nan), np.full(k, np.nan)
    if len(obstacles.segments):
        best, ex, ey = _segments(obstacles, normals, offsets, x, y)
    if len(obstacles.circles):
        dist, cx, cy = _circles(obstacles, normals, x, y, cos[: 2 * k], sin[: 2 * k])
        nearer = dist < best
        best = np.where(nearer, dist, best)
        ex = np.where(nearer, cx, ex)
        ey = np.where(nearer, cy, ey)
    far = ~(best <= max_range_mm)
    best[far] = np.inf
    ex[far] = np.nan
    ey[far] = np.nan
    return best, ex, ey


def _segments(obstacles: Obstacles, normals: np.ndarray, offsets: np.ndarray,
              x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K,) distance to the nearest point of any segment inside each wedge, and that point."""
    k = len(x)
    starts, edges = obstacles._starts, obstacles._edges  # (2, N) each
    f0 = normals @ starts
    f0 -= offsets[:, None]
    f1 = normals @ edges  # (3K, N): along segment q(u) = a + u e each is f0 + u f1 >= 0
    bound = np.divide(-f0, f1, out=np.zeros_like(f0), where=f1 != 0.0)
    lo = np.where(f1 > 0.0, bound, 0.0).reshape(3, k, -1).max(axis=0)
    hi = np.where(f1 < 0.0, bound, 1.0).reshape(3, k, -1).min(axis=0)
    np.maximum(lo, 0.0, out=lo)
    np.minimum(hi, 1.0, out=hi)
    shut = ((f1 == 0.0) & (f0 < -1e-9)).reshape(3, k, -1).any(axis=0) | (lo > hi + 1e-12)
    wx = starts[0] - x[:, None]  # (K, N) from each sensor to each start
    wy = starts[1] - y[:, None]
    u = -(wx * edges[0] + wy * edges[1])
    u *= obstacles._inv_len2
    np.clip(u, lo, np.maximum(lo, hi), out=u)
    qx = wx + u * edges[0]
    qy = wy + u * edges[1]
    dist = np.hypot(qx, qy)
    dist[shut] = np.inf
    j = dist.argmin(axis=1)
    rows = np.arange(k)
    return dist[rows, j], x + qx[rows, j], y + qy[rows, j]


def _circles(obstacles: Obstacles, normals: np.ndarray, x: np.ndarray, y: np.ndarray,
             edge_cos: np.ndarray, edge_sin: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K,) distance to the nearest circle inside each wedge, and its point (x, y)."""
    k = len(x)
    cir = obstacles.circles
    r = cir[:, 2]
    wx = cir[:, 0] - x[:, None]  # (K, M) from each sensor to each centre
    wy = cir[:, 1] - y[:, None]
    centre = np.hypot(wx, wy)
    n3x, n3y = normals[:, 0].reshape(3, k, 1), normals[:, 1].reshape(3, k, 1)
    ahead = ((n3x * wx + n3y * wy) >= 0.0).all(axis=0)  # (K, M)
    # nearest along the line to the centre when the centre is in the wedge; otherwise
    # where an edge of the wedge enters the circle: t = b - sqrt(b^2 - (|w|^2 - r^2))
    ec, es = edge_cos.reshape(2, k, 1), edge_sin.reshape(2, k, 1)
    b = ec * wx + es * wy  # (2 edges, K, M)
    disc = b * b - (centre * centre - r * r)
    miss = (disc < 0.0) | (b <= 0.0)
    disc[miss] = 0.0
    t = b - np.sqrt(disc)
    t[miss] = np.inf
    edge = t.argmin(axis=0)  # (K, M)
    t_min = t.min(axis=0)
    inside = centre <= r
    dist = np.where(ahead, centre - r, t_min)
    dist[inside] = 0.0
    j = dist.argmin(axis=1)
    rows = np.arange(k)
    d, c, e = dist[rows, j], centre[rows, j], edge[rows, j]
    with np.errstate(invalid="ignore", divide="ignore"):  # no circle in a wedge: inf, unused
        scale = np.where(c > 0.0, d / c, 0.0)
        on_line = ahead[rows, j] | inside[rows, j]
        px = np.where(on_line, x + scale * wx[rows, j], x + d * ec[e, rows, 0])
        py = np.where(on_line, y + scale * wy[rows, j], y + d * es[e, rows, 0])
    return d, px, py
