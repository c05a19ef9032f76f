"""What recording costs: time beside the session alone, bytes while idle, memory of big trials.

    python benchmarks/bench_recording.py overhead [--laps 100] [--repeats 5] [--batch-rows N]
        [--overwrite]
    python benchmarks/bench_recording.py send [--laps 100] [--repeats 7] [--batch-rows 65536[,...]]
    python benchmarks/bench_recording.py run [--repeats 3] [--workbench PATH]
    python benchmarks/bench_recording.py idle [--seconds 60] [--workbench PATH]
    python benchmarks/bench_recording.py trial [--n 10000] [--workbench PATH]
    python benchmarks/bench_recording.py fuzz [--tries 1005] [--seed 14] [--cli 40]

overhead: one simulated robot (ideal profile) drives the square ``--laps`` times: the session
alone (keeping no telemetry, as ``workbench run`` without ``--save`` does), the same keeping
its per-tick telemetry, recorded in process by a ``SessionRecorder`` to a file (a new one
each time; ``--overwrite``: over the last run's, so that closing also deletes it), and
recorded in a child process by a ``ForkedRecorder`` (what ``workbench run --save`` uses);
interleaved so that the machine's load hits all alike, best of ``--repeats``, each timed from
the first step to the file closed and in place. Prints the wall and CPU time (CPU counts
rerun's own threads and the child too) and the ratios, measured in this one run. The library is the
one importable here: run this file with another checkout's Python to measure that checkout.

send: the recorder's send path alone, with nothing ticking beside it: the square's
telemetry (``--laps`` laps) handed to a recorder's ``RobotStreams`` ``--batch-rows`` rows at a
time, each batch sent to a file; the CPU time of the thread in it per row, and the part of it
in rerun's ``send_columns`` and ``log``. Given several sizes (``--batch-rows
1024,4096,16384,65536``, interleaved), also the fixed cost of a batch and the cost of a row,
fitted to them.

run: ``workbench run benchmarks/long_square.rob --profile ideal`` (the square 100 times) as
a user runs it, a child process each, with and without ``--save``, interleaved, best of
``--repeats``: wall and CPU time (user + system, every thread, the imports included).

idle: a real ``workbench console --save`` on a pseudo-terminal (so it runs on the wall
clock, as a person's console does), robot 1 logged on and left alone for ``--seconds``;
prints the bytes per second the recording grows (after the first 10 s) and the console's
resident memory at the start and the end of that stretch.

trial: ``workbench trial lane-change --n N --save`` in a child; prints its wall time, its
peak resident memory and the recording's size.

fuzz: ``--tries`` seeded damaged copies of the fuzz test's base recording (the damage of
tests/test_recording_fuzz.py, another seed) through what ``replay`` and ``view`` run: the
child-process reader's summary (``replay``) and full decode (``view``, ``view
--screenshot``); then ``--cli`` of them, every one that crashed rerun's decoder first,
through ``workbench replay`` itself (in this process, as a user's command line). Prints the
tally: read, refused in one clean line, failures (a traceback, a panic, more than one line,
a line not naming the file, a hang).

Every part prints the load average, since the machine is shared.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import pty
import resource
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.1f} (5 min {five:.1f}) on {os.cpu_count()} CPUs"


# ---------------------------------------------------------------------- overhead


def overhead(laps: int, repeats: int, batch_rows: int | None = None,
             overwrite: bool = False) -> None:
    import math

    from robot import commands as c

    square = [c.Go(1000.0, 0.0, 0.0, -200.0),
              *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
              c.Stop(0.0, 0.0, -math.pi / 2)]
    runs = _OverheadRuns([(1, c.Logon())] + [(1, cmd) for _ in range(laps) for cmd in square],
                         batch_rows)
    kinds = ["alone", "telemetry", "recorded"] + (["forked"] if runs.forked_class else [])
    cases: dict[str, list[tuple[float, float, float, float]]] = {k: [] for k in kinds}
    with tempfile.TemporaryDirectory() as tmp:
        save = Path(tmp) / "bench.rrd"
        runs.run("recorded", save)  # warm-up: imports, first file
        if runs.forked_class:
            runs.run("forked", Path(tmp) / "bench-forked.rrd")  # and the child's fork
        for i in range(repeats):  # interleaved, so the machine's load hits all alike
            if not overwrite:  # a new file each time: not the time to delete the last one
                save.unlink()
                save = Path(tmp) / f"bench-{i}.rrd"
            for kind in kinds:
                path = {"recorded": save, "forked": Path(tmp) / f"bench-forked-{i}.rrd"}
                cases[kind].append(runs.run(kind, path.get(kind)))
        size = save.stat().st_size
    _print_overhead(laps, repeats, cases, size, runs)


class _OverheadRuns:
    """One run of the square each call, as ``kind``: ``alone``, ``telemetry``,
    ``recorded`` (in process) or ``forked`` (in the child); what the recorded runs' closes
    took, kept."""

    def __init__(self, stream: list[Any], batch_rows: int | None) -> None:
        from workbench.recording.recorder import SessionRecorder

        self.stream = stream
        self.options = {} if batch_rows is None else {"batch_rows": batch_rows}
        self.inline_class = SessionRecorder
        try:  # a checkout that records saved sessions in a child process
            from workbench.recording.forked import ForkedRecorder
            self.forked_class: Any = ForkedRecorder
        except ImportError:
            self.forked_class = None
        self.in_rerun: list[float] = []  # per run in process: its thread's time in rerun
        self.tails: list[dict[str, float]] = []  # per run in process: the tail and its parts
        self.forked_tails: list[float] = []  # per run in the child: the tail

    def session(self, telemetry: bool) -> Any:
        from workbench.runner import make_session

        try:  # a checkout whose unrecorded sessions keep no telemetry
            return make_session(["1=sim"], profile="ideal", seed=0, max_s=1e6,
                                record=telemetry)
        except TypeError:  # an older one: every simulated robot keeps it
            return make_session(["1=sim"], profile="ideal", seed=0, max_s=1e6)

    def run(self, kind: str, save: Path | None) -> tuple[float, float, float, float]:
        """(simulated s, wall s, CPU s of every thread and the child, main thread's CPU s)
        from the first step to the file closed and in place."""
        s = self.session(kind != "alone")
        recorder: Any = None
        if kind == "forked":
            recorder = self.forked_class.open(save=save)
        elif kind == "recorded":
            recorder = self.inline_class.open(save=save, **self.options)
            recorder.rec.spent = _time_calls(recorder.rec, ("send_columns", "log",
                                                            "send_blueprint"))
        if recorder:
            recorder.attach(s)
        child0 = _child_cpu(recorder) if kind == "forked" else 0.0
        t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
        try:
            s.execute(self.stream)
        finally:
            if recorder:
                self._close(kind, recorder)
        cpu = time.process_time() - c0
        if kind == "forked":
            cpu += _child_cpu(recorder) - child0
        return (s.now_s, time.perf_counter() - t0, cpu, time.thread_time() - m0)

    def _close(self, kind: str, recorder: Any) -> None:
        tail = {"last_tick": time.perf_counter()}
        if kind == "recorded":
            _timing_close(recorder, tail)
        recorder.close()
        tail["closed"] = time.perf_counter()
        if kind == "forked":
            self.forked_tails.append(tail["closed"] - tail["last_tick"])
        else:
            self.in_rerun.append(recorder.rec.spent[0])
            self.tails.append(tail)


def _print_overhead(laps: int, repeats: int,
                    cases: dict[str, list[tuple[float, float, float, float]]], size: int,
                    runs: _OverheadRuns) -> None:
    sim_s = cases["alone"][0][0]
    wall = {k: min(r[1] for r in v) for k, v in cases.items()}
    cpu = {k: min(r[2] for r in v) for k, v in cases.items()}
    main = {k: min(r[3] for r in v) for k, v in cases.items()}
    print(f"overhead: the square x{laps} ({sim_s:.0f} s simulated, {round(sim_s / 0.01)} "
          f"ticks), best of {repeats}, {load()}")
    labels = {"alone": "session alone (no telemetry, as `run` without --save)",
              "telemetry": "session keeping its telemetry, not recorded",
              "recorded": "recorded in process (SessionRecorder)",
              "forked": "recorded in a child (ForkedRecorder: `run --save`)"}
    for key in cases:
        print(f"  {labels[key]:54s} wall {wall[key]:6.3f} s  cpu {cpu[key]:6.3f} s  "
              f"main thread {main[key]:6.3f} s")
    print(f"  file {size / 1e6:.2f} MB ({size / (sim_s / 0.01):.0f} B per tick)")
    for key in ("recorded", "forked"):
        for base in ("alone", "telemetry") if key in cases else ():
            print(f"  {key:8s} / {base:9s}: wall {wall[key] / wall[base]:.2f}x, "
                  f"cpu {cpu[key] / cpu[base]:.2f}x, main thread "
                  f"{main[key] / main[base]:.2f}x")
    print("  (main thread: the session's own thread; cpu: every thread, the child's too; "
          "rerun encodes and writes on threads of its own, in parallel on a free core)")
    ticks = sim_s / 0.01
    rerun_main = min(runs.in_rerun[1:])
    parts = {"the telemetry row (kept, not recorded - alone)":
             main["telemetry"] - main["alone"],
             "the recorder's own work (main thread, outside rerun)":
             main["recorded"] - main["telemetry"] - rerun_main,
             "rerun's calls on the session's thread": rerun_main,
             "rerun's own threads (cpu - main thread)":
             (cpu["recorded"] - main["recorded"]) - (cpu["telemetry"] - main["telemetry"])}
    print(f"  where a run recorded in process spends its time beyond the session alone "
          f"({main['alone']:.3f} s, {main['alone'] / ticks * 1e6:.2f} us a tick):")
    for label, seconds in parts.items():
        print(f"    {label:54s} {seconds:6.3f} s  {seconds / ticks * 1e6:5.2f} us a tick  "
              f"{seconds / main['alone']:5.1%} of alone")
    _print_tail(runs.tails[1:])  # not the warm-up's
    if runs.forked_tails:
        spans = sorted(runs.forked_tails[1:])
        print(f"  recorded in a child: the tail at close, median of {len(spans)}: "
              f"{spans[len(spans) // 2] * 1e3:.1f} ms (the last rows sent, converted and "
              "sent to rerun in the child, the footer, the rename)")


def _child_cpu(recorder: Any) -> float:
    """The CPU seconds (user + system) the recording child of ``recorder`` has used."""
    fields = Path(f"/proc/{recorder.server.pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _time_calls(rec: Any, names: tuple[str, ...]) -> list[float]:
    """Time the stream's methods ``names`` on the calling thread's CPU clock: the list
    returned holds the seconds spent in them and the number of calls, as they go."""
    spent = [0.0, 0.0]
    for name in names:
        call = getattr(rec, name)

        def timed(*args: Any, _call: Any = call, **kwargs: Any) -> Any:
            t = time.thread_time()
            try:
                return _call(*args, **kwargs)
            finally:
                spent[0] += time.thread_time() - t
                spent[1] += 1

        setattr(rec, name, timed)
    return spent


def _timing_close(recorder: Any, tail: dict[str, float]) -> None:
    """Note when close's parts end: the last batch sent (the session's thread), rerun's
    threads done with what was sent (``rec.flush``), the sinks closed (``disconnect``),
    the file made durable and renamed (``commit``)."""
    def noted(obj: Any, name: str, key: str) -> None:
        call = getattr(obj, name)

        def timed(*args: Any, _call: Any = call, **kwargs: Any) -> Any:
            tail.setdefault(key + "_from", time.perf_counter())
            try:
                return _call(*args, **kwargs)
            finally:
                tail[key] = time.perf_counter()

        setattr(obj, name, timed)
    noted(recorder.rec, "flush", "rerun_flush")
    noted(recorder.rec, "disconnect", "disconnect")
    if recorder.file is not None:
        noted(recorder.file, "commit", "commit")


def _print_tail(measured: list[dict[str, float]]) -> None:
    """The wall time from a recorded session's last tick to its file closed and in place,
    and its parts (:func:`_timing_close`), medians over the runs."""

    def median_ms(start: str, end: str) -> float:
        spans = sorted(t[end] - t[start] for t in measured)
        return spans[len(spans) // 2] * 1e3

    print(f"  the tail at close, median of {len(measured)}: {median_ms('last_tick', 'closed'):.1f}"
          f" ms from the last tick to the file closed and in place; of it")
    steps = (("last_tick", "rerun_flush_from", "the last batch sent (the session's thread)"),
             ("rerun_flush_from", "rerun_flush", "waiting for rerun's threads (rec.flush)"),
             ("rerun_flush", "disconnect", "closing the sinks (rec.disconnect: the footer)"),
             ("disconnect", "closed", "making the file durable and renaming it (commit)"))
    for start, end, label in steps:
        print(f"    {label:54s} {median_ms(start, end):6.1f} ms")


# ---------------------------------------------------------------------- send


def send_path(laps: int, repeats: int, sizes: list[int]) -> None:
    """The recorder's send path alone (no session ticking beside it): the square's telemetry
    handed to a ``RobotStreams`` each of ``sizes`` rows at a time, each batch sent to a file;
    the session thread's CPU time in it, and in rerun's calls. With several sizes, the fixed
    cost of a batch and the cost of a row fitted to them (least squares)."""
    import math

    from robot import commands as c
    from robot.telemetry import Telemetry
    from workbench.recording.recorder import SessionRecorder
    from workbench.recording.robot_streams import RobotStreams
    from workbench.runner import make_session

    square = [c.Go(1000.0, 0.0, 0.0, -200.0),
              *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
              c.Stop(0.0, 0.0, -math.pi / 2)]
    s: Any = make_session(["1=sim"], profile="ideal", seed=0, max_s=1e6, record=True)
    s.execute([(1, c.Logon())] + [(1, cmd) for _ in range(laps) for cmd in square])
    source = s.handles[1]
    rows = [tuple(r) for r in source.telemetry().stored().tolist()]

    class Handle:  # what RobotStreams asks of a robot's handle
        def __init__(self, telemetry: Telemetry) -> None:
            self._telemetry = telemetry

        def telemetry(self) -> Telemetry:
            return self._telemetry

        def body(self) -> Any:
            return source.body()

    def one(path: Path, batch_rows: int) -> tuple[float, float, int]:
        recorder = SessionRecorder.open(save=path)
        rec = recorder.rec
        spent = _time_calls(rec, ("send_columns", "log"))
        tel = Telemetry()
        tel._frames = list(source.telemetry()._frames)  # the frames the rows number
        streams = RobotStreams(1, Handle(tel))
        total = 0.0
        for start in range(0, len(rows), batch_rows):
            for row in rows[start:start + batch_rows]:
                tel.append(row)
            t = time.thread_time()
            streams.send(rec, lambda _t: None, False)
            total += time.thread_time() - t
        t = time.thread_time()
        streams.close(rec)
        total += time.thread_time() - t
        recorder.close()
        return total, spent[0], int(spent[1])

    n = len(rows)
    results: dict[int, tuple[float, float, int]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        one(Path(tmp) / "warm.rrd", sizes[0])
        runs: dict[int, list[tuple[float, float, int]]] = {size: [] for size in sizes}
        for i in range(repeats):  # interleaved, so the machine's load hits all alike
            for size in sizes:
                runs[size].append(one(Path(tmp) / f"{i}-{size}.rrd", size))
        for size, got in runs.items():
            results[size] = (min(r[0] for r in got), min(r[1] for r in got), got[0][2])
    print(f"send: the square x{laps}'s telemetry ({n} rows) sent in batches, best of {repeats}, "
          f"interleaved, {load()}")
    batches = {size: math.ceil(n / size) for size in sizes}
    for size, (total, in_rerun, calls) in results.items():
        print(f"  {size:6d} rows a batch ({batches[size]:3d} batches): send path "
              f"{total * 1e3:6.1f} ms ({total / n * 1e6:.3f} us a row), of it rerun's calls "
              f"{in_rerun * 1e3:5.1f} ms ({in_rerun / n * 1e6:.3f} us; {calls} calls, "
              f"{calls / batches[size]:.1f} a batch), the rest {(total - in_rerun) / n * 1e6:.3f}"
              " us a row")
    if len(sizes) > 1:  # total = batches * fixed + rows * per_row: per_row is common to all
        for label, k in (("send path", 0), ("rerun's calls", 1)):
            xs = [batches[size] for size in sizes]
            ys = [results[size][k] for size in sizes]
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            slope = (sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True))
                     / sum((x - mx) ** 2 for x in xs))
            per_row = (my - slope * mx) / n
            calls = results[sizes[0]][2] / batches[sizes[0]]
            print(f"  fitted, {label}: {slope * 1e3:.3f} ms a batch ({slope / calls * 1e6:.0f} us "
                  f"per rerun call, {calls:.1f} calls a batch) + {per_row * 1e6:.3f} us a row")


# ---------------------------------------------------------------------- run

LONG_PROGRAM = ROOT / "benchmarks" / "long_square.rob"


def _timed_child(argv: list[str], cwd: str) -> tuple[float, float]:
    """Wall seconds of one child process (until it exits: its recording is in place then),
    and the CPU seconds (user + system) of it and of the processes it left behind (a
    recording child, which ends once the run has: this process is made their subreaper, so
    they are reaped here and counted)."""
    _become_subreaper()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, env=ENV, cwd=cwd, capture_output=True, check=True)
    wall = time.perf_counter() - t0
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:  # the orphans it left, once they end
        try:
            reaped, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            break  # none left
        if not reaped:
            time.sleep(0.01)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _become_subreaper() -> None:
    """Orphaned descendants become this process's children (Linux ``PR_SET_CHILD_SUBREAPER``;
    elsewhere a no-op: their CPU then goes uncounted)."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER


def run_cli(repeats: int, exe: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        plain = [exe, "run", str(LONG_PROGRAM), "--profile", "ideal"]
        saved = [*plain, "--save", str(Path(tmp) / "long.rrd")]
        _timed_child(saved, tmp)  # warm-up: the page cache, rerun's first import
        times: dict[str, list[tuple[float, float]]] = {"plain": [], "saved": []}
        for _ in range(repeats):
            times["plain"].append(_timed_child(plain, tmp))
            times["saved"].append(_timed_child(saved, tmp))
        size = (Path(tmp) / "long.rrd").stat().st_size
    wall = {k: min(w for w, _ in v) for k, v in times.items()}
    cpu = {k: min(c for _, c in v) for k, v in times.items()}
    print(f"run: `workbench run {LONG_PROGRAM.relative_to(ROOT)} --profile ideal` with and "
          f"without --save, best of {repeats}, {load()}")
    print(f"  without --save  wall {wall['plain']:6.2f} s  cpu {cpu['plain']:6.2f} s")
    print(f"  with --save     wall {wall['saved']:6.2f} s  cpu {cpu['saved']:6.2f} s  "
          f"({size / 1e6:.1f} MB)")
    print(f"  with / without: wall {wall['saved'] / wall['plain']:.2f}x, "
          f"cpu {cpu['saved'] / cpu['plain']:.2f}x (both include the start-up: imports, "
          "rerun's for --save, in the recording child where there is one; its CPU counted)")


# ---------------------------------------------------------------------- idle


def _rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def _recording_size(target: Path) -> int:
    """The bytes written so far: the partial file while a run writes (this checkout) or the
    target itself (a checkout that writes in place)."""
    partial = target.with_name(target.stem + ".partial.rrd")
    return max((p.stat().st_size for p in (target, partial) if p.exists()), default=0)


def idle(seconds: float, exe: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "idle.rrd"
        master, slave = pty.openpty()
        proc = subprocess.Popen([exe, "console", "--save", str(target)], stdin=slave,
                                stdout=slave, stderr=slave, env=ENV, cwd=tmp,
                                close_fds=True, start_new_session=True)
        os.close(slave)
        stop = threading.Event()

        def drain() -> None:  # the console's screen output, read and dropped
            while not stop.is_set():
                ready, _, _ = select.select([master], [], [], 0.2)
                if ready:
                    try:
                        os.read(master, 65536)
                    except OSError:
                        return

        reader = threading.Thread(target=drain, daemon=True)
        reader.start()
        try:
            deadline = time.monotonic() + 60
            while _recording_size(target) == 0 and time.monotonic() < deadline:
                time.sleep(0.2)
            os.write(master, b"LOGON 1\r")
            time.sleep(10.0)  # the console is up and the robot at rest
            size0, rss0, t0 = _recording_size(target), _rss_kb(proc.pid), time.monotonic()
            time.sleep(seconds)
            size1, rss1, t1 = _recording_size(target), _rss_kb(proc.pid), time.monotonic()
            os.write(master, b"EXIT\r")
            proc.wait(timeout=60)
        finally:
            stop.set()
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            os.close(master)
        final = target.stat().st_size if target.exists() else 0
    rate = (size1 - size0) / (t1 - t0)
    print(f"idle: `{exe} console --save` with robot 1 logged on, left alone "
          f"{t1 - t0:.0f} s, {load()}")
    print(f"  recording grew {size1 - size0} bytes: {rate:.1f} B/s "
          f"({rate * 3600 / 1e6:.2f} MB an hour); {final} bytes after EXIT")
    print(f"  console memory {rss0 / 1024:.1f} MB -> {rss1 / 1024:.1f} MB "
          f"({(rss1 - rss0) / 1024 / (t1 - t0) * 3600:+.1f} MB an hour)")


# ---------------------------------------------------------------------- trial


def trial(n: int, exe: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        save = Path(tmp) / "trial.rrd"
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        t0 = time.perf_counter()
        done = subprocess.run([exe, "trial", "lane-change", "--n", str(n), "--save", str(save),
                               "--out", str(Path(tmp) / "reports")], env=ENV, cwd=tmp,
                              capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        size = save.stat().st_size if save.exists() else 0
    if done.returncode != 0:
        print(done.stderr, file=sys.stderr)
    print(f"trial: `workbench trial lane-change --n {n} --save`, {load()}")
    print(f"  exit {done.returncode}, wall {wall:.1f} s, peak RSS of the largest child "
          f"{max(peak, before) / 1024:.0f} MB, recording {size / 1e6:.1f} MB")


# ---------------------------------------------------------------------- fuzz


def fuzz(tries: int, seed: int, cli_files: int) -> None:
    import contextlib
    import io

    sys.path.insert(0, str(ROOT))
    from tests.test_recording_fuzz import clean_error, damaged_files
    from workbench.cli import main as workbench_main
    from workbench.recording import isolated

    budget_s = 30.0
    with tempfile.TemporaryDirectory() as tmp:
        files = damaged_files(Path(tmp), tries, seed)
        print(f"fuzz: {tries} damaged recordings (seed {seed}), {load()}")
        crashed: list[Path] = []
        for op, what in (("summary", "replay's reader"), ("check", "view's full decode")):
            t0 = time.perf_counter()
            outcomes = isolated.run(op, files, budget_s=budget_s)
            wall = time.perf_counter() - t0
            read = sum(o.ok for o in outcomes)
            bad = [o for o in outcomes if not o.ok and (not clean_error(o.error or "", o.file)
                                                         or "took longer" in (o.error or ""))]
            died = [o.file for o in outcomes if "crashed" in (o.error or "")]
            crashed += [f for f in died if f not in crashed]
            print(f"  {what:19s} ({op}): {read} read, {tries - read - len(bad)} refused in one "
                  f"clean line ({len(died)} of them crashed rerun's decoder in the child), "
                  f"{len(bad)} failures; {wall:.1f} s")
            for o in bad[:5]:
                print(f"    failure: {o.file.name}: {o.error!r}")
        picked = crashed + [f for f in files if f not in crashed]
        failures = 0
        for path in picked[:cli_files]:
            err = io.StringIO()
            out = io.StringIO()
            argv = sys.argv
            sys.argv = ["workbench", "replay", str(path)]
            code = 0
            try:
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                    workbench_main()
            except SystemExit as exc:
                code = int(exc.code or 0)
            except Exception as exc:  # an exception out of the CLI is what is counted
                code, err = -1, io.StringIO(f"{type(exc).__name__}: {exc}")
            finally:
                sys.argv = argv
            lines = [ln for ln in err.getvalue().splitlines()
                     if not ln.startswith("workbench: warning:")]
            clean = (code == 0 and not lines) or (
                code == 1 and len(lines) == 1
                and clean_error(lines[0].removeprefix("workbench: error: "), path))
            if not clean:
                failures += 1
                print(f"    failure: workbench replay {path.name}: exit {code}, {lines[:3]}")
        print(f"  `workbench replay` on {min(cli_files, len(picked))} of them "
              f"({min(len(crashed), cli_files)} that crash the decoder): {failures} failures")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="part", required=True)
    p = sub.add_parser("overhead")
    p.add_argument("--laps", type=int, default=100)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--batch-rows", type=int, default=None,
                   help="the recorder's batch_rows (default: the recorder's own schedule)")
    p.add_argument("--overwrite", action="store_true",
                   help="each recorded run saves over the last one's file (the close then "
                        "includes deleting it)")
    p = sub.add_parser("send")
    p.add_argument("--laps", type=int, default=100)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--batch-rows", default="65536",
                   help="rows a batch; several, comma-separated, fit a batch's fixed cost")
    p = sub.add_parser("run")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--workbench", default=shutil.which("workbench") or "workbench")
    p = sub.add_parser("idle")
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--workbench", default=shutil.which("workbench") or "workbench")
    p = sub.add_parser("trial")
    p.add_argument("--n", type=int, default=10_000)
    p.add_argument("--workbench", default=shutil.which("workbench") or "workbench")
    p = sub.add_parser("fuzz")
    p.add_argument("--tries", type=int, default=1005)
    p.add_argument("--seed", type=int, default=14)
    p.add_argument("--cli", type=int, default=40)
    args = parser.parse_args()
    if getattr(args, "workbench", None) and os.sep in args.workbench:
        args.workbench = str(Path(args.workbench).resolve())  # the children run elsewhere
    if args.part == "fuzz":
        fuzz(args.tries, args.seed, args.cli)
    elif args.part == "overhead":
        overhead(args.laps, args.repeats, args.batch_rows, args.overwrite)
    elif args.part == "send":
        send_path(args.laps, args.repeats, [int(v) for v in args.batch_rows.split(",")])
    elif args.part == "run":
        run_cli(args.repeats, args.workbench)
    elif args.part == "idle":
        idle(args.seconds, args.workbench)
    else:
        trial(args.n, args.workbench)


if __name__ == "__main__":
    main()
