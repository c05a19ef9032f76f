"""Contact geometry (robot.contact): the body rectangle against segments and circles, exact at
one pose and swept along a tick's arc, checked against densely sampled outlines and motions."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from robot.contact import ContactModel, clearances, in_body
from robot.kinematics import arc_step
from robot.sonar import Obstacles

HL, HW = 120.0, 110.0  # the ideal and paper bodies: 240 by 220 mm
WHEELBASE_MM = 200.0
coord = st.floats(-600.0, 600.0, allow_nan=False)
half = st.floats(20.0, 300.0, allow_nan=False)


PER_EDGE = 400
"""Outline samples per edge of the body."""
ALONG = 300
"""Samples along a wall."""


def _outline(hl: float, hw: float, per_edge: int = PER_EDGE) -> np.ndarray:
    """Points (4 per_edge, 2) densely along the rectangle's outline."""
    t = np.linspace(-1.0, 1.0, per_edge)
    return np.vstack([np.column_stack((np.full_like(t, hl), t * hw)),
                      np.column_stack((np.full_like(t, -hl), t * hw)),
                      np.column_stack((t * hl, np.full_like(t, hw))),
                      np.column_stack((t * hl, np.full_like(t, -hw)))])


def _sampled_to_box(points: np.ndarray, hl: float, hw: float) -> float:
    """Distance from sampled points (P, 2) to the filled rectangle, by its sampled outline."""
    inside = (np.abs(points[:, 0]) <= hl) & (np.abs(points[:, 1]) <= hw)
    if inside.any():
        return 0.0
    outline = _outline(hl, hw)
    d = np.hypot(points[:, None, 0] - outline[None, :, 0], points[:, None, 1] - outline[None, :, 1])
    return float(d.min())


@settings(max_examples=60, deadline=None)
@given(half, half, coord, coord, coord, coord)
def test_a_segment_s_clearance_is_that_of_the_densely_sampled_body_and_wall(hl, hw, x0, y0, x1,
                                                                         y1):
    exact = float(clearances(np.array([[x0, y0, x1, y1]]), np.zeros((0, 3)), hl, hw)[0][0])
    t = np.linspace(0.0, 1.0, ALONG)[:, None]
    wall = np.array([x0, y0]) + t * np.array([x1 - x0, y1 - y0])
    sampled = _sampled_to_box(wall, hl, hw)
    tol = math.hypot(x1 - x0, y1 - y0) / (ALONG - 1) + 2.0 * max(hl, hw) / (PER_EDGE - 1) + 1e-9
    assert exact <= sampled + 1e-9  # the samples are points of both: never nearer than exact
    assert sampled <= exact + tol
    if sampled == 0.0:  # a sampled wall point lies in the body: they overlap
        assert exact == 0.0


@settings(max_examples=60, deadline=None)
@given(half, half, coord, coord, st.floats(1.0, 300.0))
def test_a_circle_s_clearance_is_that_of_the_densely_sampled_body(hl, hw, cx, cy, r):
    exact = float(clearances(np.zeros((0, 4)), np.array([[cx, cy, r]]), hl, hw)[1][0])
    centre_in = abs(cx) <= hl and abs(cy) <= hw
    outline = _outline(hl, hw)
    near = 0.0 if centre_in else float(np.hypot(outline[:, 0] - cx, outline[:, 1] - cy).min())
    sampled = max(near - r, 0.0)
    assert abs(exact - sampled) <= 2.0 * max(hl, hw) / (PER_EDGE - 1) + 1e-9
    if sampled == 0.0 and (centre_in or near < r - 1.0):
        assert exact == 0.0


def _obstacle(draw_kind: str, a: float, b: float, c: float, d: float, r: float) -> Obstacles:
    if draw_kind == "segment":
        return Obstacles.from_shapes(segments=[(a, b, c, d)])
    return Obstacles.from_shapes(circles=[(a, b, r)])


def _clearances_along(ob: Obstacles, poses: list[tuple[float, float, float]]) -> np.ndarray:
    """The clearance of the one obstacle of ``ob`` at each pose (P,): the obstacle put in
    each pose's body frame, one row a pose, in one call."""
    rows = [in_body(p, ob.segments, ob.circles) for p in poses]
    seg = np.vstack([r[0] for r in rows])
    circ = np.vstack([r[1] for r in rows])
    s, c = clearances(seg, circ, HL, HW)
    return s if len(s) else c


def _clearance(ob: Obstacles, pose: tuple[float, float, float]) -> float:
    seg, circ = in_body(pose, ob.segments, ob.circles)
    s, c = clearances(seg, circ, HL, HW)
    return float(min(s.min(initial=math.inf), c.min(initial=math.inf)))


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(("segment", "circle")), coord, coord, coord, coord,
       st.floats(1.0, 150.0), st.floats(-math.pi, math.pi), st.floats(-700.0, 700.0),
       st.floats(-2.5, 2.5))
def test_the_swept_first_touch_is_where_densely_sampled_motion_first_touches(
        kind, a, b, c, d, r, theta, travel_mm, turn_rad):
    ob = _obstacle(kind, a, b, c, d, r)
    assume(kind == "circle" or math.hypot(c - a, d - b) > 1.0)
    start = (0.0, 0.0, theta)
    assume(_clearance(ob, start) > 1.0)
    left = travel_mm - 0.5 * turn_rad * WHEELBASE_MM
    right = travel_mm + 0.5 * turn_rad * WHEELBASE_MM
    end = arc_step(start, left, right, WHEELBASE_MM)
    model = ContactModel(ob, HL, HW)
    stop, moved, contact = model.move(start, travel_mm, turn_rad, end)
    times = np.linspace(0.0, 1.0, 401)
    gaps = _clearances_along(ob, [arc_step(start, t * left, t * right, WHEELBASE_MM)
                                  for t in times])
    if contact is None:
        assert (gaps > 0.0).all()  # nothing touched: no sampled instant overlaps
        assert stop == end and moved == 1.0
        return
    f = contact.fraction
    at_touch = arc_step(start, f * left, f * right, WHEELBASE_MM)
    assert _clearance(ob, at_touch) <= 1e-6  # the body touches there ...
    assert (gaps[times < f - 1e-3] > 0.0).all()  # ... and nowhere before
    # the point of touch lies on the obstacle and on the body's outline at the touch
    p = np.array([[contact.x_mm, contact.y_mm]])
    if kind == "segment":
        on = _point_to_segment(p[0], ob.segments[0])
    else:
        on = abs(math.hypot(p[0, 0] - a, p[0, 1] - b) - r)
    assert on <= 1e-6
    local = in_body(at_touch, np.zeros((0, 4)), np.array([[p[0, 0], p[0, 1], 0.0]]))[1][0]
    assert max(abs(local[0]) - HL, abs(local[1]) - HW) >= -1e-6  # not inside the body
    assert abs(local[0]) <= HL + 1e-6 and abs(local[1]) <= HW + 1e-6  # not outside it
    # the body is stopped short of the touch, clear of the obstacle
    assert moved <= f + 1e-12 and _clearance(ob, stop) > 0.0


def _point_to_segment(p: np.ndarray, seg: np.ndarray) -> float:
    a, b = seg[0:2], seg[2:4]
    e = b - a
    u = float(np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0))
    return float(np.hypot(*(p - a - u * e)))


def _one_tick(ob: Obstacles, start, travel_mm: float, turn_rad: float):
    left = travel_mm - 0.5 * turn_rad * WHEELBASE_MM
    right = travel_mm + 0.5 * turn_rad * WHEELBASE_MM
    return ContactModel(ob, HL, HW).move(start, travel_mm, turn_rad,
                                         arc_step(start, left, right, WHEELBASE_MM))


def test_a_tick_longer_than_the_body_does_not_jump_a_thin_wall():
    wall = Obstacles.from_shapes(segments=[(400.0, -500.0, 400.0, 500.0)])
    stop, moved, contact = _one_tick(wall, (0.0, 0.0, 0.0), 1500.0, 0.0)  # ends past it
    assert contact is not None and abs(contact.x_mm - 400.0) < 1e-9
    assert 0.0 < 400.0 - (stop[0] + HL) < 0.01 and moved < 0.2


def test_a_small_pillar_beside_the_path_stops_the_body_at_its_edge_in_one_long_tick():
    pillar = Obstacles.from_shapes(circles=[(700.0, -100.0, 5.0)])  # 10 mm inside the half width
    stop, _, contact = _one_tick(pillar, (0.0, 0.0, 0.0), 1500.0, 0.0)
    assert contact is not None
    assert abs(contact.x_mm - 695.0) < 1e-6 and abs(contact.y_mm + 100.0) < 1e-6
    assert stop[0] + HL < 695.0


def test_a_spinning_corner_hits_a_pillar_it_sweeps_past_in_one_tick():
    # the front left corner (120, 110) at radius 162.8 mm; a 2 mm pillar on that circle at
    # 90 degrees: a 170 degree spin in one tick would end with the pillar outside the body
    rad = math.hypot(HL, HW)
    a0 = math.atan2(HW, HL)
    pillar = Obstacles.from_shapes(circles=[(rad * math.cos(a0 + 1.2), rad * math.sin(a0 + 1.2),
                                             2.0)])
    _, moved, contact = _one_tick(pillar, (0.0, 0.0, 0.0), 0.0, math.radians(170.0))
    assert contact is not None and 0.0 < moved < 1.2 / math.radians(170.0)
