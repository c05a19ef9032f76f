"""Contact between the simulated body and the workspace: exact geometry, swept between ticks.

The body is the profile's rectangle, ``body_length_mm`` by ``body_width_mm``, centred on the
wheel axle; the workspace is an ``robot.sonar.Obstacles`` (segments and circles, mm). Two
pure functions do the geometry, both vectorised over obstacles:

- :func:`clearances`: the exact distance from the body at one pose to every obstacle (0 when
  they touch or overlap), and where they overlap.
- :func:`first_contact`: the first point of the motion of one control period at which the
  body touches an obstacle. Within a period the plant moves the body along one exact
  circular arc (``robot.kinematics.arc_step``), so the motion is a rotation about a fixed
  centre (or a translation). Contact begins where a corner of the body reaches an
  obstacle's edge or circle, or where an end of a segment, or a circle, reaches an edge of
  the body. With ``u = tan(theta / 2)`` (theta the heading change so far) each of these is a
  quadratic equation in ``s = u / tan(phi / 2)`` (``s`` runs from 0 to 1 over the period,
  phi its whole turn), solved in closed form: a thin wall or a small pillar cannot slip
  between two ticks, however fast the robot.

:class:`ContactModel` is the plant's part: it keeps a lower bound on the body's clearance and
checks exactly only when a period's motion could use it up (no obstacle can be reached
farther away than a body point can move in a period: the centre's travel plus the turn
times the body's circumradius), so a robot in open space pays almost nothing.

This module imports nothing from the other packages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robot.frames import Pose, compose
from robot.units import mm_to_cm

if TYPE_CHECKING:
    from robot.sonar import Obstacles

__all__ = ["Contact", "ContactModel", "SweptContact", "clearances", "first_contact"]

_SPAN_TOL_MM = 1e-9
"""A touch this close beyond the end of an edge still counts (the corner itself)."""
GAP_MM = 1e-3
"""After a contact the body is put back this far along its motion from the touch, so that it
rests clear of the obstacle (the recorded point is the touch itself)."""


# ---------------------------------------------------------------------- the body


def _corners(hl: float, hw: float) -> np.ndarray:
    """The body's corners (4, 2), body frame, counter-clockwise from the front left."""
    return np.array(((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)))


# Edges of the body: outward normal (4, 2); the offset of each edge is hl or hw (column 2:
# 0 = half length, 1 = half width), its extent along the edge the other half size.
_EDGE_NORMALS = np.array(((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)))
_EDGE_ALONG = np.array(((0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)))


def _edge_offsets(hl: float, hw: float) -> tuple[np.ndarray, np.ndarray]:
    """(offset (4,), half extent (4,)) of the body's edges front, left, back, right."""
    return np.array((hl, hw, hl, hw)), np.array((hw, hl, hw, hl))


# ---------------------------------------------------------------------- frames


def _into(pose: Pose, xy: np.ndarray) -> np.ndarray:
    """Points (..., 2) of the parent frame, in the frame at ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = xy[..., 0] - pose[0], xy[..., 1] - pose[1]
    return np.stack((c * dx + s * dy, -s * dx + c * dy), axis=-1)


def in_body(pose: Pose, segments: np.ndarray, circles: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Segments (N, 4) and circles (M, 3) of the reference frame, expressed in the body frame
    of a robot at ``pose`` (mm, rad)."""
    seg = np.concatenate((_into(pose, segments[:, 0:2]), _into(pose, segments[:, 2:4])),
                         axis=1) if len(segments) else segments
    cir = np.column_stack((_into(pose, circles[:, 0:2]), circles[:, 2])) if len(
        circles) else circles
    return seg, cir


# ---------------------------------------------------------------------- static clearance


def _box_distance(x: np.ndarray, y: np.ndarray, hl: float, hw: float) -> np.ndarray:
    """Distance (mm) from body-frame points to the body's rectangle (0 inside)."""
    return np.hypot(np.maximum(np.abs(x) - hl, 0.0), np.maximum(np.abs(y) - hw, 0.0))


def _point_segment_distance(px: np.ndarray, py: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance (P, N) from points (P,) to segments (N, 4)."""
    ax, ay = seg[:, 0], seg[:, 1]
    ex, ey = seg[:, 2] - ax, seg[:, 3] - ay
    len2 = ex * ex + ey * ey
    wx, wy = px[:, None] - ax, py[:, None] - ay
    inv = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 1e-12)  # a point
    u = np.clip((wx * ex + wy * ey) * inv, 0.0, 1.0)
    return np.hypot(wx - u * ex, wy - u * ey)


def _clip_to_box(seg: np.ndarray, hl: float, hw: float) -> tuple[np.ndarray, np.ndarray]:
    """Liang-Barsky: for segments (N, 4) in the body frame, (enters, t) where ``enters``
    says the segment has a point in the closed rectangle and ``t`` is the parameter of the
    first such point along it."""
    x0, y0 = seg[:, 0], seg[:, 1]
    dx, dy = seg[:, 2] - x0, seg[:, 3] - y0
    lo = np.zeros(len(seg))
    hi = np.ones(len(seg))
    ok = np.ones(len(seg), dtype=bool)
    for p0, dp, half in ((x0, dx, hl), (y0, dy, hw)):
        still = dp == 0.0
        ok &= ~still | (np.abs(p0) <= half)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1 = (-half - p0) / dp
            t2 = (half - p0) / dp
        moving = ~still
        lo = np.where(moving, np.maximum(lo, np.minimum(t1, t2)), lo)
        hi = np.where(moving, np.minimum(hi, np.maximum(t1, t2)), hi)
    return ok & (lo <= hi), lo


def clearances(seg_body: np.ndarray, circ_body: np.ndarray, hl: float, hw: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Exact distances (mm) from the body's rectangle (half length ``hl``, half width ``hw``)
    to obstacles given in the body frame: segments (N, 4) and circles (M, 3). Returns
    ``(seg_mm (N,), circ_mm (M,))``, 0 where an obstacle touches or overlaps the body."""
    seg_d = np.zeros(len(seg_body))
    if len(seg_body):
        inside, _ = _clip_to_box(seg_body, hl, hw)
        corners = _corners(hl, hw)
        ends = np.minimum(_box_distance(seg_body[:, 0], seg_body[:, 1], hl, hw),
                          _box_distance(seg_body[:, 2], seg_body[:, 3], hl, hw))
        seg_d = np.minimum(ends, _point_segment_distance(corners[:, 0], corners[:, 1],
                                                         seg_body).min(axis=0))
        seg_d[inside] = 0.0
    circ_d = np.zeros(len(circ_body))
    if len(circ_body):
        cx, cy, r = circ_body[:, 0], circ_body[:, 1], circ_body[:, 2]
        circ_d = np.maximum(_box_distance(cx, cy, hl, hw) - r, 0.0)
    return seg_d, circ_d


# ---------------------------------------------------------------------- swept contact


def _first_root(a2: np.ndarray, a1: np.ndarray, a0: np.ndarray) -> np.ndarray:
    """Both real roots (2, ...) of ``a2 s^2 + a1 s + a0`` that lie in [0, 1], inf elsewhere
    (the numerically stable form: no cancellation when a2 is small or zero)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = a1 * a1 - 4.0 * a2 * a0
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        q = -0.5 * (a1 + np.copysign(sq, a1))
        roots = np.stack((q / a2, a0 / q))
    ok = (roots >= 0.0) & (roots <= 1.0)  # NaN is neither
    return np.where(ok, roots, np.inf)


@dataclass(frozen=True, slots=True)
class SweptContact:
    """Where a motion first touches an obstacle: ``s`` in [0, 1] along it (the pose there is
    :meth:`Motion.pose`), the obstacle (``kind`` "segment" or "circle", ``index`` into
    that kind's rows) and the point of touch (mm, the frame the motion starts in)."""

    s: float
    kind: str
    index: int
    x_mm: float
    y_mm: float


@dataclass(frozen=True, slots=True)
class Motion:
    """One period's motion along a circular arc, in the body frame at its start: the centre
    travels ``travel_mm`` (signed arc length) and turns by ``turn_rad``. Its parameter ``s``
    in [0, 1] is ``tan(theta / 2) / tan(turn / 2)`` (theta the turn so far), which is the
    fraction of the arc's length for a translation; ``u_scale`` = tan(turn / 2) and
    ``d_scale`` = (travel / turn) tan(turn / 2) (-> travel / 2 for a straight line)."""

    travel_mm: float
    turn_rad: float
    u_scale: float
    d_scale: float

    @classmethod
    def of(cls, travel_mm: float, turn_rad: float) -> Motion:
        """The motion of a centre travel and a turn (mm, rad; |turn| < pi)."""
        half = 0.5 * turn_rad
        u = math.tan(half)
        d = travel_mm * 0.5 * (1.0 + half * half / 3.0) if abs(half) < 1e-6 else (
            travel_mm * u / turn_rad)
        return cls(travel_mm, turn_rad, u, d)

    def pose(self, s: float) -> Pose:
        """The body's pose at ``s`` in the frame the motion starts in."""
        u = self.u_scale * s
        k = 1.0 + u * u
        return (2.0 * self.d_scale * s / k, 2.0 * self.d_scale * self.u_scale * s * s / k,
                2.0 * math.atan(u))

    def fraction(self, s: float) -> float:
        """The fraction of the period's time (constant wheel speeds) at which ``s`` is
        reached."""
        if abs(self.u_scale) < 1e-12:
            return s
        return math.atan(self.u_scale * s) / math.atan(self.u_scale)


def _trig(motion: Motion, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                    np.ndarray]:
    """cos and sin of the turn, and the translation (x, y), at the parameters ``s`` (any
    shape; inf is taken as 0)."""
    s = np.where(np.isfinite(s), s, 0.0)
    u = motion.u_scale * s
    k = 1.0 + u * u
    dk = 2.0 * motion.d_scale * s / k
    return (1.0 - u * u) / k, 2.0 * u / k, dk, dk * u


def _corners_on_lines(motion: Motion, corners: np.ndarray, seg: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Corners (4, 2) reaching segments (K, 4): (s (K,), point (K, 2)), inf where none."""
    U, D = motion.u_scale, motion.d_scale
    q0 = seg[:, 0:2]
    e = seg[:, 2:4] - q0
    length = np.hypot(e[:, 0], e[:, 1])
    good = length > 0.0
    e = e / np.where(good, length, 1.0)[:, None]
    nx, ny = -e[:, 1], e[:, 0]
    h = nx * q0[:, 0] + ny * q0[:, 1]
    bx, by = corners[:, 0:1], corners[:, 1:2]
    p = bx * nx + by * ny
    q = bx * ny - by * nx
    a2 = U * U * (-p - h) + 2.0 * ny * D * U
    a1 = 2.0 * q * U + 2.0 * nx * D
    a0 = p - h
    roots = _first_root(a2, a1, a0)  # (2, 4, K)
    c, s_, tx, ty = _trig(motion, roots)
    px = c * bx - s_ * by + tx
    py = s_ * bx + c * by + ty
    along = (px - q0[:, 0]) * e[:, 0] + (py - q0[:, 1]) * e[:, 1]
    ok = (along >= -_SPAN_TOL_MM) & (along <= length + _SPAN_TOL_MM) & good
    roots = np.where(ok, roots, np.inf).reshape(-1, len(seg))
    k = roots.argmin(axis=0)
    cols = np.arange(len(seg))
    return roots[k, cols], np.column_stack((px.reshape(-1, len(seg))[k, cols],
                                            py.reshape(-1, len(seg))[k, cols]))


def _points_on_edges(motion: Motion, pts: np.ndarray, grow: np.ndarray, hl: float, hw: float
                     ) -> np.ndarray:
    """Points (P, 2) of the start frame reaching the body's edges pushed out by ``grow``
    (P,): the first s (P,), inf where none."""
    U, D = motion.u_scale, motion.d_scale
    offsets, extents = _edge_offsets(hl, hw)
    nx, ny = _EDGE_NORMALS[:, 0:1], _EDGE_NORMALS[:, 1:2]  # (4, 1)
    qx, qy = pts[:, 0], pts[:, 1]
    big_p = nx * qx + ny * qy  # (4, P)
    big_q = nx * qy - ny * qx
    h = offsets[:, None] + grow
    a2 = U * U * (-big_p - h) + 2.0 * ny * D * U
    a1 = 2.0 * big_q * U - 2.0 * nx * D
    a0 = big_p - h
    roots = _first_root(a2, a1, a0)  # (2, 4, P)
    c, s_, tx, ty = _trig(motion, roots)
    dx, dy = qx - tx, qy - ty
    bx, by = c * dx + s_ * dy, -s_ * dx + c * dy  # the point in the moving body frame
    along = bx * _EDGE_ALONG[:, 0:1] + by * _EDGE_ALONG[:, 1:2]
    ok = np.abs(along) <= extents[:, None] + _SPAN_TOL_MM
    return np.where(ok, roots, np.inf).reshape(-1, len(pts)).min(axis=0)


def _corners_into_circles(motion: Motion, corners: np.ndarray, circ: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Corners (4, 2) entering circles (J, 3): (s (J,), point (J, 2)), inf where none."""
    U, D = motion.u_scale, motion.d_scale
    mx, my, r = circ[:, 0], circ[:, 1], circ[:, 2]
    bx, by = corners[:, 0:1], corners[:, 1:2]
    a2 = U * U * ((bx + mx) ** 2 + (by + my) ** 2 - r * r) + 4.0 * D * D - 4.0 * D * U * (
        by + my)
    a1 = 4.0 * D * (bx - mx) - 4.0 * U * (bx * my - by * mx)
    a0 = (bx - mx) ** 2 + (by - my) ** 2 - r * r
    roots = _first_root(a2, a1, a0).reshape(-1, len(circ))  # (8, J)
    k = roots.argmin(axis=0)
    cols = np.arange(len(circ))
    best = roots[k, cols]
    c, s_, tx, ty = _trig(motion, best)
    b = np.tile(corners, (2, 1))[k]
    return best, np.column_stack((c * b[:, 0] - s_ * b[:, 1] + tx,
                                  s_ * b[:, 0] + c * b[:, 1] + ty))


def first_contact(motion: Motion, seg: np.ndarray, circ: np.ndarray, hl: float, hw: float
                  ) -> SweptContact | None:
    """The first touch of the body (half sizes ``hl``, ``hw``, mm) moving by ``motion``
    with segments (K, 4) or circles (J, 3), all in the body frame at the motion's start;
    None when it touches nothing. The body must start clear of them (distance > 0)."""
    corners = _corners(hl, hw)
    found: list[tuple[float, str, int, np.ndarray]] = []
    k_seg, k_circ = len(seg), len(circ)
    if k_seg:
        s_a, p_a = _corners_on_lines(motion, corners, seg)
        ends = np.concatenate((seg[:, 0:2], seg[:, 2:4]))
        s_b = _points_on_edges(motion, ends, np.zeros(2 * k_seg), hl, hw)
        k, j = int(s_a.argmin()), int(s_b.argmin())
        found += [(float(s_a[k]), "segment", k, p_a[k]),
                  (float(s_b[j]), "segment", j % k_seg, ends[j])]
    if k_circ:
        s_c, p_c = _corners_into_circles(motion, corners, circ)
        s_d = _points_on_edges(motion, circ[:, 0:2], circ[:, 2], hl, hw)
        k, j = int(s_c.argmin()), int(s_d.argmin())
        found.append((float(s_c[k]), "circle", k, p_c[k]))
        if math.isfinite(float(s_d[j])):  # the circle's point nearest the body's edge
            pose = motion.pose(float(s_d[j]))
            local = np.clip(_into(pose, circ[j:j + 1, 0:2])[0], (-hl, -hw), (hl, hw))
            found.append((float(s_d[j]), "circle", j,
                          np.array(compose(pose, (float(local[0]), float(local[1]), 0.0))[:2])))
    hits = [f for f in found if math.isfinite(f[0])]
    if not hits:
        return None
    s, kind, index, xy = min(hits, key=lambda f: f[0])
    return SweptContact(s, kind, index, float(xy[0]), float(xy[1]))


# ---------------------------------------------------------------------- the plant's part


@dataclass(frozen=True, slots=True)
class Contact:
    """The body touched an obstacle: which one (``name``, e.g. ``item 3 (circle)``), where in
    the robot's reference frame (``x_mm``, ``y_mm``) and in the layout's (``layout_x_mm``,
    ``layout_y_mm``), and when: ``fraction`` of the period the body moved before it touched,
    ``time_s`` on the robot's clock (NaN until the robot, ``robot.sim``, dates it)."""

    name: str
    x_mm: float
    y_mm: float
    layout_x_mm: float
    layout_y_mm: float
    fraction: float = 0.0
    time_s: float = math.nan

    @property
    def message(self) -> str:
        """The robot's ERROR message: what it hit and where (cm, the layout's frame)."""
        return (f"collision: the body hit {self.name} at ({mm_to_cm(self.layout_x_mm):.1f}, "
                f"{mm_to_cm(self.layout_y_mm):.1f}) cm in the layout's frame")


class ContactModel:
    """The body against the obstacles, for the plant: :meth:`move` stops a period's motion
    where the body first touches something.

    ``half_length_mm``, ``half_width_mm``: the body's rectangle about the axle centre.
    ``free_mm`` is a lower bound on the body's clearance now: a period whose motion moves no
    body point farther than it needs no exact check.
    """

    def __init__(self, obstacles: Obstacles, half_length_mm: float, half_width_mm: float
                 ) -> None:
        self.obstacles = obstacles
        self.hl = half_length_mm
        self.hw = half_width_mm
        self.reach_mm = math.hypot(half_length_mm, half_width_mm)
        self.free_mm = 0.0
        self.checks = 0  # exact checks made (for benchmarks)

    def move(self, start: Pose, travel_mm: float, turn_rad: float, end: Pose
             ) -> tuple[Pose, float, Contact | None]:
        """The pose the body reaches when it tries to move from ``start`` by ``travel_mm``
        and ``turn_rad`` (to ``end`` unhindered), the fraction of the period it moved, and
        the contact if it touched something (it then stops :data:`GAP_MM` short of it, or
        where it started when that is nearer)."""
        sweep = abs(travel_mm) + abs(turn_rad) * self.reach_mm
        if sweep == 0.0:
            return end, 1.0, None
        if sweep < self.free_mm:
            self.free_mm -= sweep
            return end, 1.0, None
        self.checks += 1
        ob = self.obstacles
        seg, circ = in_body(start, ob.segments, ob.circles)
        seg_d, circ_d = clearances(seg, circ, self.hl, self.hw)
        # An obstacle the body already overlaps (it was put down on it, or the obstacle was
        # drawn over it) does not hold it back until the body is clear of it; meanwhile every
        # period is checked.
        seg_d[seg_d <= 0.0] = math.inf
        circ_d[circ_d <= 0.0] = math.inf
        overlapping = not (np.isfinite(seg_d).all() and np.isfinite(circ_d).all())
        near = min(float(seg_d.min(initial=math.inf)), float(circ_d.min(initial=math.inf)))
        if sweep < near:
            self.free_mm = 0.0 if overlapping else near - sweep
            return end, 1.0, None
        motion = Motion.of(travel_mm, turn_rad)
        limit = sweep * (1.0 + 1e-9) + 1e-9
        pick_s, pick_c = seg_d <= limit, circ_d <= limit
        hit = first_contact(motion, seg[pick_s], circ[pick_c], self.hl, self.hw)
        if hit is None:
            self.free_mm = 0.0 if overlapping else near - sweep
            return end, 1.0, None
        index = int(np.flatnonzero(pick_s if hit.kind == "segment" else pick_c)[hit.index])
        self.free_mm = 0.0
        back = max(0.0, hit.s - GAP_MM / sweep)
        stop = compose(start, motion.pose(back))
        if back > 0.0 and self._touches(stop, hit.kind, index):  # round-off, grazing
            back, stop = 0.0, start
        contact = self._contact(start, hit.kind, index, np.array((hit.x_mm, hit.y_mm)),
                                motion.fraction(hit.s))
        return stop, motion.fraction(back), contact

    def _touches(self, pose: Pose, kind: str, index: int) -> bool:
        """The body at ``pose`` touches obstacle ``index`` of ``kind``."""
        ob = self.obstacles
        one = slice(index, index + 1)
        seg, circ = in_body(pose, ob.segments[one] if kind == "segment" else ob.segments[:0],
                            ob.circles[one] if kind == "circle" else ob.circles[:0])
        seg_d, circ_d = clearances(seg, circ, self.hl, self.hw)
        return bool((seg_d <= 0.0).any() or (circ_d <= 0.0).any())

    def _contact(self, start: Pose, kind: str, index: int, touch_body: np.ndarray,
                 fraction: float) -> Contact:
        x, y, _ = compose(start, (float(touch_body[0]), float(touch_body[1]), 0.0))
        lx, ly, _ = compose(self.obstacles.layout_pose, (x, y, 0.0))
        return Contact(self.obstacles.name_of(kind, index), float(x), float(y), float(lx),
                       float(ly), float(fraction))
