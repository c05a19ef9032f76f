"""A telemetry drained batch after batch into another (``Telemetry.drain`` and
``absorb``: how a recording made in another process reads the robot's rows) reads back
every row, state, sonar reading, frame and contact of the telemetry never drained."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from robot.contact import Contact
from robot.telemetry import (
    BLOCK_ROWS,
    COLUMNS,
    ROW,
    STORED_INDEX,
    STORED_WIDTH,
    Telemetry,
    TelemetryDrain,
)
from tests.test_robot_telemetry import _random_session
from workbench.recording.wire import pair


def _through_the_wire(drain: TelemetryDrain) -> TelemetryDrain:
    """``drain`` written to a socket pair and read back, its rows out of band."""
    a, b = pair()
    try:
        a.send(drain)
        return b.receive()
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_telemetry_fed_by_drains_at_random_ticks_reads_back_the_undrained_one(seed):
    """The random session of tests/test_robot_telemetry.py (every kind of command, a wall
    the sonar sees, errors) drained at random ticks, now and then twice in a row, each
    drain pickled: the mirror's every column equals the run's never drained, bit for
    bit."""
    rng = np.random.default_rng(100 + seed)
    mirror = Telemetry()
    drains: list[int] = []

    def maybe_drain(robot) -> None:
        if rng.random() < 0.01:
            for _ in range(1 + int(rng.random() < 0.2)):
                drain = pickle.loads(pickle.dumps(robot.telemetry.drain()))
                drains.append(drain.rows)
                mirror.absorb(drain)

    drained, _ = _random_session(seed, after_tick=maybe_drain)
    mirror.absorb(_through_the_wire(drained.telemetry.drain()))
    whole, _ = _random_session(seed)
    assert len(drains) > 20 and 0 in drains  # many drains, some of nothing
    assert len(mirror) == len(whole.telemetry) == len(drained.telemetry)
    got, want = mirror.columns(), whole.telemetry.columns()
    for name in COLUMNS:
        assert np.array_equal(got[name], want[name], equal_nan=True), name
    assert len(drained.telemetry._staged) == 0  # the drained one keeps no rows
    for log in ("_state", "_sonar"):  # each change noted once, as in the one not drained
        assert getattr(mirror, log).rows == getattr(whole.telemetry, log).rows, log
        assert getattr(mirror, log).values == getattr(whole.telemetry, log).values, log


def _filled(n: int, drain_after: tuple[int, ...] = (), into: Telemetry | None = None
            ) -> Telemetry:
    """A telemetry of ``n`` rows of distinct numbers (frames numbered among three; some rows
    without a target), drained into ``into`` after each row count of ``drain_after``."""
    t = Telemetry()
    frames = [(0.0, 0.0, 0.0), (1000.0, -20.0, 1.5), (-3.0, 7.0, -2.9)]
    numbers = [t.frame_number(f) for f in frames]
    rows = np.arange(n * STORED_WIDTH, dtype=np.float64).reshape(-1, STORED_WIDTH)
    rows[:, STORED_INDEX["frame"]] = np.array(numbers)[np.arange(n) % 3]
    rows[:, STORED_INDEX["aim_frame"]] = np.array([-1, *numbers])[np.arange(n) % 4]
    for i, row in enumerate(rows):
        t.append(tuple(row))
        if into is not None and i + 1 in drain_after:
            into.absorb(t.drain())
    return t


@pytest.mark.parametrize("first", [50, BLOCK_ROWS, BLOCK_ROWS + 7])
def test_a_drain_of_blocks_after_a_few_rows_is_sealed_whole_and_reads_back_the_same(first):
    """Some rows drained, then more than two blocks at once: the mirror completes its
    staged block from the drain and seals the whole blocks after it as they came (not row
    by row); every column equals the telemetry's never drained."""
    n = first + 2 * BLOCK_ROWS + 123
    mirror = Telemetry()
    drained = _filled(n, drain_after=(first,), into=mirror)
    mirror.absorb(drained.drain())
    assert len(mirror._sealed) == n // BLOCK_ROWS and len(mirror._staged) == n % BLOCK_ROWS
    got, want = mirror.columns(), _filled(n).columns()
    for name in COLUMNS:
        assert np.array_equal(got[name], want[name], equal_nan=True), name


def test_a_telemetry_drained_first_after_rows_were_let_go_reads_on_from_there():
    """Rows released (a reader streamed them out) before the first drain: the mirror
    numbers its rows from the first kept one, with the state and sonar that held there."""
    robot, _ = _random_session(4)
    whole = robot.telemetry.copy()
    keep_from = BLOCK_ROWS + 5
    robot.telemetry.release(keep_from)
    first = robot.telemetry.first_row
    assert 0 < first <= keep_from
    mirror = Telemetry()
    mirror.absorb(robot.telemetry.drain())
    assert mirror.first_row == first and len(mirror) == len(whole)
    got, want = mirror.columns(first), whole.columns(first)
    for name in COLUMNS:
        assert np.array_equal(got[name], want[name], equal_nan=True), name


def test_contacts_and_frames_go_with_the_drain_they_came_in():
    t = Telemetry()
    mirror = Telemetry()
    frames = [(0.0, 0.0, 0.0), (10.0, 5.0, 1.0)]
    for i in range(5):
        row = [float(i)] * STORED_WIDTH
        row[STORED_WIDTH - 1] = math.nan
        t.frame_number(frames[i % 2])
        if i in (1, 3):
            t.note_contact(Contact(f"item {i}", 1.0 * i, 2.0, 3.0, 4.0, time_s=0.01 * i))
        t.append(tuple(row))
        if i % 2:
            mirror.absorb(t.drain())
    mirror.absorb(t.drain())
    assert [c.name for c in mirror.contacts] == ["item 1", "item 3"]
    assert mirror.contact_count == 2 and mirror.contacts_from(1)[0].name == "item 3"
    assert mirror._frames == t._frames and len(mirror._frames) == 5


def test_a_drain_given_out_of_order_is_refused():
    t = Telemetry()
    for i in range(3):
        t.append(tuple([float(i)] * STORED_WIDTH))
    first = t.drain()
    t.append(tuple([3.0] * STORED_WIDTH))
    second = t.drain()
    mirror = Telemetry()
    mirror.absorb(first)
    mirror.absorb(second)
    assert len(mirror) == 4
    with pytest.raises(ValueError, match="from row 3 given to a telemetry of 4 rows"):
        mirror.absorb(second)


def test_a_drain_of_part_rows_is_refused():
    with pytest.raises(ValueError, match="not whole rows"):
        TelemetryDrain(0, b"\x00" * (ROW.size + 1), (), (), (), (), 0)
