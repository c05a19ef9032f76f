"""One robot's part of a recording: its rows, thinned to where they change, and how they go out.

A simulated robot's per-tick telemetry (``robot.telemetry.Telemetry``, mm and radians) and a
polled robot's states are both turned into the same entity rows (cm, degrees; module
:mod:`workbench.recording.entities`): the true and estimated pose, the temporary target,
the four wheel speeds and the sonar, each through its own
:class:`~workbench.recording.changes.ChangeFilter`, so an entity gets a row only where its
value changes (and where a run of equal values ends). The status gets a line at each change
of its flags, the trail a segment with each batch (the new stretch driven), the reference
paths their whole set when one was added.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from robot.status import FLAG_MASK, status_names
from robot.units import mm_to_cm
from workbench.recording import entities as ent
from workbench.recording.changes import ChangeFilter, Rows
from workbench.recording.columns import ColumnKit
from workbench.recording.geometry import PathTracker, TrailSegments
from workbench.recording.grid import Bounds

if TYPE_CHECKING:
    from protocol.handle import RobotHandle

DEFAULT_BODY_CM = (24.0, 22.0)
"""Body length and width drawn for a robot whose profile is not known (a serial robot)."""

WHEELS: tuple[tuple[str, str], ...] = tuple(
    (side, kind) for side in ("left", "right") for kind in ("command", "actual"))
TELEMETRY_KEY = {"command": "cmd", "actual": "actual"}
RECORDED: tuple[str, ...] = (
    "time_s", "true_x_mm", "true_y_mm", "true_theta_rad", "est_x_mm", "est_y_mm",
    "est_theta_rad", "target_x_mm", "target_y_mm",
    *(f"{TELEMETRY_KEY[kind]}_{side}_mm_s" for side, kind in WHEELS),
    "status", "sonar_range_mm", "echo_x_mm", "echo_y_mm", "sonar_x_mm", "sonar_y_mm")
"""The telemetry columns a recording holds (``robot.telemetry.COLUMNS``; not the path
pose, which the telemetry then need not compute)."""


@dataclass
class Polled:
    """States of a robot without telemetry, collected between batches."""

    time_s: list[float] = field(default_factory=list)
    wall_s: list[float] = field(default_factory=list)
    est: list[tuple[float, float, float]] = field(default_factory=list)
    true: list[tuple[float, float, float]] = field(default_factory=list)
    status: list[int] = field(default_factory=list)
    last: tuple[Any, ...] | None = None

    def clear(self) -> None:
        for rows in (self.time_s, self.wall_s, self.est, self.true, self.status):
            rows.clear()


class RobotStreams:
    """What the recorder keeps for one robot: its handle, what was sent, the filters."""

    def __init__(self, robot_id: int, handle: RobotHandle, kit: ColumnKit | None = None
                 ) -> None:
        self.robot_id = robot_id
        self.handle = handle
        self.kit = kit or ColumnKit()
        """What makes the arrow columns (one per recorder: its descriptors made once)."""
        self.telemetry = handle.telemetry()
        body = handle.body()
        if body is not None:
            self.body_cm: tuple[float, float] | None = (
                mm_to_cm(body.length_mm), mm_to_cm(body.width_mm))
        else:
            self.body_cm = None
        self.sent = 0  # telemetry rows taken
        self.contacts_sent = 0  # telemetry contacts taken
        self.contacts: list[tuple[float, float, str]] = []  # drawn: x_cm, y_cm, label
        self.trail = TrailSegments()
        self.paths = PathTracker()
        self.paths_dirty = False
        self.paths_time_s = 0.0
        self._paths_seen = 0  # reference paths added to ``seen``
        self.flags: int | None = None  # last status flags sent
        self._status_lines: dict[int, tuple[str, str]] = {}  # by flags: text, level
        self.polled = Polled()
        self.filters: dict[str, ChangeFilter] = {}
        self.seen = Bounds()
        """Where the robot's trail and reference paths reach (cm): what the grid covers."""

    def filter(self, name: str) -> ChangeFilter:
        """The filter of entity part ``name``."""
        found = self.filters.get(name)
        if found is None:
            found = self.filters[name] = ChangeFilter()
        return found

    def pending(self) -> int:
        """Rows collected and not yet taken."""
        if self.telemetry is not None:
            return len(self.telemetry) - self.sent
        return len(self.polled.time_s)

    # ------------------------------------------------------------------ collecting

    def poll(self, now_s: float) -> None:
        """Note the state of a robot without telemetry when it changed."""
        state = self.handle.latest()
        est = tuple(state.estimated)
        if not all(math.isfinite(v) for v in est):
            return  # nothing heard from the robot yet
        true = tuple(state.true) if state.true is not None else (math.nan,) * 3
        key = (est, true, state.status_word)
        p = self.polled
        if key == p.last:
            return
        p.last = key
        p.time_s.append(now_s)
        p.wall_s.append(time.time())
        p.est.append(est)  # type: ignore[arg-type]
        p.true.append(true)  # type: ignore[arg-type]
        p.status.append(state.status_word)

    # ------------------------------------------------------------------ sending

    def send(self, rec: Any, wall_at: Any, live: bool) -> int:
        """Send what was collected since the last call; the number of ticks taken.
        ``wall_at(sim_s)`` gives the wall time of session times (None when not live)."""
        if self.telemetry is not None:
            return self._send_telemetry(rec, wall_at)
        return self._send_polled(rec, live)

    def _send_telemetry(self, rec: Any, wall_at: Any) -> int:
        """The telemetry's new rows, read with the last row taken before them (row 0 of
        the block, when there is one) so that each entity's filter compares with it and
        sends the row it held back without copying it in (:meth:`ChangeFilter.take_block`).
        Every conversion is one array operation over the block; an entity whose rows all
        changed gets views of them."""
        tel = self.telemetry
        assert tel is not None
        n = len(tel) - self.sent
        if n <= 0:
            return 0
        repeats = self.sent > 0
        cols = tel.columns(self.sent - 1 if repeats else 0, RECORDED)
        self.sent += n
        tel.release(self.sent - 1)  # sent: the session need not keep them (but the last)
        t = cols["time_s"]
        wall = wall_at(t)
        stamps = ent.time_stamps(t, wall)  # rerun's times, converted once for every entity
        tx, ty = mm_to_cm(cols["true_x_mm"]), mm_to_cm(cols["true_y_mm"])
        parts: dict[str, tuple[np.ndarray, ...]] = {
            "true": (tx, ty, cols["true_theta_rad"]),
            "estimate": (mm_to_cm(cols["est_x_mm"]), mm_to_cm(cols["est_y_mm"]),
                         cols["est_theta_rad"]),
            "target": (mm_to_cm(cols["target_x_mm"]), mm_to_cm(cols["target_y_mm"])),
        }
        for side, kind in WHEELS:
            parts[f"{side}/{kind}"] = (cols[f"{TELEMETRY_KEY[kind]}_{side}_mm_s"],)
        parts["sonar"] = _sonar_columns(cols)
        for name, values in parts.items():
            self._emit(rec, name, self.filter(name).take_block(
                Rows(*stamps, values), repeats_last=repeats))
        new = slice(1 if repeats else 0, None)
        self._send_status(rec, t[new], None if wall is None else wall[new],
                          cols["status"][new].astype(np.int64))
        self._send_trail(rec, tx[new], ty[new], float(t[-1]),
                         None if wall is None else float(wall[-1]))
        self._send_contacts(rec, wall_at)
        return n

    def _send_contacts(self, rec: Any, wall_at: Any) -> None:
        """The body's new contacts: the point (``contact``, with the points before it) and
        the robot's ERROR message as a console line."""
        tel = self.telemetry
        assert tel is not None
        new = tel.contacts_from(self.contacts_sent)
        if not new:
            return
        self.contacts_sent = tel.contact_count
        t = np.array([c.time_s for c in new])
        wall = wall_at(t)
        idx = ent.time_indexes(t, wall, self.kit)
        points, labels = [], []
        for c in new:
            self.contacts.append((mm_to_cm(c.x_mm), mm_to_cm(c.y_mm), f"hit {c.name}"))
            del self.contacts[:-ent.CONTACTS_DRAWN]
            points.append(np.array([p[:2] for p in self.contacts]))
            labels.append([p[2] for p in self.contacts])
        ent.send_contacts(rec, self.robot_id, idx, points, labels)
        ent.send_text(rec, ent.CONSOLE, idx,
                      [f"robot {self.robot_id} ! {c.message}" for c in new], ["ERROR"] * len(new))

    def _send_polled(self, rec: Any, live: bool) -> int:
        p = self.polled
        n = len(p.time_s)
        if not n:
            return 0
        t = np.array(p.time_s)
        wall = np.array(p.wall_s) if live else None
        est = np.array(p.est, dtype=np.float64)
        true = np.array(p.true, dtype=np.float64)
        ex, ey = mm_to_cm(est[:, 0]), mm_to_cm(est[:, 1])
        self._part(rec, "estimate", Rows(t, wall, (ex, ey, est[:, 2])))
        has_true = np.isfinite(true).all(axis=1)
        if has_true.any():
            tt = true[has_true]
            self._part(rec, "true", Rows(t[has_true], None if wall is None else
                                         wall[has_true],
                                         (mm_to_cm(tt[:, 0]), mm_to_cm(tt[:, 1]), tt[:, 2])))
        self._send_status(rec, t, wall, np.array(p.status, dtype=np.int64))
        # polled robots: the trail of what the robot reported
        self._send_trail(rec, ex, ey, float(t[-1]), None if wall is None else float(wall[-1]))
        p.clear()
        return n

    def _part(self, rec: Any, name: str, rows: Rows) -> None:
        """Send the rows of entity part ``name`` (true, estimate, target, sonar, or a wheel
        ``side/kind``) that are worth sending."""
        self._emit(rec, name, self.filter(name).take(rows))

    def _emit(self, rec: Any, name: str, rows: Rows) -> None:
        if not len(rows):
            return
        kit = self.kit
        idx = ent.time_indexes(rows.sim_s, rows.wall_s, kit)
        v, rid = rows.values, self.robot_id
        if name in ("true", "estimate"):
            ent.send_pose_rows(rec, ent.robot_entity(rid, name), idx, v[0], v[1], v[2], kit=kit)
        elif name == "target":
            ent.send_points(rec, ent.robot_entity(rid, name), idx, v[0], v[1], kit=kit)
        elif name == "sonar":  # columns: echo x, y, range, sensor x, y
            ent.send_sonar(rec, ent.robot_entity(rid, name), idx, np.column_stack(v[3:5]),
                           np.column_stack(v[0:2]), v[2])
        else:
            side, kind = name.split("/")
            ent.send_scalars(rec, ent.wheel_entity(rid, side, kind), idx, v[0], kit=kit)

    def _send_status(self, rec: Any, t: np.ndarray, wall: np.ndarray | None,
                     words: np.ndarray) -> None:
        flags = words & FLAG_MASK
        prev = np.concatenate([[-1 if self.flags is None else self.flags], flags[:-1]])
        changed = np.flatnonzero(flags != prev)
        if not len(changed):
            return
        self.flags = int(flags[-1])
        lines = [self._status_line(f) for f in flags[changed].tolist()]
        text = [line for line, _ in lines]
        level = [lvl for _, lvl in lines]
        idx = ent.time_indexes(t[changed], None if wall is None else wall[changed], self.kit)
        ent.send_text(rec, ent.status_entity(self.robot_id), idx, text, level)

    def _status_line(self, flags: int) -> tuple[str, str]:
        """The status entity's text and level of ``flags`` (made once per flags value: a
        robot's status takes a few values, a thousand times in a long session)."""
        found = self._status_lines.get(flags)
        if found is None:
            found = self._status_lines[flags] = (
                f"robot {self.robot_id}: {' '.join(status_names(flags))}",
                ent.status_level(flags))
        return found

    def _send_trail(self, rec: Any, x_cm: np.ndarray, y_cm: np.ndarray, sim_s: float,
                    wall_s: float | None) -> None:
        segment = self.trail.extend(x_cm, y_cm)
        self.seen.add(segment)
        if len(segment) >= 2:
            ent.log_strips(rec, ent.robot_entity(self.robot_id, "trail"), [segment], sim_s,
                           wall_s, kit=self.kit)

    def send_paths(self, rec: Any, wall_s: float | None) -> None:
        """The reference paths, when one was added since the last call."""
        if not self.paths_dirty:
            return
        strips = self.paths.strips_cm()
        self.seen.add(strips[self._paths_seen:])  # the new ones: the others are in already
        self._paths_seen = len(strips)
        ent.log_strips(rec, ent.robot_entity(self.robot_id, "path"), strips,
                       self.paths_time_s, wall_s, points=self.paths.ends_cm(), kit=self.kit)
        self.paths_dirty = False

    def close(self, rec: Any) -> None:
        """Send the rows held back (the ends of the last runs of equal values)."""
        for name, filt in self.filters.items():
            rows = filt.close()
            if rows is not None:
                self._emit(rec, name, rows)


def _sonar_columns(cols: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """The sonar entity's columns: echo x, y, range, sensor x, y (cm). The ray starts at the
    sonar that saw the echo (``sonar_x/y_mm``: of a ring, the one whose echo was the
    nearest); with no echo nothing is drawn, so the sensor's place is left out then (NaN)
    and a robot whose sonar sees nothing sends no sonar rows while it drives."""
    echo_x, echo_y = mm_to_cm(cols["echo_x_mm"]), mm_to_cm(cols["echo_y_mm"])
    unseen = ~(np.isfinite(echo_x) & np.isfinite(echo_y))
    sensor_x, sensor_y = mm_to_cm(cols["sonar_x_mm"]), mm_to_cm(cols["sonar_y_mm"])
    sensor_x[unseen] = np.nan
    sensor_y[unseen] = np.nan
    return echo_x, echo_y, mm_to_cm(cols["sonar_range_mm"]), sensor_x, sensor_y
