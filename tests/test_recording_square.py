"""A recording of the square program in the room: every entity is there, read back with
rerun's own reader, and the replay table gives back the numbers the session logged."""

from __future__ import annotations

import itertools
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from workbench.layout import Layout, load, translated
from workbench.programs import load_program
from workbench.recording.recorder import SessionRecorder
from workbench.recording.replay import entity_table, open_recording, read_table
from workbench.runner import make_session

ROOT = Path(__file__).resolve().parents[1]
SQUARE = ROOT / "examples" / "square.rob"
ROOM = ROOT / "examples" / "layouts" / "room.json"
ROUND3 = ROOT / "tests" / "data" / "paper_round3.toml"
"""The paper profile the content digest (tests/data/recording_square_content.json) was
recorded with, frozen so that a refit of robot/profiles/paper.toml leaves the digest valid."""


def room_around_square() -> Layout:
    """The room with its 'start' pose moved to the origin, so the square lies inside."""
    room = load(ROOM)
    start = room.pose("start")
    return Layout(room.name, tuple(translated(it, -start.x_cm, -start.y_cm)
                                   for it in room.items))


def record_program(path: Path, program: Path, layout: Layout, *, profile: str, seed: int,
                   name: str):
    """Run ``program`` on simulated robot 1 in ``layout`` (its sonar sees it), recorded to
    ``path`` as recording ``name``; returns the closed session."""
    session = make_session(["1=sim"], profile=profile, seed=seed)
    session.layout = layout
    session.handles[1].robot.obstacles = layout.to_obstacles()
    recorder = SessionRecorder.open(save=path, name=name)
    recorder.attach(session)
    try:
        session.execute(load_program(program))
    finally:
        recorder.close()
        session.close()
    return session


def record_square(path: Path, *, profile: str = "paper", seed: int = 7):
    """Run the square on robot 1 in the room, recorded to ``path``; returns the session."""
    return record_program(path, SQUARE, room_around_square(), profile=profile, seed=seed,
                          name="square")


@pytest.fixture(scope="module")
def square(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "square.rrd"
    session = record_square(path, profile=str(ROUND3))  # the digest was recorded with it
    return path, session


EXPECTED = [
    "/world/layout", "/world/layout/walls", "/world/layout/labels", "/world/layout/poses",
    "/world/layout/pillars",
    "/world/robots/1/true", "/world/robots/1/estimate", "/world/robots/1/trail",
    "/world/robots/1/path", "/world/robots/1/target", "/world/robots/1/sonar",
    "/robots/1/wheels/left/command", "/robots/1/wheels/left/actual",
    "/robots/1/wheels/right/command", "/robots/1/wheels/right/actual",
    "/robots/1/status", "/console",
]


def test_recording_holds_every_entity(square):
    path, _ = square
    rec = open_recording(path)
    missing = [p for p in EXPECTED if p not in rec.entity_paths]
    assert not missing, f"missing {missing} in {rec.entity_paths}"
    assert rec.robot_ids == [1]


def test_file_passes_rerun_verify(square):
    path, _ = square
    done = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr.decode()


def test_trail_stretches_join_into_the_whole_square(square):
    path, session = square
    table = entity_table(open_recording(path), "world/robots/1/trail")
    stretches = [np.array(row[0]) for row in table.column("LineStrips2D:strips").to_pylist()]
    for before, after in itertools.pairwise(stretches):  # each starts where the last ended
        assert after[0] == pytest.approx(before[-1], abs=1e-4)
    x_mm, y_mm, _ = session.handles[1].robot.true_pose
    assert stretches[-1][-1] == pytest.approx([x_mm / 10, y_mm / 10], abs=1e-3)
    assert math.hypot(*stretches[0][0]) < 5.0  # started near the origin
    points = np.concatenate(stretches)
    assert len(points) > 300  # the whole square at about a point a centimetre
    gaps = np.hypot(*np.diff(points, axis=0).T)
    assert gaps.max() < 2.5


def test_paths_are_the_square_with_exits(square):
    path, _ = square
    table = entity_table(open_recording(path), "world/robots/1/path")
    strips = table.column("LineStrips2D:strips").to_pylist()[-1]
    ends = np.array(table.column("Points2D:positions").to_pylist()[-1])
    assert len(strips) == 5  # GO, 3 GOREL, STOP
    # exit points e = -20 cm before each corner; the STOP rests at the origin
    assert ends == pytest.approx(np.array([[80, 0], [100, 80], [20, 100], [0, 20], [0, 0]]),
                                 abs=1e-4)
    # each line starts where the previous one left (entry projected on the new frame)
    assert strips[1][0] == pytest.approx([100, 0], abs=1e-4)
    assert strips[3][0] == pytest.approx([0, 100], abs=1e-4)
    assert strips[4][0] == pytest.approx([0, 20], abs=1e-4)  # STOP: from the last exit


def _telemetry_ns(tel: dict[str, np.ndarray]) -> np.ndarray:
    return np.round(tel["time_s"] * 1e9).astype(np.int64)


def test_replay_gives_back_every_logged_number(square):
    """Read back as the viewer reads (each value the newest row's at or before a time), the
    recording gives every telemetry row, also the rows it left out as unchanged."""
    path, session = square
    tel = session.handles[1].robot.telemetry.columns()
    df = read_table(path)
    df_ns = np.round(df.time_s.to_numpy() * 1e9).astype(np.int64)
    tel_ns = _telemetry_ns(tel)
    near = np.minimum(np.searchsorted(tel_ns, df_ns - 2), len(tel_ns) - 1)
    assert np.abs(tel_ns[near] - df_ns).max() <= 2  # rerun keeps whole nanoseconds
    assert near[-1] == len(tel_ns) - 1
    at = df.iloc[np.searchsorted(df_ns, tel_ns + 2, side="right") - 1]  # latest-at each tick
    for col, key in (("true_x_cm", "true_x_mm"), ("true_y_cm", "true_y_mm"),
                     ("est_x_cm", "est_x_mm"), ("est_y_cm", "est_y_mm")):
        assert np.allclose(at[col], tel[key] / 10, atol=1e-9), col
    assert np.allclose(at.true_theta_deg, np.degrees(tel["true_theta_rad"]), atol=1e-9)
    assert np.allclose(at.est_theta_deg, np.degrees(tel["est_theta_rad"]), atol=1e-9)
    for side in ("left", "right"):
        assert np.array_equal(at[f"cmd_{side}_mm_s"], tel[f"cmd_{side}_mm_s"])
        assert np.array_equal(at[f"actual_{side}_mm_s"], tel[f"actual_{side}_mm_s"])
    # positions go through float32 points: equal to 1e-4 cm, NaN where there is none
    assert np.allclose(at.target_x_cm, tel["target_x_mm"] / 10, atol=1e-3, equal_nan=True)
    assert np.allclose(at.echo_y_cm, tel["echo_y_mm"] / 10, atol=1e-3, equal_nan=True)
    assert np.array_equal(np.isnan(at.target_x_cm), np.isnan(tel["target_x_mm"]))
    assert np.allclose(at.sonar_range_cm, tel["sonar_range_mm"] / 10, equal_nan=True)
    assert np.isfinite(df.sonar_range_cm).any()  # the room's walls echo
    # idle while the fast commands at the start take their line time, then driving
    assert df.status.iloc[0] == "LOGON AUTO IDLE"
    assert "LOGON AUTO" in set(df.status)
    assert df.status.iloc[-1] == "LOGON AUTO IDLE"


def test_replay_has_a_row_wherever_the_robot_changed(square):
    path, session = square
    tel = session.handles[1].robot.telemetry.table()
    moved = np.flatnonzero(np.any(tel[1:, 1:] != tel[:-1, 1:], axis=1)) + 1
    df_ns = np.round(read_table(path).time_s.to_numpy() * 1e9).astype(np.int64)
    tel_ns = np.round(tel[:, 0] * 1e9).astype(np.int64)
    near = np.minimum(np.searchsorted(df_ns, tel_ns[moved] - 2), len(df_ns) - 1)
    assert np.abs(df_ns[near] - tel_ns[moved]).max() <= 2


def test_console_and_status_are_text_logs(square):
    path, _ = square
    rec = open_recording(path)
    text = entity_table(rec, "console").column("TextLog:text").to_pylist()
    lines = [t[0] for t in text]
    assert lines[0] == "robot 1 > LOGON"
    assert "robot 1 > STOP 0 0 -90" in lines
    status = [t[0] for t in entity_table(rec, "robots/1/status").column(
        "TextLog:text").to_pylist()]
    assert status[-1] == "robot 1: LOGON AUTO IDLE"
    assert len(status) == len(set(zip(status, range(len(status)), strict=True)))


def test_telemetry_goes_out_in_batches_not_per_tick(square):
    path, session = square
    ticks = len(session.handles[1].robot.telemetry)
    trail = entity_table(open_recording(path), "world/robots/1/trail")
    assert trail.num_rows <= ticks // 200 + 2  # one stretch per batch, not per tick


def test_recording_carries_its_blueprint(square):
    import pyarrow as pa
    import rerun.chunk as rc

    path, _ = square
    reader = rc.RrdReader(str(path))
    blueprints = reader.blueprints()
    assert blueprints and blueprints[-1].application_id == "workbench"
    store = reader.store(store=blueprints[-1])
    classes = []
    for chunk in store.stream().to_chunks():
        table = pa.Table.from_batches([chunk.to_record_batch()])
        if "ViewBlueprint:class_identifier" in table.schema.names:
            classes += [v[0] for v in table.column("ViewBlueprint:class_identifier").to_pylist()]
    assert sorted(classes) == ["2D", "TextLog", "TimeSeries"]
    assert "/time_panel" in store.schema().entity_paths()


def _static_rows(rec, entity: str, column: str):
    import pyarrow as pa

    chunks = rec.store.stream().filter(content=entity).to_chunks()
    tables = [pa.Table.from_batches([ch.to_record_batch()]) for ch in chunks]
    return [t.column(column).to_pylist()[-1] for t in tables if column in t.schema.names][-1]


def test_the_layout_view_has_a_labelled_grid_and_scale_over_room_and_trail(square):
    path, _ = square
    rec = open_recording(path)
    lines = np.array(_static_rows(rec, "/world/grid/lines", "LineStrips2D:strips"))
    step = _static_rows(rec, "/world/grid", "grid_step_cm")[0]
    assert step in (10, 20, 50, 100, 200, 500)
    xs, ys = lines[..., 0], lines[..., 1]
    walls = np.concatenate([np.array(s) for s in
                            _static_rows(rec, "/world/layout/walls", "LineStrips2D:strips")])
    trail = np.concatenate([np.array(r[0]) for r in entity_table(
        rec, "world/robots/1/trail").column("LineStrips2D:strips").to_pylist()])
    for pts in (walls, trail):  # the grid covers the room and where the robot drove
        assert xs.min() <= pts[:, 0].min() and pts[:, 0].max() <= xs.max()
        assert ys.min() <= pts[:, 1].min() and pts[:, 1].max() <= ys.max()
    vertical = lines[lines[:, 0, 0] == lines[:, 1, 0]][:, 0, 0]
    assert np.allclose(np.diff(np.sort(vertical)), step)
    labels = _static_rows(rec, "/world/grid/labels", "Points2D:labels")
    assert {f"{x:g}" for x in vertical} <= set(labels)
    bar = np.array(_static_rows(rec, "/world/grid/scale", "LineStrips2D:strips")[0])
    assert np.hypot(*(bar[1] - bar[0])) == pytest.approx(step)
    bar_label = _static_rows(rec, "/world/grid/scale", "Points2D:labels")[0]
    assert bar_label == (f"{step / 100:g} m" if step >= 100 else f"{step:g} cm")


def test_the_layout_view_shows_each_trail_whole_up_to_the_cursor(square):
    import pyarrow as pa
    import rerun.chunk as rc

    path, _ = square
    reader = rc.RrdReader(str(path))
    store = reader.store(store=reader.blueprints()[-1])
    ranges = []
    for chunk in store.stream().to_chunks():
        table = pa.Table.from_batches([chunk.to_record_batch()])
        if "/world/robots/1/trail/" in chunk.entity_path and \
                "VisibleTimeRanges:ranges" in table.schema.names:
            ranges += table.column("VisibleTimeRanges:ranges").to_pylist()[-1]
    timelines = {r["timeline"] for r in ranges}
    assert "sim_time" in timelines
    for r in ranges:  # from the start (no boundary) to the cursor (offset 0)
        assert r["range"]["start"] is None and r["range"]["end"] == 0


def test_the_square_holds_the_rows_and_values_it_held_before_the_lean_recording(square):
    """The recording's content (rows, times, values to float32, text) per entity and column,
    against a digest of the same session recorded by the code before the per-tick costs were
    cut (tests/data/recording_square_content.json, made with tests/recording_content.py). A
    change to what the simulation does, not to how it is recorded, writes it again:
    ``python -m tests.recording_content``."""
    import json

    from tests.recording_content import content_digest

    path, _ = square
    before = json.loads((ROOT / "tests" / "data" / "recording_square_content.json").read_text())
    now = content_digest(path)
    changed = {k: (before.get(k), now.get(k)) for k in sorted(set(before) | set(now))
               if before.get(k) != now.get(k)}
    assert not changed, f"entity columns that changed (before, now): {changed}"
