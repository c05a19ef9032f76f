"""Telemetry: columns in numpy arrays, read back from any row, never aliased; the path pose
and the target it computes when read are the executive's, bit for bit."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from robot.telemetry import (
    BLOCK_ROWS,
    COLUMNS,
    INDEX,
    STORED,
    STORED_INDEX,
    STORED_WIDTH,
    Telemetry,
)

FRAMES = [(0.0, 0.0, 0.0), (1000.0, -20.0, 1.5), (-3.0, 7.0, -2.9)]


@pytest.fixture(scope="module")
def filled_once() -> tuple[Telemetry, np.ndarray]:
    """Rows of distinct numbers, their frames numbered among FRAMES (some without aim)."""
    n = 2 * BLOCK_ROWS + 37
    rows = np.arange(n * STORED_WIDTH, dtype=np.float64).reshape(-1, STORED_WIDTH)
    t = Telemetry()
    numbers = [t.frame_number(f) for f in FRAMES]
    rows[:, STORED_INDEX["frame"]] = np.array(numbers)[np.arange(n) % 3]
    rows[:, STORED_INDEX["aim_frame"]] = np.array([-1, *numbers])[np.arange(n) % 4]
    for row in rows:
        t.append(tuple(row))
    return t, rows


@pytest.fixture
def filled(filled_once) -> tuple[Telemetry, np.ndarray]:
    """A copy of ``filled_once`` of the test's own (a copy is independent: tested)."""
    t, rows = filled_once
    return t.copy(), rows.copy()


@pytest.mark.parametrize("start", [0, 5, BLOCK_ROWS - 1, BLOCK_ROWS, BLOCK_ROWS + 3,
                                   2 * BLOCK_ROWS, 2 * BLOCK_ROWS + 36, 2 * BLOCK_ROWS + 37,
                                   10**6])
def test_rows_from_any_start_come_back_exactly(filled, start):
    t, rows = filled
    assert np.array_equal(t.stored(start), rows[start:])
    table = t.table()
    assert np.array_equal(t.table(start), table[start:], equal_nan=True)
    for name in set(COLUMNS) & set(STORED):
        assert np.array_equal(table[start:, INDEX[name]], rows[start:, STORED_INDEX[name]])
    assert len(t) == len(rows)


def test_columns_are_named_and_reads_do_not_alias_the_store(filled):
    t, rows = filled
    cols = t.columns()
    assert list(cols) == list(COLUMNS)
    assert np.array_equal(cols["time_s"], rows[:, 0])
    cols["time_s"][0] = -1.0
    assert t.table()[0, 0] == 0.0
    copy = t.copy()
    t.append(tuple(np.zeros(STORED_WIDTH)))
    assert len(copy) == len(rows) and len(t) == len(rows) + 1


@pytest.mark.parametrize("names", [("time_s", "target_y_mm"), ("path_theta_rad",),
                                   ("status", "est_x_mm"), COLUMNS[::-1]])
def test_columns_asked_for_by_name_are_those_of_the_whole_read(filled, names):
    """A reader naming its columns (the recorder: no path pose) gets them, bit for bit as
    in the full read, and only them."""
    t, _ = filled
    full = t.columns(BLOCK_ROWS - 2)
    some = t.columns(BLOCK_ROWS - 2, names)
    assert list(some) == list(names)
    for name in names:
        assert np.array_equal(some[name], full[name], equal_nan=True), name


def test_a_frame_is_numbered_once_while_it_is_the_same_object():
    t = Telemetry()
    frame = (1.0, 2.0, 0.5)
    assert t.frame_number(frame) == t.frame_number(frame) == 0
    assert t.frame_number(tuple([1.0, 2.0, 0.5])) == 1  # another object: another number
    assert t.frame_number(frame) == 2


def test_path_pose_and_target_read_back_are_the_executives_bit_for_bit():
    """Every tick of GO, GOREL, STOP and SPIN with HOLD, on the noisy paper profile: the
    telemetry's path pose and target, computed when read from the frames, are the
    executive's own ``path_pose`` and ``target`` of that tick, to the bit."""
    import math

    from robot import commands as c
    from robot.profile import load_profile
    from robot.sim import SimRobot

    robot = SimRobot(load_profile("paper"), np.random.default_rng(11), rest_row_period_s=0.0)
    ex = robot.executive
    seen = []

    def ticks(n: int) -> None:
        for _ in range(n):
            robot.tick()
            target = ex.target or (math.nan, math.nan)
            seen.append((*ex.path_pose, *target))

    robot.submit(c.Logon())
    ticks(20)
    robot.submit(c.Go(800.0, 100.0, 0.3, -150.0))
    robot.submit(c.GoRel(0.0, 600.0, math.pi / 2, -150.0))
    robot.submit(c.Stop(-200.0, 900.0, 2.5))
    ticks(300)
    robot.submit(c.Hold())
    ticks(150)
    robot.submit(c.Start())
    ticks(900)
    robot.submit(c.Spin(-2.0))
    robot.submit(c.GoRel(300.0, -300.0, -0.7, 0.0))
    ticks(900)
    cols = robot.telemetry.columns()
    names = ("path_x_mm", "path_y_mm", "path_theta_rad", "target_x_mm", "target_y_mm")
    want = np.array(seen)
    assert len(cols["time_s"]) == len(want)
    assert np.isfinite(want[:, 3]).sum() > 500 and np.isnan(want[:, 3]).sum() > 100
    for i, name in enumerate(names):
        assert np.array_equal(cols[name].view(np.int64), want[:, i].view(np.int64)), name


def _drive_with_rests(rest_row_period_s: float, obstacles=None):
    import numpy as np

    from robot import commands as c
    from robot.profile import load_profile
    from robot.sim import SimRobot

    robot = SimRobot(load_profile("paper"), np.random.default_rng(4), obstacles=obstacles,
                     rest_row_period_s=rest_row_period_s)
    robot.submit(c.Logon())
    for _ in range(500):  # 5 s idle
        robot.tick()
    robot.submit(c.Stop(600.0, 0.0, 0.0))
    for _ in range(250):  # under way, and still under way when held
        robot.tick()
    robot.submit(c.Hold())
    for _ in range(700):  # brakes, then waits held for several seconds
        robot.tick()
    robot.submit(c.Start())
    for _ in range(800):  # reaches the target, then rests again
        robot.tick()
    return robot


def test_a_robot_at_rest_keeps_one_row_a_second_and_the_rest_comes_back_by_holding():
    from robot.sonar import Obstacles

    wall = Obstacles(segments=[[2000.0, -500.0, 2000.0, 500.0]])  # the sonar sees it, noisily
    every = _drive_with_rests(0.0, wall).telemetry.columns()
    thin = _drive_with_rests(1.0, wall).telemetry.columns()
    n_every, n_thin = len(every["time_s"]), len(thin["time_s"])
    assert n_every == 2250
    assert n_thin < n_every / 3  # most of the 22.5 s is spent at rest
    # every kept row is the tick's row, and holding each row until the next one gives back
    # every tick (the sonar's noisy ranges at rest aside)
    at = np.searchsorted(thin["time_s"], every["time_s"] + 1e-9, side="right") - 1
    assert (at >= 0).all()
    for name in COLUMNS:
        if name in ("time_s", "sonar_early_mm", "sonar_range_mm", "echo_x_mm", "echo_y_mm"):
            continue
        assert np.array_equal(thin[name][at], every[name], equal_nan=True), name
    kept = np.searchsorted(every["time_s"], thin["time_s"])  # the sonar of a kept row:
    for name in ("sonar_early_mm", "sonar_range_mm", "echo_x_mm", "echo_y_mm"):  # its tick's
        assert np.array_equal(thin[name], every[name][kept], equal_nan=True), name
    gaps = np.diff(thin["time_s"])
    assert gaps.max() == pytest.approx(1.0) and gaps.min() == pytest.approx(0.01)


def test_released_blocks_are_let_go_and_the_rows_after_them_read_back_as_before(filled):
    t, rows = filled
    t.release(BLOCK_ROWS + 5)  # the first block is all before row BLOCK_ROWS + 5
    assert t.first_row == BLOCK_ROWS and len(t) == len(rows)
    assert t._state.rows[0] == BLOCK_ROWS  # the state noted for the rows let go goes too
    assert np.array_equal(t.stored(BLOCK_ROWS + 3), rows[BLOCK_ROWS + 3:])
    assert np.array_equal(t.stored(0), rows[BLOCK_ROWS:])  # what was let go is not there
    t.release(len(rows))  # the staged rows are never let go
    assert t.first_row == 2 * BLOCK_ROWS
    assert np.array_equal(t.stored(2 * BLOCK_ROWS), rows[2 * BLOCK_ROWS:])
    t.append(tuple(rows[0]))
    assert len(t) == len(rows) + 1 and np.array_equal(t.stored(len(rows)), rows[:1])


def _random_session(seed: int, after_tick=None):
    """A robot stopped by a wall its sonar sees, let go, stopped again and cancelled; then
    driven by a seeded random mix of every kind of command (paths, SPIN, VELOCITY, HOLD,
    CANCEL, manual moves, AUTO while the wheels still turn, LOGOFF, an ERROR, a bump and
    their acknowledgement), each followed by a few ticks or many. Every tick's state and
    sonar as the robot holds them, taken after the tick; ``after_tick(robot)``, when given,
    is called after every tick."""
    from robot import commands as c
    from robot.errors import CommandRefused
    from robot.profile import load_profile
    from robot.sim import SimRobot
    from robot.sonar import Obstacles

    rng = np.random.default_rng(seed)
    wall = Obstacles(segments=[[1500.0, -800.0, 1500.0, 800.0]])
    robot = SimRobot(load_profile("paper"), np.random.default_rng(seed), obstacles=wall,
                     rest_row_period_s=0.0)
    ex = robot.executive

    def put(obstacles):
        return lambda: setattr(robot, "obstacles", obstacles)

    xy = lambda: rng.uniform(-1200.0, 1200.0, 2)  # noqa: E731
    offers = [
        lambda: c.Go(*xy(), rng.uniform(-3, 3), rng.uniform(-300, 100)),
        lambda: c.GoRel(*xy(), rng.uniform(-3, 3), rng.uniform(-300, 100)),
        lambda: c.Stop(*xy(), rng.uniform(-3, 3)),
        lambda: c.Spin(rng.uniform(-3, 3)),
        lambda: c.Velocity(rng.uniform(100, 600)),
        c.Hold, c.Start, c.Cancel, c.Manual, c.Auto, c.Logoff, c.Logon, c.Get,
        lambda: c.ManualMove(int(rng.integers(1, 9))),
        lambda: c.SetPose(*xy(), 0.5),
    ]
    acts = [lambda: ex.fail("a test fault"), lambda: ex.bumped("a test bump"), ex.clear_error]
    def send(*commands):
        return lambda: [robot.submit(command) for command in commands]

    empty = Obstacles.empty()
    script = [  # (what to do, ticks after it, until when at most that)
        (send(c.Velocity(400.0), c.Stop(2000.0, 0.0, 0.0)), 600, lambda: ex.obstacle),
        (send(c.Cancel()), 100, None),  # braked to rest: idle, OBSTACLE clears
        (send(c.Stop(2000.0, 0.0, 0.0)), 30, None),  # OBSTACLE before the wheels turn
        (send(c.Hold()), 10, None), (put(empty), 10, None), (put(wall), 10, None),  # held
        (send(c.Cancel()), 10, None), (put(empty), 0, None),
        (send(c.Stop(2600.0, 0.0, 0.0)), 100, None), (send(c.Cancel()), 150, None),
        (send(c.Go(2000.0, 0.0, 0.0, 300.0), c.Go(2300.0, 0.0, 0.0, 300.0),  # two exits
              c.Stop(2900.0, 0.0, 0.0)), 1500, lambda: ex.is_idle)]
    for _ in range(60):
        pick = int(rng.integers(len(offers) + len(acts)))
        act = acts[pick - len(offers)] if pick >= len(offers) else (
            lambda offer=offers[pick]: robot.submit(offer()))
        script.append((act, int(rng.choice([2, 20, 300], p=[0.4, 0.4, 0.2])), None))
    seen = []
    frames: list = [0, ex.frame]  # how many times the path frame changed, the frame
    robot.submit(c.Logon())
    for act, ticks, until in script:
        with contextlib.suppress(CommandRefused):  # refused: the robot says so, as it would
            act()
        for _ in range(ticks):
            if until is not None and until():
                break
            robot.tick()
            if after_tick is not None:
                after_tick(robot)
            frames[0] += frames[-1] is not ex.frame
            frames[-1] = ex.frame
            seen.append((ex.status_word, ex.active_seq, len(ex.fifo), *ex.path_pose,
                         *robot.sonar, *robot._sensor, robot._sonar_early, frames[0]))
    return robot, np.array(seen)


@pytest.mark.parametrize("seed", [1, 2])
def test_state_and_sonar_kept_once_per_change_read_back_as_every_tick(seed):
    """Status word, active command, FIFO depth, path frame and sonar are noted only when
    they change, yet every tick's row reads back the values the robot held that tick."""
    robot, want = _random_session(seed)
    cols = robot.telemetry.columns()
    names = ("status", "active_seq", "fifo_depth", "path_x_mm", "path_y_mm",
             "path_theta_rad", "sonar_range_mm", "echo_x_mm", "echo_y_mm", "sonar_x_mm",
             "sonar_y_mm", "sonar_early_mm")
    assert len(cols["time_s"]) == len(want)
    for i, name in enumerate(names):
        assert np.array_equal(cols[name], want[:, i], equal_nan=True), name
    status = want[:, 0].astype(int)
    flags = np.bitwise_or.reduce(status & 0x3F)
    assert flags == 0x3F and len(np.unique(status)) > 10  # the mix did mix
    changed = np.any(np.diff(want[:, [0, 1, 2, -1]], axis=0), axis=1)  # state or frame
    assert len(robot.telemetry._state.rows) == 1 + np.count_nonzero(changed)  # once each
