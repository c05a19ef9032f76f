"""The sonar cone against walls and pillars: hand-computed ranges and a brute-force check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from robot.sonar import (
    Obstacles,
    cast_beam,
    noisy_range,
    polygon_segments,
    rectangle_segments,
)

HALF = math.radians(15.0)
MAX = 3000.0


def beam(obs: Obstacles, x: float, y: float, heading_deg: float, n_rays: int = 7,
         half: float = HALF, max_range: float = MAX) -> tuple[float, float, float]:
    return cast_beam(obs, x, y, math.radians(heading_deg), half, max_range, n_rays)


def test_perpendicular_wall_reads_its_distance_on_the_axis() -> None:
    obs = Obstacles.from_shapes(segments=[(1000, -500, 1000, 500)])
    rng, ex, ey = beam(obs, 0, 0, 0)
    assert rng == pytest.approx(1000.0)
    assert (ex, ey) == pytest.approx((1000.0, 0.0), abs=1e-9)


def test_circle_reads_distance_to_its_near_side() -> None:
    obs = Obstacles.from_shapes(circles=[(2000, 0, 100)])
    rng, ex, ey = beam(obs, 0, 0, 0)
    assert rng == pytest.approx(1900.0)
    assert (ex, ey) == pytest.approx((1900.0, 0.0), abs=1e-9)


def test_circle_seen_from_an_offset_pose_and_heading() -> None:
    obs = Obstacles.from_shapes(circles=[(300, 1300, 50)])
    rng, ex, ey = beam(obs, 300, 100, 90)
    assert rng == pytest.approx(1150.0)
    assert (ex, ey) == pytest.approx((300.0, 1250.0), abs=1e-6)


def test_oblique_wall_is_nearest_along_the_cone_edge() -> None:
    # Wall x + y = 1000; a ray at angle o meets it at t = 1000 / (cos o + sin o), least at
    # the +15 degree edge: 1000 / (sqrt(2) cos 30 deg) = 816.497 mm.
    obs = Obstacles.from_shapes(segments=[(1000, 0, 0, 1000)])
    rng, ex, ey = beam(obs, 0, 0, 0)
    expected = 1000.0 / (math.cos(HALF) + math.sin(HALF))
    assert expected == pytest.approx(816.497, abs=1e-3)
    assert rng == pytest.approx(expected)
    assert (ex, ey) == pytest.approx((expected * math.cos(HALF), expected * math.sin(HALF)))
    assert ex + ey == pytest.approx(1000.0)


def test_single_ray_sees_the_oblique_wall_on_the_axis() -> None:
    obs = Obstacles.from_shapes(segments=[(1000, 0, 0, 1000)])
    assert beam(obs, 0, 0, 0, n_rays=1)[0] == pytest.approx(1000.0)


def test_nothing_in_range_reads_inf_and_no_echo_point() -> None:
    obs = Obstacles.from_shapes(segments=[(5000, -500, 5000, 500)], circles=[(0, 4000, 100)])
    rng, ex, ey = beam(obs, 0, 0, 0)
    assert rng == math.inf
    assert math.isnan(ex) and math.isnan(ey)


def test_empty_obstacles_read_inf() -> None:
    rng, ex, ey = beam(Obstacles.empty(), 0, 0, 0)
    assert rng == math.inf and math.isnan(ex) and math.isnan(ey)
    assert Obstacles.empty().is_empty


def test_wall_at_exactly_max_range_is_seen_and_just_beyond_is_not() -> None:
    at = Obstacles.from_shapes(segments=[(MAX, -10, MAX, 10)])
    beyond = Obstacles.from_shapes(segments=[(MAX + 1, -10, MAX + 1, 10)])
    assert beam(at, 0, 0, 0, n_rays=1)[0] == pytest.approx(MAX)
    assert beam(beyond, 0, 0, 0, n_rays=1)[0] == math.inf


def test_pillar_just_outside_the_cone_is_not_seen() -> None:
    # Centre 20 deg off the axis at 1000 mm, radius 50: it spans 20 +- 2.87 deg, clear of 15.
    a = math.radians(20.0)
    obs = Obstacles.from_shapes(circles=[(1000 * math.cos(a), 1000 * math.sin(a), 50)])
    assert beam(obs, 0, 0, 0)[0] == math.inf


def test_pillar_just_inside_the_cone_edge_is_seen_by_the_edge_ray_only() -> None:
    # Centre 16 deg off the axis: the 15 deg edge ray grazes it 1 deg from its centre line.
    a = math.radians(16.0)
    obs = Obstacles.from_shapes(circles=[(1000 * math.cos(a), 1000 * math.sin(a), 50)])
    rng, _, _ = beam(obs, 0, 0, 0)
    d_perp = 1000 * math.sin(math.radians(1.0))
    expected = 1000 * math.cos(math.radians(1.0)) - math.sqrt(50**2 - d_perp**2)
    assert rng == pytest.approx(expected)
    assert beam(obs, 0, 0, 0, n_rays=1)[0] == math.inf


def test_obstacle_behind_the_sensor_is_not_seen() -> None:
    obs = Obstacles.from_shapes(segments=[(-1000, -500, -1000, 500)], circles=[(-500, 0, 100)])
    assert beam(obs, 0, 0, 0)[0] == math.inf
    assert beam(obs, 0, 0, 180)[0] == pytest.approx(400.0)


def test_sensor_inside_a_circle_reads_zero() -> None:
    obs = Obstacles.from_shapes(circles=[(0, 0, 100)])
    assert beam(obs, 10, 0, 0) == (0.0, 10.0, 0.0)


def test_nearest_of_several_obstacles_wins() -> None:
    obs = Obstacles.from_shapes(
        segments=[(2000, -500, 2000, 500)], circles=[(1500, 0, 100), (800, 0, 20)]
    )
    assert beam(obs, 0, 0, 0)[0] == pytest.approx(780.0)


def test_ray_through_a_segment_endpoint_counts_as_a_hit() -> None:
    obs = Obstacles.from_shapes(segments=[(1000, 0, 1000, 500)])
    assert beam(obs, 0, 0, 0, n_rays=1)[0] == pytest.approx(1000.0)


def test_rectangle_room_walls_from_inside() -> None:
    obs = Obstacles.from_shapes(rectangles=[(0, 0, 2000, 1000)])
    assert len(obs.segments) == 4
    assert beam(obs, 500, 500, 90, n_rays=1)[0] == pytest.approx(500.0)
    assert beam(obs, 500, 500, 180, n_rays=1)[0] == pytest.approx(500.0)
    assert beam(obs, 500, 500, 0, n_rays=1)[0] == pytest.approx(1500.0)
    assert beam(obs, 500, 500, -90, n_rays=1)[0] == pytest.approx(500.0)


def test_polygon_and_polyline_edges() -> None:
    tri = [(0, 0), (10, 0), (0, 10)]
    assert polygon_segments(tri, closed=True).shape == (3, 4)
    assert polygon_segments(tri, closed=False).tolist() == [[0, 0, 10, 0], [10, 0, 0, 10]]
    assert rectangle_segments(0, 0, 2, 1)[2].tolist() == [2, 1, 0, 1]


def test_bad_shapes_are_refused() -> None:
    with pytest.raises(ValueError):
        Obstacles(segments=np.zeros((3, 3)))
    with pytest.raises(ValueError):
        Obstacles(circles=[[0, 0, -1]])
    with pytest.raises(ValueError):
        Obstacles(segments=[[0, 0, math.nan, 1]])
    with pytest.raises(ValueError):
        cast_beam(Obstacles.empty(), 0, 0, 0, HALF, MAX, 0)


def test_obstacles_arrays_are_read_only_and_compare_by_value() -> None:
    a = Obstacles.from_shapes(segments=[(0, 0, 1, 1)])
    b = Obstacles(segments=[[0.0, 0.0, 1.0, 1.0]])
    assert a == b
    with pytest.raises(ValueError):
        a.segments[0, 0] = 5.0


def test_noisy_range_uses_the_given_generator() -> None:
    a = [noisy_range(1000.0, 10.0, np.random.default_rng(7)) for _ in range(2)]
    assert a[0] == a[1] != 1000.0
    rng = np.random.default_rng(3)
    samples = np.array([noisy_range(1000.0, 10.0, rng) for _ in range(4000)])
    assert abs(samples.mean() - 1000.0) < 1.0
    assert 9.0 < samples.std() < 11.0
    assert noisy_range(math.inf, 10.0, rng) == math.inf
    assert noisy_range(1.0, 50.0, np.random.default_rng(0)) >= 0.0
    assert noisy_range(500.0, 0.0, rng) == 500.0


def _reference(obs: Obstacles, x: float, y: float, h: float, half: float, max_r: float,
               n: int) -> float:
    """Per-ray pure-Python ray casting, the slow obvious way."""
    offs = [0.0] if n == 1 else [-half + 2 * half * i / (n - 1) for i in range(n)]
    best = math.inf
    for o in offs:
        dx, dy = math.cos(h + o), math.sin(h + o)
        for x0, y0, x1, y1 in obs.segments.tolist():
            ex, ey = x1 - x0, y1 - y0
            g = 1e-6 / math.hypot(ex, ey) if (ex or ey) else 0.0
            x0, y0, ex, ey = x0 - g * ex, y0 - g * ey, ex * (1 + 2 * g), ey * (1 + 2 * g)
            den = dx * ey - dy * ex
            if den == 0:
                continue
            wx, wy = x0 - x, y0 - y
            t = (wx * ey - wy * ex) / den
            u = (wx * dy - wy * dx) / den
            if t >= 0 and 0 <= u <= 1 and t <= max_r:
                best = min(best, t)
        for cx, cy, r in obs.circles.tolist():
            fx, fy = x - cx, y - cy
            c0 = fx * fx + fy * fy - r * r
            if c0 <= 0:
                return 0.0
            b = dx * fx + dy * fy
            disc = b * b - c0
            if disc >= 0:
                t = -b - math.sqrt(disc)
                if 0 <= t <= max_r:
                    best = min(best, t)
    return best


def _point_segment_distance(px: float, py: float, x0: float, y0: float, x1: float,
                            y1: float) -> float:
    ex, ey = x1 - x0, y1 - y0
    ll = ex * ex + ey * ey
    u = 0.0 if ll == 0 else min(1.0, max(0.0, ((px - x0) * ex + (py - y0) * ey) / ll))
    return math.hypot(px - x0 - u * ex, py - y0 - u * ey)


coord = st.floats(-3000, 3000, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    segs=st.lists(st.tuples(coord, coord, coord, coord), max_size=8),
    circles=st.lists(st.tuples(coord, coord, st.floats(1, 500)), max_size=4),
    x=coord, y=coord, h=st.floats(-7, 7), n=st.integers(1, 9),
)
def test_cast_beam_matches_per_ray_reference(segs, circles, x, y, h, n) -> None:
    # A sensor standing on a wall or on a pillar's rim is a degenerate case (either answer is
    # defensible; the vectorised and the plain arithmetic round it differently).
    assume(all(_point_segment_distance(x, y, *s) > 1e-3 for s in segs))
    assume(all(abs(math.hypot(x - cx, y - cy) - r) > 1e-3 for cx, cy, r in circles))
    obs = Obstacles.from_shapes(segments=segs, circles=circles)
    got, ex, ey = cast_beam(obs, x, y, h, HALF, MAX, n)
    want = _reference(obs, x, y, h, HALF, MAX, n)
    if want == math.inf:
        assert got == math.inf
    else:
        assert got == pytest.approx(want, rel=1e-6, abs=1e-6)
        assert math.hypot(ex - x, ey - y) == pytest.approx(got, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("heading_rad", [1e-237, -1e-200, 5e-324, 1e-160])
def test_a_ray_all_but_along_a_segment_s_line_sees_it_only_where_it_crosses(heading_rad) -> None:
    # The ray from the origin meets the line y = 0 only at the sensor, outside both
    # segments: behind it (x in [-1000, -500]) and ahead of it (x in [500, 1000]).
    for seg in ((-1000.0, 0.0, -500.0, 0.0), (500.0, 0.0, 1000.0, 0.0)):
        obs = Obstacles.from_shapes(segments=[seg])
        assert cast_beam(obs, 0.0, 0.0, heading_rad, 0.0, 3000.0, 1)[0] == math.inf, seg
    wall = Obstacles.from_shapes(segments=[(800.0, -100.0, 800.0, 100.0)])
    assert cast_beam(wall, 0.0, 0.0, heading_rad, 0.0, 3000.0, 1)[0] == pytest.approx(800.0)
