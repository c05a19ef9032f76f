"""The exact sonar cone (``cast_cone``): hand-computed ranges, what the fan of rays misses,
and a brute-force check against densely sampled obstacle outlines."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.sonar import Obstacles, cast_beam, cast_cone

HALF = math.radians(12.0)
MAX = 3000.0


def cone(obs: Obstacles, x: float = 0.0, y: float = 0.0, heading_deg: float = 0.0,
         half: float = HALF, max_range: float = MAX) -> tuple[float, float, float]:
    return cast_cone(obs, x, y, math.radians(heading_deg), half, max_range)


def test_a_wall_across_the_axis_reads_its_distance_straight_ahead():
    assert cone(Obstacles.from_shapes(segments=[(1000, -500, 1000, 500)])) == (1000.0, 1000.0,
                                                                                0.0)


def test_a_pillar_between_the_rays_of_the_fan_is_seen_by_the_cone():
    # 4 cm across at 1.5 m, 2 degrees off the axis: between the 7-ray fan's rays (4 deg apart)
    cy = 1500.0 * math.tan(math.radians(2.0))
    pillar = Obstacles.from_shapes(circles=[(1500.0, cy, 20.0)])
    assert math.isinf(cast_beam(pillar, 0.0, 0.0, 0.0, HALF, MAX, 7)[0])
    rng, ex, ey = cone(pillar)
    assert rng == pytest.approx(math.hypot(1500.0, cy) - 20.0)
    assert math.hypot(ex - 1500.0, ey - cy) == pytest.approx(20.0)


def test_an_oblique_wall_is_nearest_at_the_edge_of_the_cone_as_for_the_fan():
    wall = Obstacles.from_shapes(segments=[(1000, -1000, 2000, 1000)])
    assert cone(wall, max_range=5000.0) == pytest.approx(
        cast_beam(wall, 0.0, 0.0, 0.0, HALF, 5000.0, 7))


def test_the_near_end_of_a_short_segment_inside_the_cone_is_its_echo():
    stub = Obstacles.from_shapes(segments=[(800, 50, 1200, 60)])
    rng, ex, ey = cone(stub)
    assert (ex, ey) == pytest.approx((800.0, 50.0))
    assert rng == pytest.approx(math.hypot(800.0, 50.0))


def test_a_pillar_just_outside_the_cone_and_one_behind_are_not_seen():
    edge = math.radians(12.5)
    outside = Obstacles.from_shapes(circles=[(1000 * math.cos(edge) + 0.0,
                                              1000 * math.sin(edge) + 8.0, 1.0)])
    assert math.isinf(cone(outside)[0])
    behind = Obstacles.from_shapes(circles=[(-500, 0, 100)], segments=[(-100, -50, -100, 50)])
    assert cone(behind) == (math.inf, *cone(behind)[1:])
    assert math.isnan(cone(behind)[1])


def test_a_circle_crossing_the_edge_of_the_cone_is_nearest_where_the_edge_enters_it():
    # centre outside the cone, rim inside: the nearest point in the cone lies on its edge
    c = (1000.0, 1000.0 * math.tan(math.radians(14.0)))
    rng, ex, ey = cone(Obstacles.from_shapes(circles=[(*c, 50.0)]))
    assert math.isfinite(rng)
    assert math.degrees(math.atan2(ey, ex)) == pytest.approx(12.0)
    assert math.hypot(ex - c[0], ey - c[1]) == pytest.approx(50.0)


def test_inside_a_circle_reads_zero_and_beyond_the_range_reads_inf():
    assert cone(Obstacles.from_shapes(circles=[(0, 0, 10)]), x=3.0) == (0.0, 3.0, 0.0)
    far = Obstacles.from_shapes(segments=[(3000.001, -10, 3000.001, 10)])
    assert math.isinf(cone(far)[0])
    assert cone(Obstacles.from_shapes(segments=[(3000, -10, 3000, 10)]))[0] == 3000.0
    assert math.isinf(cone(Obstacles.empty())[0])


def test_a_half_angle_of_90_degrees_or_more_is_refused():
    with pytest.raises(ValueError, match=r"\[0, 90\)"):
        cast_cone(Obstacles.empty(), 0.0, 0.0, 0.0, math.radians(90.0), MAX)


def _brute_force(obs: Obstacles, x: float, y: float, heading: float, half: float = HALF,
                 max_range: float = MAX) -> float:
    """Nearest sampled point of any outline inside the cone (a disc is nearest on its rim)."""
    u = np.linspace(0.0, 1.0, 20001)
    a = np.linspace(0.0, 2.0 * math.pi, 20001)
    pts = [np.zeros((0, 2))]
    pts += [np.column_stack((s[0] + u * (s[2] - s[0]), s[1] + u * (s[3] - s[1])))
            for s in obs.segments]
    pts += [np.column_stack((c[0] + c[2] * np.cos(a), c[1] + c[2] * np.sin(a)))
            for c in obs.circles]
    p = np.vstack(pts) - (x, y)
    off = (np.arctan2(p[:, 1], p[:, 0]) - heading + math.pi) % (2 * math.pi) - math.pi
    d = np.hypot(p[:, 0], p[:, 1])
    inside = (np.abs(off) <= half) & (d <= max_range)
    return float(d[inside].min()) if inside.any() else math.inf


def _distance_to_segment(x: float, y: float, seg: tuple[float, ...]) -> float:
    ax, ay, bx, by = seg
    ex, ey = bx - ax, by - ay
    e2 = ex * ex + ey * ey
    u = 0.0 if e2 == 0 else min(1.0, max(0.0, ((x - ax) * ex + (y - ay) * ey) / e2))
    return math.hypot(ax + u * ex - x, ay + u * ey - y)


coord = st.floats(-2000.0, 2000.0, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(segs=st.lists(st.tuples(coord, coord, coord, coord), max_size=3),
       circles=st.lists(st.tuples(coord, coord, st.floats(1.0, 300.0)), max_size=2),
       x=st.floats(-300.0, 300.0), y=st.floats(-300.0, 300.0),
       heading=st.floats(-math.pi, math.pi))
def test_the_cone_reads_the_nearest_point_inside_it(segs, circles, x, y, heading):
    obs = Obstacles.from_shapes(segments=segs, circles=circles)
    if any(math.hypot(x - cx, y - cy) <= r + 1.0 for cx, cy, r in circles) or any(
            _distance_to_segment(x, y, seg) < 1.0 for seg in segs):
        return  # inside or touching an obstacle: reads 0 (tested above), whatever the angle
    rng, ex, ey = cast_cone(obs, x, y, heading, HALF, MAX)
    # samples every 0.2 mm of a segment, 0.1 mm of a rim: the cone reads no farther than the
    # nearest sample inside it, and no nearer than the nearest in a cone a hair wider
    inner = _brute_force(obs, x, y, heading)
    outer = _brute_force(obs, x, y, heading, HALF + 1e-3, MAX + 1.0)
    assert rng <= inner + 1e-6
    assert math.isinf(rng) or rng >= outer - 0.5
    if math.isfinite(rng):
        assert math.hypot(ex - x, ey - y) == pytest.approx(rng, abs=1e-6)
    # the fan's rays all lie in the cone, so it never reads nearer
    assert cast_beam(obs, x, y, heading, HALF, MAX, 7)[0] >= rng - 1e-6
