"""``SessionRecorder``: one Rerun recording of one session (a file, a viewer, or both).

    recorder = SessionRecorder.open(save=Path("run.rrd"))     # or spawn=True, connect=URL
    recorder.attach(session)       # a step hook and a log listener on the session
    try:
        session.execute(commands)
    finally:
        recorder.close()           # sends what is left, finalises the file

Per-tick telemetry of simulated robots (``robot.telemetry.Telemetry``) is sent in batches
with ``send_columns``, every ``batch_rows`` new rows and at close; robots without telemetry
(serial robots) are polled once per step with ``latest()``, and their states collected and
sent the same way. Each entity gets a row only where its value changes
(:mod:`workbench.recording.changes`), so an idle robot adds nothing. In a realtime session a
batch also goes out every ``live_flush_s`` of wall time (or 20 times the last batch's cost in
CPU time on the session's thread, if longer), so a viewer watching live lags by about that,
and rows carry ``wall_time`` too.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robot.telemetry import BLOCK_ROWS
from robot.units import mm_to_cm
from workbench.errors import RecordingError
from workbench.recording import APPLICATION_ID
from workbench.recording import entities as ent
from workbench.recording.columns import ColumnKit
from workbench.recording.files import AtomicRecordingFile
from workbench.recording.geometry import drawing_points, layout_drawing
from workbench.recording.grid import Bounds, Grid, make_grid
from workbench.recording.robot_streams import RobotStreams

if TYPE_CHECKING:
    from protocol.handle import RobotHandle
    from workbench.session import LogEntry, Session

BATCH_ROWS = 16 * BLOCK_ROWS
"""Telemetry rows per batch of a session not watched live, all its robots together (about
10 MB staged before they go). A batch has a fixed cost on the session's thread (a
``send_columns`` call and a rerun chunk per entity: 1.25 ms with nothing beside it, ``python
benchmarks/bench_recording.py send --batch-rows 1024,4096,16384,65536``, about 2 to 3 ms
within a session), and the rows still staged when the session ends are sent at its close
(about 1.1 us a row, waited for). Batches that grow with the square root of the rows sent
(64 sqrt(rows), from 8,192) left the long square's close 9,819 rows instead of 20,319 (its
tail 35 -> 19 ms) but cost the session's thread more than that in their fixed costs
(docs/recording.md, "What recording costs"): so batches stay large."""
MIN_BATCH_STEPS = BLOCK_ROWS // 4
"""Steps per batch at the least, however many robots share a batch's rows."""

CLOSE_FLUSH_S = 5.0
"""How long closing waits for the sinks to take what is left (a viewer that went away would
make it wait this long; the file's own sink is done long before)."""

LIVE_COST_FACTOR = 20.0
"""A live session sends at most one batch per this many times the last batch's cost (so
sending stays under about 5% of the wall time as a long session's telemetry grows)."""

CONSOLE_LEVELS = {"command": "INFO", "reply": "INFO", "error": "ERROR", "status": "WARN"}
CONSOLE_MARKS = {"command": ">", "reply": "<", "error": "!", "status": "*"}


class SessionRecorder:
    """Records one session into one ``rerun.RecordingStream``.

    ``rec`` is the stream (already given its sinks); :meth:`open` makes one. ``batch_rows``:
    telemetry rows per ``send_columns`` batch, of all robots together (:data:`BATCH_ROWS`;
    a robot adds at most a row a step, so a batch is due every ``batch_rows`` steps
    divided by the robots keeping telemetry, at least :data:`MIN_BATCH_STEPS` or
    ``batch_rows`` if that is less);
    ``live_flush_s``: wall time between batches in a realtime session.
    """

    def __init__(self, rec: Any, *, batch_rows: int = BATCH_ROWS,
                 live_flush_s: float = 0.25) -> None:
        self.rec = rec
        self.kit = ColumnKit()  # the arrow columns' descriptors and types, made once
        self.batch_rows = batch_rows
        self.live_flush_s = live_flush_s
        self.session: Session | None = None
        self.live = False
        self._robots: dict[int, RobotStreams] = {}
        self._console: list[tuple[float, float, str, str]] = []
        self._clock_sim: list[float] = []
        self._clock_wall: list[float] = []
        self._last_flush_wall = time.monotonic()
        self._flush_cost_s = 0.0  # CPU time the last flush took on this thread
        self._closed = False
        self.whole = False
        """True once :meth:`close` ended without an error: the file in place, every sink
        closed."""
        self._layout: Any = None
        self._polled: list[RobotStreams] = []  # robots without telemetry, polled each step
        self._every_step = False  # live, or robots to poll: look at every step
        self._hooked: str | None = None  # how the session calls: "every" step, when "due"
        self._steps_left = batch_rows  # steps until the next batch is due
        self._area = Bounds()  # what the grid must cover (cm)
        self._grid: Grid | None = None
        self.file: AtomicRecordingFile | None = None
        """The file being written (set by :meth:`open`), renamed into place at close."""

    # ------------------------------------------------------------------ opening

    @classmethod
    def open(cls, *, save: Path | str | None = None, spawn: bool = False,
             connect: str | None = None, recording_id: str | None = None,
             name: str | None = None, file: AtomicRecordingFile | None = None,
             **options: Any) -> SessionRecorder:
        """A recorder writing to ``save`` (an .rrd file), a viewer it spawns, a viewer
        already running at ``connect`` (a ``rerun+http://host:port/proxy`` URL), or several
        of these. Raises :class:`RecordingError` when a sink cannot be opened.

        The file is written as ``NAME.partial.rrd`` and renamed to ``save`` by
        :meth:`close` (:mod:`workbench.recording.files`); ``file``: that partial file
        opened already (by the process that handed it over), instead of ``save``."""
        if save is None and file is None and not spawn and connect is None:
            raise RecordingError("nothing to record to: give a file to save, spawn or connect")
        from workbench.recording.sinks import check_viewer, spawn_viewer

        if connect is not None:
            check_viewer(connect)
        target = file if file is not None else (
            AtomicRecordingFile.open(Path(save)) if save is not None else None)
        try:
            import rerun as rr

            rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
            sinks: list[Any] = []
            if target is not None:
                sinks.append(rr.FileSink(str(target.partial)))
            if spawn:
                sinks.append(rr.GrpcSink(spawn_viewer()))
            if connect is not None:
                sinks.append(rr.GrpcSink(connect))
            rec.set_sinks(*sinks)
            if name:
                rec.send_recording_name(name)
        except BaseException:
            if target is not None:
                target.discard()
            raise
        recorder = cls(rec, **options)
        recorder.file = target
        return recorder

    # ------------------------------------------------------------------ attaching

    def attach(self, session: Session) -> None:
        """Record ``session`` from now on: its layout (static), the blueprint, every robot's
        telemetry or polled state, and the command log (entries so far included)."""
        if self.session is not None:
            raise RecordingError("this recorder already records a session")
        self.session = session
        self.live = bool(session.realtime)
        self._every_step = self.live or bool(self._polled)
        self._note_clock(session.now_s)
        ent.log_world_frame(self.rec)
        self._layout = session.layout
        if session.layout is not None:
            ent.log_layout(self.rec, session.layout)
            self._area.add(drawing_points(layout_drawing(session.layout)))
        for rid, handle in sorted(session.handles.items()):
            self._add_robot(rid, handle, send_blueprint=False)
            self._area.add(mm_to_cm(np.array(handle.latest().estimated[:2])))
        self._steps_left = self._batch_steps()
        self._update_grid()
        self._send_blueprint()
        for entry in session.log:
            self._on_entry(entry)
        self._hook_steps()
        session.listeners.append(self._on_entry)

    def _add_robot(self, rid: int, handle: RobotHandle, *, send_blueprint: bool = True
                   ) -> RobotStreams:
        robot = RobotStreams(rid, handle, self.kit)
        self._robots[rid] = robot
        if robot.telemetry is None:
            self._polled.append(robot)
            self._every_step = True
            if self._hooked == "due":
                self._hook_steps()
        ent.log_robot_styles(self.rec, rid, robot.body_cm,
                             wheels=robot.telemetry is not None)
        if send_blueprint:
            self._send_blueprint()
        return robot

    def _send_blueprint(self) -> None:
        from workbench.recording.blueprint import make_blueprint

        self.rec.send_blueprint(make_blueprint(
            [rid for rid, r in self._robots.items() if r.telemetry is not None],
            list(self._robots)))

    # ------------------------------------------------------------------ hooks

    def _note_clock(self, now_s: float) -> None:
        if self.live:
            self._clock_sim.append(now_s)
            self._clock_wall.append(time.time())

    def _hook_steps(self) -> None:
        """Have the session call the recorder: after every step when anything needs a look
        each step (a live session, robots to poll: :meth:`_on_step`), else only when a batch
        is due (:meth:`_on_due`, by ``Session.call_after``: a session not watched live whose
        robots all keep telemetry, every simulated one, pays nothing a step). (A robot that
        joins is picked up at its first log line, a layout that changes at the next look;
        only the console, which is live, changes the layout.)"""
        session = self.session
        assert session is not None
        if self._every_step:
            if self._hooked == "due":
                session.cancel_calls(self._on_due)
            if self._hooked != "every":
                session.step_hooks.append(self._on_step)
            self._hooked = "every"
        else:
            session.call_after(self._steps_left, self._on_due)
            self._hooked = "due"

    def _on_step(self, session: Session) -> None:
        """After every session step (live, or robots to poll): count it and :meth:`_look`."""
        self._steps_left -= 1
        self._look(session)

    def _on_due(self, session: Session) -> None:
        """When a batch is due (a session not watched live): :meth:`_look`, which sends it,
        and be called again at the next."""
        self._steps_left = 0
        self._look(session)
        if not self._closed and self._hooked == "due":
            session.call_after(self._steps_left, self._on_due)

    def _look(self, session: Session) -> None:
        """Poll robots without telemetry, pick up robots that joined and a new layout, send
        a batch when one is due: every ``batch_rows`` rows (:meth:`_batch_steps`) or, live,
        every ``live_flush_s`` of wall time."""
        if self._closed:
            return
        if self.live:
            self._note_clock(session.now_s)
        if self._polled:
            for robot in self._polled:
                robot.poll(session.now_s)
        if len(session.handles) != len(self._robots):
            self._join(session)
        if session.layout is not self._layout:  # the console loaded another layout
            self._new_layout(session.layout)
        due = self._steps_left <= 0
        if self.live and not due:
            gap = max(self.live_flush_s, LIVE_COST_FACTOR * self._flush_cost_s)
            due = time.monotonic() - self._last_flush_wall >= gap
        if due:
            self.flush()

    def _join(self, session: Session) -> None:
        """Pick up the robots that joined the session."""
        for rid, handle in list(session.handles.items()):
            if rid not in self._robots:
                self._add_robot(rid, handle).poll(session.now_s)

    def _new_layout(self, layout: Any) -> None:
        self._layout = layout
        ent.log_layout(self.rec, layout, replace=True)
        if layout is not None:
            self._area.add(drawing_points(layout_drawing(layout)))
            self._update_grid()

    def _on_entry(self, entry: LogEntry) -> None:
        """A command-log line: to the console log; path commands to the robot's paths."""
        if self._closed:
            return
        if self.session is not None and len(self.session.handles) != len(self._robots):
            self._join(self.session)  # a LOGON added it: its line is logged after
        mark = CONSOLE_MARKS.get(entry.kind, "*")
        self._console.append((entry.time_s, time.time(), f"robot {entry.robot_id} {mark} "
                              f"{entry.text}", CONSOLE_LEVELS.get(entry.kind, "INFO")))
        command = entry.command
        if entry.kind != "command" or command is None or not command.slow:
            return
        robot = self._robots.get(entry.robot_id)
        if robot is None:
            handle = self.session.handles.get(entry.robot_id) if self.session else None
            if handle is None:
                return
            robot = self._add_robot(entry.robot_id, handle)
        start = None
        if not robot.paths.lines:
            est = robot.handle.latest().estimated
            if math.isfinite(est[0]) and math.isfinite(est[1]):
                start = (est[0], est[1])
            else:
                start = (0.0, 0.0)
        if robot.paths.add(command, start):
            robot.paths_dirty = True
            robot.paths_time_s = entry.time_s

    # ------------------------------------------------------------------ sending

    def _wall_at(self, sim_s: np.ndarray) -> np.ndarray | None:
        if not self.live or not self._clock_sim:
            return None
        return np.interp(sim_s, np.array(self._clock_sim), np.array(self._clock_wall))

    def flush(self) -> None:
        """Send every row collected so far (all robots, the console, changed paths)."""
        if self.session is None:
            return
        start = time.thread_time()  # the cost, not the wall time a loaded machine adds to it
        if self.session.layout is not self._layout:
            self._new_layout(self.session.layout)
        wall = time.time() if self.live else None
        for robot in self._robots.values():
            robot.send(self.rec, self._wall_at, self.live)
            robot.send_paths(self.rec, wall)
            self._area.add(robot.seen.corners())
        self._update_grid()
        self._send_console()
        if self._clock_sim:  # keep the newest clock pair for the next interpolation
            self._clock_sim[:] = self._clock_sim[-1:]
            self._clock_wall[:] = self._clock_wall[-1:]
        if self.file is not None and not self.live:  # a batch of MBs, to disk beside the
            self.file.sync_soon()  # session: less to wait for at close (a live session's
            # small batches the kernel writes back in its own time)
        self._last_flush_wall = time.monotonic()
        self._flush_cost_s = time.thread_time() - start
        self._steps_left = self._batch_steps()

    def _batch_steps(self) -> int:
        """Steps until the next batch: ``batch_rows`` rows of all robots with telemetry."""
        keeping = sum(r.telemetry is not None for r in self._robots.values())
        return max(min(MIN_BATCH_STEPS, self.batch_rows), self.batch_rows // max(keeping, 1))

    def _update_grid(self) -> None:
        """Log the grid again when what it must cover has outgrown it."""
        if self._grid is None or not self._grid.extent.contains(self._area):
            self._grid = make_grid(self._area)
            ent.log_grid(self.rec, self._grid)

    def _send_console(self) -> None:
        if not self._console:
            return
        rows = self._console
        self._console = []
        t = np.array([r[0] for r in rows])
        wall = np.array([r[1] for r in rows]) if self.live else None
        ent.send_text(self.rec, ent.CONSOLE, ent.time_indexes(t, wall, self.kit),
                      [r[2] for r in rows], [r[3] for r in rows])

    # ------------------------------------------------------------------ closing

    def close(self, *, keep_partial: bool = False) -> None:
        """Send what is left, detach from the session, flush and close every sink (the
        file gets its footer and is renamed into place; ``keep_partial``: left under its
        partial name, as a run that died leaves it). Safe to call twice. A Ctrl-C or
        SIGTERM meanwhile waits until the file is in place (then raises KeyboardInterrupt)."""
        if self._closed:
            return
        from workbench.recording.signals import deferred_interrupts

        failure: Exception | None = None
        with deferred_interrupts():
            try:
                if self.session is not None:  # the state the session ended on: a serial
                    for robot in self._polled:  # robot's last reads may postdate the last step
                        robot.poll(self.session.now_s)
                self.flush()
                for robot in self._robots.values():
                    robot.close(self.rec)
            finally:
                self._closed = True
                if self.session is not None:
                    _remove(self.session.step_hooks, self._on_step)
                    self.session.cancel_calls(self._on_due)
                    _remove(self.session.listeners, self._on_entry)
                try:
                    self.rec.flush(timeout_sec=CLOSE_FLUSH_S)
                except Exception as exc:  # a viewer that went away: rerun raises RuntimeError
                    failure = exc
                self.rec.disconnect()
                if self.file is not None and keep_partial:
                    self.file.leave()
                elif self.file is not None:
                    self.file.commit()
        if failure is not None:
            first = str(failure).strip().splitlines()[0] if str(failure).strip() else \
                type(failure).__name__
            raise RecordingError(f"the recording could not be sent everywhere: {first}")
        self.whole = True

    def __enter__(self) -> SessionRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _remove(items: list[Any], item: Any) -> None:
    for i, other in enumerate(items):
        if other == item:
            del items[i]
            return
