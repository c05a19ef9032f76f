"""Contact in the simulation: a body that reaches an obstacle stops there in ERROR with a message
naming the obstacle and the point (layout frame); a ring of sonars sees what the single forward
sonar misses; trials count and report collisions; the recording marks the point."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot import commands as c
from robot.contact import clearances, in_body
from robot.errors import ProfileError
from robot.frames import compose
from robot.profile import SonarMount, load_profile
from robot.sim import SimRobot
from robot.sonar import Obstacles
from robot.sonar_ring import heeded
from robot.status import Status
from workbench.layout import Layout
from workbench.layout.model import Circle, Segment

ROOT = Path(__file__).resolve().parents[1]
MESSAGE = re.compile(r"collision: the body hit (.+) at \((-?\d+\.\d), (-?\d+\.\d)\) "
                     r"cm in the layout's frame")
PLACE_MM = (1000.0, 500.0, math.radians(20.0))
"""Where the robot is put down in the layout (mm, rad): its frame is not the layout's."""


def _robot(profile, obstacles: Obstacles, speed: float, goal: tuple[float, float, float]
           ) -> SimRobot:
    r = SimRobot(profile, np.random.default_rng(0), (0.0, 0.0, 0.0), obstacles=obstacles)
    r.submit(c.Logon())
    r.submit(c.Velocity(speed))
    r.submit(c.Stop(*goal))
    return r


def _gap_mm(r: SimRobot, ob: Obstacles) -> float:
    g = r.profile.geometry
    seg, circ = in_body(r.true_pose, ob.segments, ob.circles)
    s, cc = clearances(seg, circ, g.body_length_mm / 2, g.body_width_mm / 2)
    return float(min(s.min(initial=math.inf), cc.min(initial=math.inf)))


def _layout_point(xy: tuple[float, float]) -> tuple[float, float]:
    """A point of the robot's frame (mm) in the layout's (cm)."""
    x, y, _ = compose(PLACE_MM, (xy[0], xy[1], 0.0))
    return x / 10.0, y / 10.0


def test_a_wall_met_at_30_degrees_stops_the_robot_in_error_naming_the_wall_and_the_point():
    # a 3 m wall 1.5 m ahead at 30 degrees to the path: the forward sonar's cone meets it
    # only after the body's front corner does (issue 14)
    dx, dy = 1500.0 * math.cos(math.radians(30)), 1500.0 * math.sin(math.radians(30))
    (x0, y0), (x1, y1) = _layout_point((1500.0 - dx, -dy)), _layout_point((1500.0 + dx, dy))
    layout = Layout("wall", (Circle(1, 900.0, 900.0, 10.0), Segment(2, x0, y0, x1, y1)))
    ob = layout.to_obstacles().in_frame(*PLACE_MM)
    r = _robot(load_profile("ideal"), ob, 500.0, (4000.0, 0.0, 0.0))
    r.run(10.0)
    ex = r.executive
    assert ex.error_message is not None and ex.status_word & Status.ERROR
    found = MESSAGE.fullmatch(ex.error_message)
    assert found, ex.error_message
    assert found[1] == "item 2 (segment)"
    px, py = float(found[2]), float(found[3])
    # the point is on the wall (to the message's 0.1 cm) ...
    ex_, ey_ = x1 - x0, y1 - y0
    u = ((px - x0) * ex_ + (py - y0) * ey_) / (ex_ * ex_ + ey_ * ey_)
    assert 0.0 <= u <= 1.0
    assert math.hypot(px - x0 - u * ex_, py - y0 - u * ey_) < 0.08
    # ... where the body's front right corner met it, and the body stopped there, clear
    assert r.first_contact is not None and r.contact_count == 1
    assert (r.first_contact.layout_x_mm / 10, r.first_contact.layout_y_mm / 10) == pytest.approx(
        (px, py), abs=0.051)
    assert 0.0 < _gap_mm(r, ob) < 0.01
    assert ex.at_rest and r.plant.speed_left_mm_s == 0.0 == r.plant.speed_right_mm_s
    stood = r.true_pose
    r.run(2.0)  # in ERROR it stays where it stopped
    assert r.true_pose == stood and r.contact_count == 1


def test_the_robot_goes_on_after_the_master_acknowledges_the_error_and_a_new_goal_leads_away():
    ob = Obstacles.from_shapes(circles=[(1000.0, -150.0, 50.0)])  # just inside the right side
    r = _robot(load_profile("ideal"), ob, 1000.0, (3000.0, 0.0, 0.0))
    r.run(4.0)
    assert r.executive.error_message is not None and r.first_contact is not None
    assert r.first_contact.name == "circle 1"  # obstacles without names are told by row
    r.submit(c.Logon())  # logging on again acknowledges the ERROR
    r.submit(c.Spin(math.radians(90)))  # turn away: the left rear corner swings clear
    r.run(3.0)
    assert r.executive.error_message is None or r.contact_count > 1
    assert _gap_mm(r, ob) > 0.0


def test_three_sonars_see_a_pillar_near_the_path_s_edge_that_the_single_sonar_misses():
    # room.json's pillar (15 cm) 20 cm off the robot's axis: its near edge is 5 cm inside
    # the body's width; the single cone (12 degrees) takes it in too late to stop
    pillar = Obstacles.from_shapes(circles=[(1500.0, 200.0, 150.0)])
    ideal = load_profile("ideal")
    ring = ideal.with_ring(load_profile("ring3").sonars)
    one = _robot(ideal, pillar, 600.0, (2600.0, 0.0, 0.0))
    three = _robot(ring, pillar, 600.0, (2600.0, 0.0, 0.0))
    one.run(8.0)
    three.run(8.0)
    assert one.first_contact is not None and one.executive.error_message is not None
    assert three.first_contact is None and three.executive.error_message is None
    assert three.executive.obstacle and _gap_mm(three, pillar) > 20.0  # held by its sonars
    cols = three.telemetry.columns()
    seen = np.isfinite(cols["sonar_range_mm"])
    assert np.nanmax(np.abs(cols["sonar_y_mm"][seen])) > 50.0  # a corner sonar saw it


def test_the_paper_profile_keeps_one_forward_sonar_and_a_ring_profile_lists_its_own():
    paper = load_profile("paper")
    assert paper.sonars == (SonarMount(paper.geometry.sonar_offset_mm, 0.0, 0.0,
                                       paper.sonar.cone_half_angle_deg),)
    ring3 = load_profile("ring3")
    ideal = load_profile("ideal")  # ring3 is the ideal robot but for its sonars
    assert dataclasses.replace(ring3, name="ideal", description=ideal.description) == \
        ideal.with_ring(ring3.sonars)
    ring = ring3.sonars
    assert [(m.y_mm, m.heading_deg) for m in ring] == [(0.0, 0.0), (100.0, 0.0), (-100.0, 0.0)]
    assert heeded(ring) == (0, 1, 2)
    around = (*ring, SonarMount(0.0, 110.0, 90.0, 12.0), SonarMount(100.0, -100.0, -40.0, 12.0),
              SonarMount(-120.0, 0.0, 180.0, 12.0))
    assert heeded(around) == (0, 1, 2, 4)  # the stop rule heeds the sonars looking ahead


def test_a_ring_profile_that_also_names_the_single_sonar_s_place_is_refused(tmp_path):
    text = (ROOT / "robot" / "profiles" / "ring3.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[geometry]\n", "[geometry]\nsonar_offset_mm = 100.0\n", 1))
    with pytest.raises(ProfileError, match=r"geometry\.sonar_offset_mm: a profile with "
                                           r"\[\[sonar\.ring\]\]"):
        load_profile(bad)
    bad.write_text(text.replace("y_mm = 100.0\nheading_deg", "y_mm = 100.0\nheading", 1))
    with pytest.raises(ProfileError, match=r"sonar\.ring\[1\]\.heading: unknown key"):
        load_profile(bad)


def test_a_trial_counts_its_collisions_per_maneuver_and_lists_them_as_failed_runs(tmp_path):
    from trials.document import to_markdown
    from trials.report import build_document
    from trials.trial import run_trial_set
    from workbench.recording.replay import entity_table, open_recording
    from workbench.recording.trials import save_recording

    # a 1 cm post 30 cm ahead, 10 cm right of the straight's line: inside the body's half
    # width (11 cm) and never in the forward sonar's cone
    post = Obstacles.from_shapes(circles=[(300.0, -100.0, 10.0)])
    ts = run_trial_set(load_profile("paper"), ["straight", "u-turn"], 2, 0, ablation=False,
                       workers=1, obstacles={"straight": post})
    assert ts.summary["straight"]["collisions"] == 2 and ts.summary["straight"]["n"] == 0
    assert ts.summary["u-turn"]["collisions"] == 0 and ts.summary["u-turn"]["n"] == 2
    reasons = [f["reason"] for f in ts.summary["straight"]["failed"]]
    assert all(MESSAGE.fullmatch(why) for why in reasons), reasons
    md = to_markdown(build_document(ts, "all", "trial-x"))
    assert "2 of 4 failed (listed below; 2 of them hit an obstacle)" in md
    assert "Collisions (runs whose body hit an obstacle" in md and "straight 2 of 2" in md
    hits = ts.frame[["contact_x_cm", "contact_y_cm"]].to_numpy()  # the CSV's columns
    assert np.allclose(hits[:2], [[29.0, -10.0]] * 2, atol=0.5)  # the post's near side
    assert np.isnan(hits[2:]).all()  # the u-turn's runs hit nothing
    save_recording(ts, tmp_path / "t.rrd", "all")  # the trial's recording marks the points
    failed = entity_table(open_recording(tmp_path / "t.rrd"), "world/trials/straight/failed",
                          "run")
    assert failed.column("Points2D:labels").to_pylist() == [["run 0 hit"], ["run 1 hit"]]
    assert np.allclose(failed.column("Points2D:positions").to_pylist(), [[[29.0, -10.0]]] * 2,
                       atol=0.5)


def test_a_recording_marks_the_point_of_contact_and_logs_the_error_line(tmp_path):
    from tests.test_recording_square import record_program
    from workbench.recording.replay import entity_table, open_recording

    pillar = Layout("post", (Circle(5, 60.0, -12.0, 3.0),))
    program = tmp_path / "p.rob"
    program.write_text("LOGON 1\nVELOCITY 1000\nSTOP 150 0 0\nEND\n")
    path = tmp_path / "hit.rrd"
    session = record_program(path, program, pillar, profile="ideal", seed=1, name="hit")
    hit = session.handles[1].robot.first_contact
    assert hit is not None and hit.name == "item 5 (circle)"
    rec = open_recording(path)
    table = entity_table(rec, "world/robots/1/contact")
    assert table is not None
    points = table.column("Points2D:positions").to_pylist()[-1]
    labels = table.column("Points2D:labels").to_pylist()[-1]
    assert points == [pytest.approx([hit.x_mm / 10, hit.y_mm / 10], abs=1e-4)]
    assert labels == ["hit item 5 (circle)"]
    console = entity_table(rec, "console")
    lines = [t for row in console.column("TextLog:text").to_pylist()
             for t in (row if isinstance(row, list) else [row])]
    assert f"robot 1 ! {hit.message}" in lines


def test_a_layout_with_a_zero_length_wall_is_refused_with_where_it_is():
    from workbench.errors import LayoutError
    from workbench.layout import parse_layout

    text = ('{"format": "workbench-layout", "version": 1, "units": "cm", "name": "z", '
            '"items": [\n'
            ' {"id": 1, "type": "segment", "x0_cm": 10, "y0_cm": 5, "x1_cm": 10, "y1_cm": 5},\n'
            ' {"id": 2, "type": "polygon", "points_cm": [[0, 0], [10, 0], [10, 0], [0, 10]]}]}')
    with pytest.raises(LayoutError) as err:
        parse_layout(text, "z.json")
    lines = str(err.value).splitlines()[1:]
    assert len(lines) == 2
    assert lines[0].startswith("  z.json:2:") and "items[0].x1_cm: a segment's ends must " \
        "differ, both are at (10, 5)" in lines[0]
    assert lines[1].startswith("  z.json:3:") and "items[1].points_cm[2]: repeats the point " \
        "before it, (10, 0)" in lines[1]


@pytest.mark.parametrize("n_rays", [0, 7])
def test_a_zero_length_segment_does_not_blind_the_sonar_to_the_walls(n_rays):
    from robot.sonar import cast_beam, cast_cone

    wall = (1000.0, -500.0, 1000.0, 500.0)
    for point in ((400.0, 800.0, 400.0, 800.0), (1000.0, 0.0, 1000.0, 0.0)):  # aside; on it
        ob = Obstacles.from_shapes(segments=[point, wall])
        half = math.radians(12.0)
        got = cast_cone(ob, 0.0, 0.0, 0.0, half, 3000.0) if n_rays == 0 else cast_beam(
            ob, 0.0, 0.0, 0.0, half, 3000.0, n_rays)
        assert got == pytest.approx((1000.0, 1000.0, 0.0))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_a_ring_s_one_pass_reads_each_sonar_as_its_own_exact_cone(seed, k):
    from robot.sonar import cast_cone
    from robot.sonar_ring import cast_cones

    rng = np.random.default_rng(seed)
    ob = Obstacles.from_shapes(
        segments=[tuple(v) for v in rng.uniform(-2000.0, 2000.0, (8, 4))],
        circles=[(*rng.uniform(-2000.0, 2000.0, 2), rng.uniform(10.0, 300.0)) for _ in range(3)])
    x, y = rng.uniform(-1500.0, 1500.0, k), rng.uniform(-1500.0, 1500.0, k)
    head, half = rng.uniform(-math.pi, math.pi, k), rng.uniform(0.0, math.radians(60.0), k)
    got = np.column_stack(cast_cones(ob, x, y, head, half, 2500.0))
    want = np.array([cast_cone(ob, x[i], y[i], head[i], half[i], 2500.0) for i in range(k)])
    assert np.array_equal(np.isinf(got[:, 0]), np.isinf(want[:, 0]))
    assert np.allclose(got, want, rtol=0.0, atol=1e-6, equal_nan=True)
