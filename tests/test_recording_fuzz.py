"""Damaged recordings through replay and view: each gives a result or one line that names the
file and says what is wrong, never a traceback or a decoder crash, in bounded time.

The base is a small real recording committed beside the tests (tests/data/
recording_fuzz_base.rrd: ``GO 30 0 0 -10`` then ``STOP 30 20 90`` on the paper profile, seed
3, next to a wall and a pillar), so that a seed gives the same damaged files every time
(a fresh recording differs in its row ids and clocks). The damage is seeded: truncation, bit
flips, bytes overwritten, zeroed, deleted or repeated, and spliced garbage. Regenerate the
base with ``python -m tests.test_recording_fuzz`` when rerun's file format changes.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from workbench.recording import isolated

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "tests" / "data" / "recording_fuzz_base.rrd"
SEED = 20260
TRIES = 120
BUDGET_S = 30.0  # per file: a reader that takes longer counts as hung


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    """One seeded damage of ``data``."""
    b = bytearray(data)
    kind = int(rng.integers(7))
    i = int(rng.integers(len(b)))
    n = int(rng.integers(1, 512))
    if kind == 0:
        return bytes(b[:i])  # cut short
    if kind == 1:
        for _ in range(int(rng.integers(1, 9))):
            j = int(rng.integers(len(b)))
            b[j] ^= 1 << int(rng.integers(8))
    elif kind == 2:
        b[i:i + n] = rng.bytes(n)
    elif kind == 3:
        b[i:i + n] = bytes(n)
    elif kind == 4:
        del b[i:i + n]
    elif kind == 5:
        j = int(rng.integers(len(b)))
        b[i:i] = b[j:j + n]
    else:
        b[i:i] = rng.bytes(n)
    return bytes(b)


def damaged_files(directory: Path, tries: int = TRIES, seed: int = SEED) -> list[Path]:
    rng = np.random.default_rng(seed)
    data = BASE.read_bytes()
    files = []
    for k in range(tries):
        path = directory / f"damaged-{k:03d}.rrd"
        path.write_bytes(mutate(data, rng))
        files.append(path)
    return files


def clean_error(message: str, path: Path) -> bool:
    """One line that names the file, with nothing of a traceback or a Rust panic."""
    return ("\n" not in message.strip() and message.startswith(str(path)) and
            "Traceback" not in message and "panicked" not in message)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    files = damaged_files(tmp_path_factory.mktemp("fuzz"))
    return files, isolated.run("summary", files, budget_s=BUDGET_S)


def test_the_base_recording_reads_whole(tmp_path):
    outcome = isolated.summary(BASE)
    assert outcome.note is None
    assert "robot 1: " in outcome.data["text"] and "console: 3 lines" in outcome.data["text"]


def test_every_damaged_recording_gives_a_summary_or_one_clean_line(campaign):
    files, outcomes = campaign
    assert len(outcomes) == len(files)
    read = [o for o in outcomes if o.ok]
    refused = [o for o in outcomes if not o.ok]
    for o in read:
        assert o.data["text"].startswith(f"{o.file}: ")
    for o in refused:
        assert clean_error(o.error or "", o.file), o.error
        assert "took longer" not in (o.error or "")  # nothing hung
    assert read and refused  # the damage is of both kinds: some harmless, some fatal


def test_a_file_that_crashes_rerun_s_decoder_is_one_line_from_the_cli(campaign, workbench_cli):
    """Some damage makes rerun's decoder panic (abort the process): only its child dies."""
    _, outcomes = campaign
    crashed = [o for o in outcomes if "crashed" in (o.error or "")]
    if not crashed:
        pytest.skip("this rerun's decoder survives every file of the campaign")
    done = workbench_cli("replay", str(crashed[0].file))
    code, out, err = done.returncode, done.stdout, done.stderr
    assert code == 1 and out == ""
    assert err.splitlines() == [f"workbench: error: {crashed[0].error}"]
    assert "rerun's decoder crashed on it: " in err


@pytest.mark.parametrize("csv", [False, True])
def test_replay_of_damaged_files_exits_0_or_1_with_one_line(campaign, tmp_path, workbench_cli,
                                                            csv):
    _, outcomes = campaign
    picked = [o for o in outcomes if o.ok][csv:csv + 1] + \
        [o for o in outcomes if not o.ok][csv:csv + 1]
    for o in picked:
        out = tmp_path / f"{o.file.stem}.csv"
        done = workbench_cli("replay", str(o.file), *(["--csv", str(out)] if csv else []))
        code, stdout, err = done.returncode, done.stdout, done.stderr
        errors = [ln for ln in err.splitlines() if not ln.startswith("workbench: warning:")]
        if o.ok:
            assert code == 0 and errors == [], err
            assert out.stat().st_size > 0 if csv else stdout.startswith(f"{o.file}: ")
        else:
            assert code == 1 and errors == [f"workbench: error: {o.error}"]
            assert not out.exists()


def test_view_screenshot_refuses_a_damaged_file_at_once(campaign, tmp_path, workbench_cli):
    """The check runs before any viewer starts: no abort, no 90 s wait."""
    files, _ = campaign
    checked = isolated.run("check", files[:20], budget_s=BUDGET_S)
    refused = [o for o in checked if not o.ok][:1]
    assert refused
    for o in refused:
        png = tmp_path / f"{o.file.stem}.png"
        done = workbench_cli("view", str(o.file), "--screenshot", str(png))
        code, _, err = done.returncode, done.stdout, done.stderr
        assert code == 1 and err.splitlines() == [f"workbench: error: {o.error}"]
        assert not png.exists()


@pytest.mark.parametrize("name,content", [
    ("empty.rrd", b""),
    ("foreign.rrd", b"\x89PNG\r\n\x1a\n" + bytes(200)),
    ("header-only.rrd", b"RRF2\x00\x29\x00\x00\x01\x02\x00\x00"),
])
def test_empty_foreign_and_hollow_files_are_one_line(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    outcome = isolated.run("check", [path], budget_s=BUDGET_S)[0]
    assert not outcome.ok and clean_error(outcome.error or "", path), outcome.error


def test_devices_and_directories_are_refused_without_reading(tmp_path):
    for path in (Path("/dev/zero"), tmp_path):
        outcome = isolated.run("summary", [path])[0]
        assert not outcome.ok and clean_error(outcome.error or "", path), outcome.error
        assert "regular file" in (outcome.error or "") or "directory" in (outcome.error or "")


def _record_base(path: Path) -> None:
    from robot import commands as c
    from workbench.layout import Circle, Layout, Segment
    from workbench.recording.recorder import SessionRecorder
    from workbench.runner import make_session

    session = make_session(["1=sim"], profile="paper", seed=3, max_s=1e6)
    session.layout = Layout("fuzz", (Segment(1, -20, 60, 80, 60), Circle(2, 60, -30, 8)))
    session.handles[1].see(session.layout.to_obstacles())
    recorder = SessionRecorder.open(save=path, name="fuzz-base")
    recorder.attach(session)
    try:
        session.execute([(1, c.Logon()), (1, c.Go(300.0, 0.0, 0.0, -100.0)),
                         (1, c.Stop(300.0, 200.0, math.pi / 2))])
    finally:
        recorder.close()


if __name__ == "__main__":
    os.environ.setdefault("RERUN_ANALYTICS", "false")
    _record_base(BASE)
    print(f"wrote {BASE}")
