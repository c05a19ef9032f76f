"""The lockstep kernel: N simulated robots, each with its own profile, random stream, start
pose and command stream, advanced together one control period at a time (numpy arrays, one
row per robot), each carried through its stream in program order as a trial carries a
``SimRobot`` (``protocol.dispatch.drive``): the slow commands up to the next fast command
are issued at once and fed to the FIFO as room appears, a fast command acts once the robot is
idle, and each wait for that (and the last, for rest) may last ``max_s`` simulated seconds
from the moment its slow commands were issued.

It is the scalar robot's arithmetic, row by row: ``robot.lockstep.motion`` for the
executive, ``robot.lockstep.plant`` for the body. Sonar, obstacles and the fast commands
other than LOGON, GET, GGET, SET and GSET are not covered (``robot.errors.NotCovered``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robot.errors import NotCovered
from robot.lockstep.motion import BatchExecutive
from robot.lockstep.params import ExecutiveParams, Fleet
from robot.lockstep.plant import BatchPlant, initial_draws, placed_poses
from robot.lockstep.program import Program
from robot.lockstep.tables import FleetTables
from robot.lockstep.trace import TraceRecorder
from robot.profile import RobotProfile
from robot.status import Status

_LOGON, _IDLE = int(Status.LOGON), int(Status.IDLE)

SHED_FROM = 64
"""Fleets of at least this many rows drop their ended robots (:meth:`Lockstep._shed`): a
round of the fit (480 runs of four maneuvers) has half of its robots done by the 450th of
its 905 periods."""


@dataclass(frozen=True)
class Outcome:
    """How the runs of a :class:`Lockstep` ended, one row per robot.

    ``true_end`` and ``estimated_end`` (N, 3): poses (x_mm, y_mm, theta_rad, reference
    frame) when the robot came to rest after its last command, or, for a robot that
    ``failed`` (it did not come to rest within ``max_s`` of a wait), where it stood when it
    was given up; ``time_s`` (N,) the simulated time then; ``failed_flags`` (N,) the status
    flags of a failed robot at that moment. ``telemetry``: robot index -> (rows,
    ``robot.telemetry.COLUMNS``) table, as a ``SimRobot`` records it."""

    true_end: np.ndarray
    estimated_end: np.ndarray
    time_s: np.ndarray
    failed: np.ndarray
    failed_flags: np.ndarray
    telemetry: dict[int, np.ndarray]
    true_start: np.ndarray | None = None
    """(N, 3): where each body was truly put down (the placement error's draw)."""


class Lockstep:
    """N robots in lockstep.

    - ``profiles``: one per robot (objects may repeat); all with the same control period.
    - ``programs``: one compiled stream per robot (``robot.lockstep.program``; objects may
      repeat and are stored once).
    - ``rngs``: one Generator per robot, its only source of randomness, read in the order
      a ``SimRobot`` reads it.
    - ``start_poses`` (N, 3): where each robot is put down (x_mm, y_mm, theta_rad);
      ``driven_m`` (N,): metres its wheels rolled before (wheel wear).
    - ``issue_ahead``: how many slow commands the master keeps waiting beyond a robot's FIFO
      (``protocol.dispatch.OUTBOX_HIGH_WATER``); a stream with more slow commands between
      two fast ones than the FIFO and that hold is not covered.
    - ``telemetry``: indices of the robots whose telemetry is kept, with rows thinned at
      rest every ``rest_row_period_s`` as ``SimRobot`` does.
    - ``shed_from``: a fleet of at least this many rows (and no telemetry) drops the robots
      that are done or failed once they are half of its rows (:meth:`_shed`); None: never.

    The executive's and the plant's arrays hold one row per robot still in the fleet:
    ``rows`` maps them to the robots' indexes.
    """

    def __init__(self, profiles: Sequence[RobotProfile], programs: Sequence[Program],
                 rngs: Sequence[np.random.Generator], start_poses: np.ndarray,
                 driven_m: np.ndarray, *, max_s: float = 120.0, issue_ahead: int = 256,
                 telemetry: Sequence[int] = (), rest_row_period_s: float = 1.0,
                 shed_from: int | None = SHED_FROM) -> None:
        n = len(profiles)
        if not (len(programs) == len(rngs) == len(start_poses) == len(driven_m) == n):
            raise ValueError("one profile, program, rng, start pose and distance driven per robot")
        start_poses = np.asarray(start_poses, np.float64).reshape(n, 3)
        fleet = Fleet(profiles)
        self.params = ExecutiveParams.of(fleet)
        self.tables = t = FleetTables.of(programs)
        _check_phases(programs, self.params.capacity, issue_ahead)
        draws = initial_draws(rngs)
        self.true_start = placed_poses(fleet, start_poses, draws)
        self.plant = BatchPlant(fleet, rngs, self.true_start.copy(),
                                draws[:, 3], np.asarray(driven_m, np.float64),
                                self.params.period_s, draws[:, 4])
        self.executive = ex = BatchExecutive(self.params, t, start_poses,
                                             targets=bool(len(telemetry)))
        sets = t.sets_start
        ex.x_mm[sets], ex.y_mm[sets], ex.theta_rad[sets] = t.start_pose[sets].T
        self.time_s = 0.0
        self.ticks = 0
        self._max_ticks = round(max_s / self.params.period_s)
        self.rows = np.arange(n)
        """The robot of each row of the executive's and the plant's arrays."""
        self._barrier = np.zeros(n, np.int64)  # index of the barrier ahead, per row
        self._limit = t.barriers[t.barrier_base]  # slow commands of the current phase end
        self._wait_from = np.zeros(n, np.int64)  # ticks done when the phase was issued
        self._live_rows = np.ones(n, bool)  # rows still carrying out their stream
        self._shed_from = shed_from if shed_from is not None and not len(telemetry) else None
        self._shed_at = self._shed_limit(n)
        self._next_deadline: int | None = None  # _deadline(), until a wait or a robot ends
        self.done = np.zeros(n, bool)
        """(N,) bool: robots that came to rest after their stream's last command."""
        self.failed = np.zeros(n, bool)
        """(N,) bool: robots that did not come to rest within ``max_s`` of a wait."""
        self.live = np.ones(n, bool)
        """(N,) bool: robots still carrying out their stream (neither done nor failed)."""
        self._live_count = n
        self._end = np.zeros((n, 7))  # true pose, estimated pose, time: at done or failed
        self._failed_flags = np.zeros(n, np.int64)
        self._trace = TraceRecorder(np.asarray(telemetry, np.int64), rest_row_period_s)
        self._feed()
        self._release(self._ready())

    # ------------------------------------------------------------------ the master's part

    def _feed(self) -> None:
        """Fill each FIFO up to its capacity with the current phase's commands."""
        ex = self.executive
        ex.set_fed(np.minimum(ex.popped + ex.params.capacity, self._limit))

    def _ready(self) -> np.ndarray:
        """(rows,) bool: robots idle with their phase carried out (the handle's
        ``is_idle``)."""
        ex = self.executive
        return self._live_rows & (ex.fed == self._limit) & ex.is_idle()

    def _settle(self, i: np.ndarray, failed: bool) -> None:
        """Rows ``i`` are done (or failed): keep where they stand and the time."""
        ex, plant = self.executive, self.plant
        self._live_rows[i] = False
        robots = self.rows[i]
        self._end[robots] = np.stack([plant.x_mm[i], plant.y_mm[i], plant.theta_rad[i], ex.x_mm[i],
                                 ex.y_mm[i], ex.theta_rad[i],
                                 np.full(len(i), self.time_s)], axis=1)
        (self.failed if failed else self.done)[robots] = True
        self.live[robots] = False
        self._live_count -= len(i)
        self._next_deadline = None

    def _release(self, ready: np.ndarray) -> None:
        """Robots ``ready`` (idle at the end of a phase): the barrier's fast commands act
        (a pose is set), the next phase is issued; at the last barrier the robot is done."""
        ex, t = self.executive, self.tables
        i = np.flatnonzero(ready)
        while len(i):
            b = t.barrier_base[i] + self._barrier[i]
            sets = t.barrier_sets[b]
            s, bs = i[sets], b[sets]
            ex.x_mm[s], ex.y_mm[s], ex.theta_rad[s] = t.barrier_pose[bs].T
            last = self._barrier[i] + 1 >= t.barrier_count[i]
            self._settle(i[last], failed=False)
            go_on = i[~last]
            self._barrier[go_on] += 1
            self._limit[go_on] = t.barriers[t.barrier_base[go_on] + self._barrier[go_on]]
            self._wait_from[go_on] = self.ticks
            self._next_deadline = None
            self._feed()
            i = go_on[self._ready()[go_on]]

    def flags(self) -> np.ndarray:
        """(rows,) int: the status flags now (LOGON, and IDLE when idle)."""
        return np.where(self.executive.is_idle(), _LOGON | _IDLE, _LOGON)

    def status_words(self) -> np.ndarray:
        """(rows,) int: the status words now (flags, accepted count mod 256)."""
        return self.flags() | ((self.executive.fed & 0xFF) << 8)

    # ------------------------------------------------------------------ time

    def tick(self) -> None:
        """One control period for every robot, then the master's part: the FIFOs topped up,
        fast commands for robots that came to rest, waits that ran out failed."""
        with np.errstate(invalid="ignore", divide="ignore"):
            self._tick()

    def _tick(self) -> None:
        ex = self.executive
        pulses = ex.tick()
        self.plant.step(pulses, ex.cmd)
        self.time_s += self.params.period_s
        self.ticks += 1
        if len(self._trace.robots):
            self._trace.record(self, pulses)
        if ex.moved:
            self._feed()
        if ex.rested or ex.moved:  # a robot becomes idle by resting or by taking its
            ready = self._ready()  # last command (a VELOCITY)
            if np.count_nonzero(ready):
                self._release(ready)
        if self._next_deadline is None:
            self._next_deadline = self._deadline()
        if self.ticks >= self._next_deadline:
            late = self._live_rows & (self.ticks - self._wait_from >= self._max_ticks)
            if np.count_nonzero(late):
                i = np.flatnonzero(late)
                self._failed_flags[self.rows[i]] = self.flags()[i]
                self._settle(i, failed=True)
        if self._live_count <= self._shed_at:
            self._shed()

    def _deadline(self) -> int:
        """The tick count at which the first wait of a live robot runs out."""
        if not self._live_count:
            return 2**62
        return int(self._wait_from[self._live_rows].min()) + self._max_ticks

    def _shed_limit(self, rows: int) -> int:
        """The live count at which a fleet of ``rows`` rows sheds its ended robots (-1:
        never)."""
        return rows // 2 if self._shed_from is not None and rows >= self._shed_from else -1

    def _shed(self) -> None:
        """Keep only the rows of robots still carrying out their streams: a robot that is
        done or failed has its end kept (``_settle``) and nothing left that another reads,
        while its rows cost every numpy call of every later period."""
        keep = np.flatnonzero(self._live_rows)
        self.executive = ex = self.executive.taken(keep)
        self.plant = self.plant.taken(keep)
        self.params, self.tables = ex.params, ex.tables
        self.rows = self.rows[keep]
        self._barrier, self._limit = self._barrier[keep], self._limit[keep]
        self._wait_from = self._wait_from[keep]
        self._live_rows = np.ones(len(keep), bool)
        self._next_deadline = None
        self._shed_at = self._shed_limit(len(keep))

    def run(self, max_ticks: int | None = None) -> Outcome:
        """Tick until every robot is done or has failed (or ``max_ticks`` more periods);
        the outcome."""
        limit = self.ticks + max_ticks if max_ticks is not None else None
        with np.errstate(invalid="ignore", divide="ignore"):
            while self._live_count and (limit is None or self.ticks < limit):
                self._tick()
        return self.outcome()

    def outcome(self) -> Outcome:
        """The runs as they stand (see :class:`Outcome`; a live robot where it is now)."""
        ex, plant = self.executive, self.plant
        now = np.stack([plant.x_mm, plant.y_mm, plant.theta_rad, ex.x_mm, ex.y_mm,
                        ex.theta_rad, np.full(len(self.rows), self.time_s)], axis=1)
        end = self._end.copy()
        live = np.flatnonzero(self._live_rows)
        end[self.rows[live]] = now[live]
        return Outcome(true_end=end[:, :3], estimated_end=end[:, 3:6], time_s=end[:, 6],
                       failed=self.failed.copy(), failed_flags=self._failed_flags.copy(),
                       telemetry=self._trace.tables(), true_start=self.true_start.copy())


def _check_phases(programs: Sequence[Program], capacity: np.ndarray, issue_ahead: int
                  ) -> None:
    """Raise NotCovered for a stream with more slow commands between two fast ones than a
    FIFO and the master's queue hold (the master then issues them as its queue drains, and
    its waits begin at each such issue)."""
    room = (int(capacity.min()) if len(capacity) else 0) + issue_ahead
    for program in {id(p): p for p in programs}.values():
        starts = np.concatenate(([0], program.barriers[:-1]))
        if int((program.barriers - starts).max()) > room:
            raise NotCovered(f"more than {room} slow commands between two fast ones: the "
                             "master issues them as its queue drains")
