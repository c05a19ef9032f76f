"""Fewer, longer reference lines: merge runs of small corners into single corners.

The visibility graph's shortest path bends around each grown obstacle in steps of at most
22.5 degrees (its round parts are polygons). A run of corners that turn the same way can be
replaced by one corner: the line of the leg before the run and the line of the leg after it,
extended, meet in a point outside the run. The extensions must still miss the grown
obstacles (``blocked``, which includes the rounding margin) and the merged corner may turn at
most ``max_turn_deg`` (the planner sets it so that the corner can be driven at the planned
speed within the deviation budget). Each extension lies along one original leg, so whether a
run can be merged does not depend on how its neighbours were merged; a dynamic programme
over the path then finds the fewest corners, and among those the shortest path. Merging
costs length: a 45 degree wrap of radius r drawn as one corner instead of an arc is
0.043 r longer, a 60 degree one 0.108 r (3 cm for the 28 cm of the default body and
clearance).

Before that, corners that turn by less than ``straight_deg`` are dropped where the straight
line past them is clear.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from robot.units import rad_to_deg
from workbench.planning.visibility import clear_segments

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry


def turn_deg(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Signed turn (degrees, counter-clockwise positive) of the path a -> b -> c at b."""
    h1 = math.atan2(b[1] - a[1], b[0] - a[0])
    h2 = math.atan2(c[1] - b[1], c[0] - b[0])
    return rad_to_deg((h2 - h1 + math.pi) % (2 * math.pi) - math.pi)


def line_intersection(p: np.ndarray, d: np.ndarray, q: np.ndarray, e: np.ndarray
                      ) -> np.ndarray | None:
    """Where the line p + s d meets q + t e, or None for (nearly) parallel lines."""
    den = d[0] * e[1] - d[1] * e[0]
    if abs(den) < 1e-9 * math.hypot(*d) * math.hypot(*e):
        return None
    w = q - p
    s = (w[0] * e[1] - w[1] * e[0]) / den
    return p + s * d


def drop_straight(path: np.ndarray, blocked: BaseGeometry, straight_deg: float = 0.5
                  ) -> np.ndarray:
    """The path without corners that turn by less than ``straight_deg`` where the straight
    line past them misses ``blocked``."""
    out = [path[0]]
    for i in range(1, len(path) - 1):
        if (abs(turn_deg(out[-1], path[i], path[i + 1])) < straight_deg
                and clear_segments(blocked, out[-1][None], path[i + 1][None])[0]):
            continue
        out.append(path[i])
    out.append(path[-1])
    return np.array(out)


def _merged_corner(path: np.ndarray, i: int, j: int) -> np.ndarray | None:
    """The corner replacing corners i..j: the line of leg (i-1, i) meets that of leg
    (j, j+1); None unless it lies ahead of the first and behind the second."""
    d = path[i] - path[i - 1]
    e = path[j + 1] - path[j]
    x = line_intersection(path[i - 1], d, path[j], e)
    if x is None or np.dot(x - path[i - 1], d) <= 0.0 or np.dot(path[j + 1] - x, e) <= 0.0:
        return None
    return x


def _runs(path: np.ndarray, turns: list[float], max_turn_deg: float
          ) -> list[tuple[int, int, np.ndarray]]:
    """Every run i..j (1 <= i < j <= n - 2) of same-way corners whose total turn is within
    ``max_turn_deg``, with its merged corner."""
    out = []
    n = len(path)
    for i in range(1, n - 1):
        total = turns[i]
        for j in range(i + 1, n - 1):
            if math.copysign(1.0, turns[j]) != math.copysign(1.0, turns[i]):
                break
            total += turns[j]
            if abs(total) > max_turn_deg:
                break
            x = _merged_corner(path, i, j)
            if x is not None:
                out.append((i, j, x))
    return out


def simplify(path: np.ndarray, blocked: BaseGeometry, max_turn_deg: float = 45.0,
             straight_deg: float = 0.5) -> np.ndarray:
    """The path (k, 2) in mm with runs of same-way corners merged where the merged legs miss
    ``blocked`` (a prepared geometry) and the merged corner turns at most ``max_turn_deg``:
    the fewest corners, then the shortest."""
    path = drop_straight(path, blocked, straight_deg)
    n = len(path)
    if n <= 3:
        return path
    turns = [0.0] + [turn_deg(path[i - 1], path[i], path[i + 1]) for i in range(1, n - 1)]
    runs = _runs(path, turns, max_turn_deg)
    if runs:
        # the legs before and after the run are clear already: test their extensions
        a = np.array([path[i] for i, _, _ in runs] + [x for _, _, x in runs])
        b = np.array([x for _, _, x in runs] + [path[j] for _, j, _ in runs])
        ok = clear_segments(blocked, a, b)
        ok = ok[:len(runs)] & ok[len(runs):]
        runs = [r for r, good in zip(runs, ok, strict=True) if good]
    # best[k]: (corners, length) covering corners 1..k; choice[k]: (first corner of the last
    # run, its corner point)
    best: list[tuple[float, float]] = [(0.0, 0.0)] + [(math.inf, math.inf)] * (n - 2)
    choice: list[tuple[int, np.ndarray]] = [(0, path[0])] * (n - 1)
    by_end: dict[int, list[tuple[int, np.ndarray]]] = {}
    for i, j, x in runs:
        by_end.setdefault(j, []).append((i, x))
    for k in range(1, n - 1):
        options = [(k, path[k]), *by_end.get(k, [])]
        for i, x in options:
            extra = (np.hypot(*(x - path[i - 1])) + np.hypot(*(path[k + 1] - x))
                     - sum(np.hypot(*(path[m + 1] - path[m])) for m in range(i - 1, k + 1)))
            cand = (best[i - 1][0] + 1.0, best[i - 1][1] + float(extra))
            if cand < best[k]:
                best[k] = cand
                choice[k] = (i, x)
    corners = []
    k = n - 2
    while k >= 1:
        i, x = choice[k]
        corners.append(x)
        k = i - 1
    return np.array([path[0], *corners[::-1], path[-1]])
