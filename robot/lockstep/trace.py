"""Telemetry of chosen robots of a lockstep fleet, row for row what ``robot.sim.SimRobot``
records (``robot.telemetry.COLUMNS``), including its thinning while a robot rests unchanged
(one row every ``rest_row_period_s``, and the last unchanged row before a change)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from robot.telemetry import INDEX, WIDTH

if TYPE_CHECKING:
    from robot.lockstep.kernel import Lockstep

_STATE = [INDEX[c] for c in (
    "true_x_mm", "true_y_mm", "true_theta_rad", "est_x_mm", "est_y_mm", "est_theta_rad",
    "path_x_mm", "path_y_mm", "path_theta_rad", "target_x_mm", "target_y_mm",
    "cmd_left_mm_s", "cmd_right_mm_s", "status", "active_seq", "fifo_depth")]
"""The columns that make a resting robot's row "unchanged" (``SimRobot._record``'s state;
the sonar's echo flag is always off in the kernel)."""

_NO_ECHO_INF = [INDEX[c] for c in ("sonar_early_mm", "sonar_range_mm")]
_NO_ECHO_NAN = [INDEX[c] for c in ("echo_x_mm", "echo_y_mm", "sonar_x_mm", "sonar_y_mm")]
"""Sonar columns of a row with no echo: ranges inf, the echo's and the sensor's place NaN."""


def kept_rows(time_s: np.ndarray, same: np.ndarray, period_s: float) -> list[int]:
    """Indexes of the rows ``SimRobot`` keeps, given each row's time and whether it rests
    with the state of the row before it (``same``)."""
    kept: list[int] = []
    held: int | None = None
    rest_time = -math.inf
    for t, unchanged in enumerate(same.tolist()):
        now = float(time_s[t])
        if unchanged:
            if now - rest_time < period_s - 1e-9:
                held = t
                continue
            rest_time, held = now, None
            kept.append(t)
            continue
        if held is not None:
            kept.append(held)
            held = None
        kept.append(t)
        rest_time = now
    return kept


class TraceRecorder:
    """Rows of the robots ``robots`` (fleet indices), one per tick while each is live."""

    def __init__(self, robots: np.ndarray, rest_row_period_s: float) -> None:
        self.robots = robots
        self.period_s = rest_row_period_s
        self._chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._prev = np.full((len(robots), len(_STATE)), np.nan)
        self._prev_rest = np.zeros(len(robots), bool)

    def record(self, fleet: Lockstep, pulses: np.ndarray) -> None:
        """Add this tick's rows, ``pulses`` (2, N) the pulses stepped (call after the tick,
        before the master acts)."""
        if not len(self.robots):
            return
        pos = np.flatnonzero(fleet.live[self.robots])
        if not len(pos):
            return
        i = self.robots[pos]
        ex, plant = fleet.executive, fleet.plant
        period = fleet.params.period_s
        px, py, pt = ex.path_pose()
        rows = np.empty((len(i), WIDTH))
        rows[:, 0] = fleet.time_s
        columns = (plant.x_mm, plant.y_mm, plant.theta_rad, ex.x_mm, ex.y_mm, ex.theta_rad,
                   px, py, pt, ex.target_x, ex.target_y, ex.cmd[0], ex.cmd[1],
                   plant.travel[0] / period, plant.travel[1] / period,
                   pulses[0], pulses[1], fleet.status_words(), ex.active_seq(),
                   ex.fed - ex.popped)
        for c, values in enumerate(columns, start=1):
            rows[:, c] = values[i]
        rows[:, _NO_ECHO_INF] = math.inf  # the kernel has no sonar: no echo
        rows[:, _NO_ECHO_NAN] = math.nan
        state = rows[:, _STATE]
        rest = (rows[:, INDEX["pulses_left"]] == 0.0) & (rows[:, INDEX["pulses_right"]] == 0.0)
        prev = self._prev[pos]
        equal = (state == prev) | (np.isnan(state) & np.isnan(prev))
        same = rest & self._prev_rest[pos] & equal.all(axis=1)
        self._prev[pos] = state
        self._prev_rest[pos] = rest
        self._chunks.append((pos, rows, same))

    def tables(self) -> dict[int, np.ndarray]:
        """Fleet index -> (rows, WIDTH) telemetry table, thinned as ``SimRobot`` thins."""
        if not self._chunks:
            return {int(r): np.empty((0, WIDTH)) for r in self.robots}
        pos = np.concatenate([c[0] for c in self._chunks])
        rows = np.concatenate([c[1] for c in self._chunks])
        same = np.concatenate([c[2] for c in self._chunks])
        order = np.argsort(pos, kind="stable")
        pos, rows, same = pos[order], rows[order], same[order]
        bounds = np.searchsorted(pos, np.arange(len(self.robots) + 1))
        out = {}
        for k, robot in enumerate(self.robots.tolist()):
            part = rows[bounds[k]:bounds[k + 1]]
            flags = same[bounds[k]:bounds[k + 1]]
            if flags.any():
                part = part[kept_rows(part[:, 0], flags, self.period_s)]
            out[robot] = part
        return out
