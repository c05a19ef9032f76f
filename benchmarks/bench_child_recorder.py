"""Design experiment for issue 16's recording figure: a recorder in a forked child process.

    python benchmarks/bench_child_recorder.py [--repeats 5]

The long square (100 laps, ideal profile, as ``bench_recording.py overhead``) three ways,
interleaved, best of ``--repeats``: the session alone (no telemetry), recorded by
``SessionRecorder`` in process, and recorded by a prototype whose child process (forked at
open, so rerun is imported already; rerun cleans its state up in a forked child) holds a
mirror of the robot's telemetry and a ``RobotStreams`` of its own. Every 4,096 steps the
session's thread ships the newly sealed telemetry blocks, its state and sonar change logs
and its path frames through a pipe (pickled), and the child filters, converts and sends them
to its file on the other core; at close the staged rows go too, and the parent waits until
the child has committed the file. Prints wall and main-thread time and their ratios to the
session alone, measured in this one run.

A prototype, not the product: the child records the robot's streams only (no console log,
reference paths, grid or blueprint: its file is about 10 % smaller), knows one simulated
robot, and has none of the recorder's handling of errors, interrupts, live viewers or serial
robots. It measures what that route would buy (docs/recording.md, "Round 7").
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import tempfile
import time
from multiprocessing import get_context
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from robot import commands as c
from robot.telemetry import BLOCK_ROWS, Telemetry
from workbench.runner import make_session

SQUARE = [c.Go(1000.0, 0.0, 0.0, -200.0), *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
          c.Stop(0.0, 0.0, -math.pi / 2)]
STREAM = [(1, c.Logon())] + [(1, cmd) for _ in range(100) for cmd in SQUARE]


def child_main(conn: Connection, path: Path, body: Any) -> None:
    """The child: a recording file, a telemetry mirror fed from the pipe, one robot's
    streams sent at each shipment; at "close" the held rows, the footer and the commit."""
    from workbench.recording import entities as ent
    from workbench.recording.recorder import SessionRecorder
    from workbench.recording.robot_streams import RobotStreams

    recorder = SessionRecorder.open(save=path)
    rec = recorder.rec
    mirror = Telemetry()

    class Handle:  # what RobotStreams asks of a robot's handle
        def telemetry(self) -> Telemetry:
            return mirror

        def body(self) -> Any:
            return body

    streams = RobotStreams(1, Handle(), recorder.kit)  # type: ignore[arg-type]
    ent.log_world_frame(rec)
    ent.log_robot_styles(rec, 1, streams.body_cm, wheels=True)
    while True:
        kind, (blocks, staged, state, sonar, frames) = pickle.loads(conn.recv_bytes())
        mirror._sealed.extend(blocks)
        mirror._staged = staged
        mirror._state.rows, mirror._state.values = state
        mirror._sonar.rows, mirror._sonar.values = sonar
        mirror._frames, mirror._frame_table = frames, None
        streams.send(rec, lambda _t: None, False)
        if kind == "close":
            streams.close(rec)
            rec.flush(timeout_sec=5.0)
            rec.disconnect()
            assert recorder.file is not None
            recorder.file.commit()
            conn.send_bytes(b"done")
            return


class ChildRecorder:
    """The parent's side: fork the child at open, ship telemetry every BLOCK_ROWS steps."""

    def __init__(self, path: Path, body: Any) -> None:
        ctx = get_context("fork")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=child_main, args=(child, path, body), daemon=True)
        self.proc.start()
        self.shipped = 0  # sealed blocks shipped so far

    def attach(self, session: Any) -> None:
        self.session = session
        self.tel = session.handles[1].telemetry()
        session.call_after(BLOCK_ROWS, self._due)

    def _ship(self, kind: str) -> None:
        tel = self.tel
        len(tel)  # seals the full blocks
        new = tel._sealed[self.shipped:]
        self.shipped = len(tel._sealed)
        staged = list(tel._staged) if kind == "close" else []
        payload = (new, staged, (tel._state.rows, tel._state.values),
                   (tel._sonar.rows, tel._sonar.values), tel._frames)
        self.conn.send_bytes(pickle.dumps((kind, payload), protocol=5))

    def _due(self, session: Any) -> None:
        self._ship("batch")
        session.call_after(BLOCK_ROWS, self._due)

    def close(self) -> None:
        self.session.cancel_calls(self._due)
        self._ship("close")
        self.conn.recv_bytes()
        self.proc.join()


def run(mode: str, path: Path) -> tuple[float, float]:
    """(wall s, session thread's CPU s) of one session: ``alone``, ``recorder`` or
    ``child``, from the start of the session until the file is in place."""
    session: Any = make_session(["1=sim"], profile="ideal", seed=0, max_s=1e6,
                                record=mode != "alone")
    recorder: Any = None
    if mode == "child":
        recorder = ChildRecorder(path, session.handles[1].body())
        recorder.attach(session)
    elif mode == "recorder":
        from workbench.recording.recorder import SessionRecorder

        recorder = SessionRecorder.open(save=path)
        recorder.attach(session)
    t0, m0 = time.perf_counter(), time.thread_time()
    try:
        session.execute(STREAM)
    finally:
        if recorder:
            recorder.close()
    return time.perf_counter() - t0, time.thread_time() - m0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    repeats = ap.parse_args().repeats
    import rerun  # noqa: F401  (the parent has rerun imported, as a recording CLI has)

    tmp = Path(tempfile.mkdtemp())
    print(f"load average {os.getloadavg()[0]:.2f} at start")
    run("recorder", tmp / "warm.rrd")
    run("child", tmp / "warm-child.rrd")
    results: dict[str, list[tuple[float, float]]] = {m: [] for m in ("alone", "recorder",
                                                                      "child")}
    for i in range(repeats):  # interleaved, so the machine's load hits all alike
        for mode, got in results.items():
            got.append(run(mode, tmp / f"{mode}-{i}.rrd"))
    alone = min(w for w, _ in results["alone"])
    for mode, got in results.items():
        wall, main_s = min(w for w, _ in got), min(m for _, m in got)
        print(f"  {mode:9s} wall {wall:.3f} s ({wall / alone:.2f}x)  main thread "
              f"{main_s:.3f} s ({main_s / alone:.2f}x)")
    sizes = {p.name: p.stat().st_size for p in sorted(tmp.glob(f"*-{repeats - 1}.rrd"))}
    print(f"  file sizes (the last run): {sizes}")
    t = time.perf_counter()
    probe = ChildRecorder(tmp / "probe.rrd", None)
    print(f"  forking the child: {(time.perf_counter() - t) * 1e3:.1f} ms")
    probe.proc.kill()
    print(f"load average {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
