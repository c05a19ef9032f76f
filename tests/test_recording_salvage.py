"""A recording left by a killed run (no footer, maybe cut in the middle of a message) is
still replayed and viewed, with a warning that says what was read."""

from __future__ import annotations

import csv
import os
import signal
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.saving_runs import saving_patrol
from workbench.recording.files import partial_path
from workbench.recording.salvage import (
    MESSAGE_HEADER_BYTES,
    STREAM_HEADER_BYTES,
    STREAM_MAGIC,
    whole_messages_length,
)

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}
HEADER = b"RRF2" + bytes([0, 41, 0, 0]) + bytes([1, 2, 0, 0])


def _message(kind: int, payload: bytes) -> bytes:
    return struct.pack("<QQ", kind, len(payload)) + payload


def test_whole_messages_stop_before_a_message_cut_short():
    whole = HEADER + _message(1, b"a" * 10) + _message(2, b"b" * 30)
    assert whole_messages_length(whole) == len(whole)
    assert whole_messages_length(whole + _message(2, b"c" * 50)[:40]) == len(whole)
    assert whole_messages_length(whole + b"\x02\x00") == len(whole)  # a header cut short
    appended = whole + HEADER + _message(1, b"d")
    assert whole_messages_length(appended) == len(appended)
    assert whole_messages_length(b"PK\x03\x04" + whole) == 0  # not a recording at all
    assert whole_messages_length(HEADER[:8]) == 0


@pytest.fixture(scope="module")
def killed_recording(tmp_path_factory) -> Path:
    """A real recording of a run killed with SIGKILL while it was writing: over 10 MB, so
    that at least two whole telemetry messages (an entity's batch of 65,536 rows, up to
    about 4 MB) precede the kill. Recorded in process (``WORKBENCH_RECORDER=inline``): a
    run's own recording process closes the file whole when the run is killed
    (tests/test_recording_forked.py), so a file without its footer is what a run killed
    with its recording process (a power cut) leaves."""
    target = tmp_path_factory.mktemp("killed") / "patrol.rrd"
    path = partial_path(target)  # where a run writes until its recording is whole
    proc = saving_patrol(target, grown_bytes=10_000_000, env={"WORKBENCH_RECORDER": "inline"})
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not target.exists()  # never renamed into place: absent, not broken
    return path


def _message_spans(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of every whole message of a recording's bytes, in file order."""
    spans, offset = [], 0
    while offset + MESSAGE_HEADER_BYTES <= len(data):
        if data[offset:offset + 4] == STREAM_MAGIC:
            offset += STREAM_HEADER_BYTES
            continue
        _kind, length = struct.unpack("<QQ", data[offset:offset + MESSAGE_HEADER_BYTES])
        end = offset + MESSAGE_HEADER_BYTES + length
        if end > len(data):
            break
        spans.append((offset, end))
        offset = end
    return spans


@pytest.fixture
def replay_csv(workbench_cli):
    """``workbench replay RECORDING --csv OUT`` in this process: (the command, the rows)."""

    def replay(recording: Path, out: Path) -> tuple[subprocess.CompletedProcess[str],
                                                    list[dict[str, str]]]:
        done = workbench_cli("replay", str(recording), "--csv", str(out), cwd=ROOT)
        return done, _rows(out)

    return replay


def _rows(out: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(out.open())) if out.exists() else []


@pytest.fixture(scope="module")
def killed_rows(killed_recording, tmp_path_factory) -> list[dict[str, str]]:
    """The killed run's whole table, read once for the module through the reader that
    ``replay --csv`` uses (the command itself is tested on it below)."""
    from workbench.recording import isolated

    out = tmp_path_factory.mktemp("killed-csv") / "all.csv"
    isolated.write_csv(killed_recording, out)
    return _rows(out)


def test_a_killed_runs_recording_is_replayed_with_a_warning(killed_recording, tmp_path,
                                                           replay_csv, killed_rows):
    done, rows = replay_csv(killed_recording, tmp_path / "killed.csv")
    assert done.returncode == 0, done.stderr
    assert "workbench: warning: " in done.stderr and "killed" in done.stderr
    assert "Traceback" not in done.stderr and "RerunWarning" not in done.stderr
    times = np.array([float(r["time_s"]) for r in rows])
    assert len(rows) > 1000 and (np.diff(times) > 0).all()
    assert rows == killed_rows  # the command writes what its reader reads


def test_a_recording_cut_in_the_middle_of_a_message_is_read_up_to_it(killed_recording,
                                                                     tmp_path, replay_csv,
                                                                     killed_rows):
    data = killed_recording.read_bytes()
    # cut in the middle of the second telemetry batch (not at a fixed fraction of the file:
    # a batch's message is up to about 4 MB, and where the kill fell decides how many were written)
    spans = _message_spans(data)
    batches = [(start, end) for start, end in spans if end - start > 100_000]
    assert len(batches) >= 2 and spans[-1][0] > batches[1][0], spans  # more after it
    start, end = batches[1]
    cut_at = (start + end) // 2
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[:cut_at])
    assert whole_messages_length(cut.read_bytes()) == start  # ends mid-message
    done, rows = replay_csv(cut, tmp_path / "cut.csv")
    assert done.returncode == 0, done.stderr
    assert "ends in the middle of a message" in done.stderr
    all_rows = killed_rows
    assert 100 < len(rows) < len(all_rows)
    # what was read is what was recorded; an entity whose last batch was cut off is blank
    # in the last rows (its values arrive in batches of ticks, not with every tick)
    full_at = {r["time_s"]: r for r in all_rows}
    for cut_row in rows:
        full_row = full_at[cut_row["time_s"]]  # every time read is a time recorded
        assert all(v in ("", full_row[k]) for k, v in cut_row.items()), cut_row
    # the entities of the batches before the cut were read whole
    assert sum(1 for r in rows if r["true_x_cm"]) > 100


def test_a_recording_cut_short_is_viewed_from_its_whole_messages(killed_recording, tmp_path,
                                                                 workbench_cli):
    from tests.test_recording_view import _ensure_vulkan_driver

    pil = pytest.importorskip("PIL.Image")
    _ensure_vulkan_driver()
    data = killed_recording.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[:len(data) // 3])
    png = tmp_path / "cut.png"
    done = workbench_cli("view", str(cut), "--screenshot", str(png), cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "ends in the middle of a message" in done.stderr
    rgb = np.asarray(pil.open(png).convert("RGB")).astype(int)
    robot = (rgb[..., 2] - rgb[..., 0] > 100) & (rgb[..., 2] > 140)  # robot 1's blue
    assert robot.sum() > 400, "the robot's trail is not drawn"
