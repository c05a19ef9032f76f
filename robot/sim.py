"""A simulated robot: the robot's own executive on a simulated plant, with sonar and
telemetry. The emulator behind a serial port runs exactly this, one tick per poll period."""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from robot.commands import Command
from robot.executive import Executive
from robot.frames import Pose
from robot.plant import Plant
from robot.profile import RobotProfile
from robot.sonar import cast_beam, cast_cone
from robot.sonar_ring import cast_cones, heeded
from robot.status import PoseReport
from robot.telemetry import ROW, Telemetry
from robot.units import deg_to_rad

if TYPE_CHECKING:
    from robot.contact import Contact
    from robot.sonar import Obstacles

NAN = math.nan
INF = math.inf
_pack = ROW.pack

REST_ROW_PERIOD_S = 1.0
"""While a robot's wheels take no pulses and nothing else about it changes (poses, wheel
commands, status, active command, FIFO depth, target, whether the sonar has an echo), its
telemetry keeps one row a second instead of one a tick; the last unchanged row before the
next change is kept too, so that holding each row's values until the next row gives back
every tick. A robot idling in a long console session then costs 1 row/s, not 100."""


def placed_pose(profile: RobotProfile, rng: np.random.Generator, pose: Pose) -> Pose:
    """Where the robot really stands when a person puts it down at ``pose``: the profile's
    placement error, drawn from ``rng`` (three normals, drawn even when the sigmas are zero, so
    a profile change does not shift the rest of the random stream)."""
    e = profile.errors
    dx, dy, dt = rng.standard_normal(3).tolist()  # floats: numpy scalars would make every
    # plant step numpy scalar arithmetic (the same numbers, four times slower)
    return (pose[0] + e.placement_sigma_mm * dx, pose[1] + e.placement_sigma_mm * dy,
            pose[2] + deg_to_rad(e.placement_sigma_deg) * dt)


def _heeded_mounts(profile: RobotProfile) -> list[tuple[float, float, float, float]]:
    """(x_mm, y_mm, heading_rad, cone half angle rad) of each sonar the stop rule heeds."""
    mounts = profile.sonars
    return [(m.x_mm, m.y_mm, deg_to_rad(m.heading_deg), deg_to_rad(m.cone_half_angle_deg))
            for m in (mounts[i] for i in heeded(mounts))]


class SimRobot:
    """One simulated robot.

    - ``profile``: the robot's description and error model.
    - ``rng``: the only source of randomness (placement, slip noise, sonar noise).
    - ``start_pose``: where the robot is put down, (x_mm, y_mm, theta_rad) in the reference
      frame; the robot believes it stands exactly there, the body stands off by the placement
      error.
    - ``obstacles``: the workspace (``robot.sonar.Obstacles``, reference frame), or None for
      open floor: what the sonar sees and what the body collides with (``robot.contact``:
      the plant stops the body at the touch, the bumper puts the robot in ERROR; the
      contacts are ``contacts`` and the telemetry's).
    - ``driven_m``: metres its wheels rolled before (wheel wear, ``robot.wear``).
    - ``record``: keep telemetry, one row per tick, and while the robot rests unchanged one
      row every ``rest_row_period_s`` (:data:`REST_ROW_PERIOD_S`; 0 keeps every tick).
    """

    def __init__(self, profile: RobotProfile, rng: np.random.Generator | None = None,
                 start_pose: Pose = (0.0, 0.0, 0.0), obstacles: Obstacles | None = None,
                 driven_m: float = 0.0, record: bool = True,
                 rest_row_period_s: float = REST_ROW_PERIOD_S) -> None:
        self.profile = profile
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.executive = Executive(profile)
        ex = self.executive
        ex.x_mm, ex.y_mm, ex.theta_rad = start_pose
        self.placed_pose = placed_pose(profile, self.rng, start_pose)
        """Where the body was truly put down (the placement error's draw)."""
        self.plant = Plant(profile, self.rng, self.placed_pose, driven_m)
        self.telemetry = Telemetry() if record else None
        self._inbox = self.telemetry.inbox if self.telemetry is not None else []
        self.first_contact: Contact | None = None
        """The first contact of the body with an obstacle (None: it never touched one)."""
        self.last_contact: Contact | None = None
        """The newest contact of the body with an obstacle."""
        self.contact_count = 0
        self._obstacles: Obstacles | None = None
        self.obstacles = obstacles
        self._sonar_early = INF
        self._sonar_range = INF
        self._echo: tuple[float, float] = (NAN, NAN)
        self._sensor: tuple[float, float] = (NAN, NAN)  # the sonar that saw the echo
        self._mounts = _heeded_mounts(profile)
        self._last_true: Pose = self.plant.pose
        self.rest_row_period_s = rest_row_period_s
        self._rest_state: tuple[object, ...] | None = None  # what an unchanged row repeats
        self._rest_row_time_s = -INF  # time of the last row kept while at rest
        self._held_row: bytes | None = None  # the last row left out at rest (packed)
        self._held_sonar: tuple[float, ...] | None = None  # its sonar, when not noted yet
        self._seen: int | None = None  # the state key of the last kept row (_record)
        self._moving_seen: int | None = None  # the same while moving, else None
        self._state_key: int | None = None  # the key of _state
        self._noted: int | None = None  # the key of the state last noted
        self._state: tuple[int, int, int, int] = (-1, 0, 0, 0)  # frame, status, seq, depth
        self._sonar_new = True  # the sonar's values not noted yet

    # ------------------------------------------------------------------ commands

    def submit(self, command: Command) -> PoseReport | None:
        """Give the robot a command (see :meth:`robot.executive.Executive.submit`)."""
        return self.executive.submit(command)

    # ------------------------------------------------------------------ the workspace

    @property
    def obstacles(self) -> Obstacles | None:
        """The workspace the sonar sees and the body collides with (None: open floor)."""
        return self._obstacles

    @obstacles.setter
    def obstacles(self, obstacles: Obstacles | None) -> None:
        self._obstacles = obstacles
        if obstacles is None or obstacles.is_empty:
            self.plant.contact_model = None
            return
        from robot.contact import ContactModel

        g = self.profile.geometry
        self.plant.contact_model = ContactModel(obstacles, 0.5 * g.body_length_mm,
                                                0.5 * g.body_width_mm)

    # ------------------------------------------------------------------ time

    @property
    def time_s(self) -> float:
        """Simulated time since the robot was put down."""
        return self.executive.time_s

    def tick(self) -> None:
        """One control period: sonar, executive, plant, telemetry.

        The telemetry row (``robot.telemetry.PER_TICK``: what the executive and the plant
        hold, the temporary target in its path frame) is packed here at once; a moving
        robot whose state key is the last kept row's (:meth:`_record`) only appends it."""
        ex = self.executive
        plant = self.plant
        if self._obstacles is not None:
            self._sense()
        start = plant.pose
        touched = plant.contact  # the bumper: pressed since the last period's touch
        if touched is None:
            pulses_left, pulses_right = ex.tick(self._sonar_range)
        else:
            pulses_left, pulses_right = ex.tick(self._sonar_range, touched.message)
        true = plant.step(pulses_left, pulses_right, ex.cmd_left_mm_s, ex.cmd_right_mm_s)
        self._last_true = start
        if touched is None and plant.contact is not None:  # a new touch: the bumper closes
            self._note_contact(plant.contact)
        if self.telemetry is not None:
            aim = ex._aim
            if aim is None:
                aim_x = aim_y = NAN
            else:
                aim_x, aim_y, _ = aim
            true_x, true_y, true_theta = true
            row = _pack(ex.time_s, true_x, true_y, true_theta, ex.x_mm, ex.y_mm, ex.theta_rad,
                        aim_x, aim_y, ex.cmd_left_mm_s, ex.cmd_right_mm_s, plant.speed_left_mm_s,
                        plant.speed_right_mm_s, pulses_left, pulses_right)
            if (pulses_left or pulses_right) and ex.changes == self._moving_seen:
                self._inbox.append(row)  # moving, and nothing to note
            else:
                self._record(row, true, pulses_left, pulses_right, aim_x, aim_y)

    def _note_contact(self, contact: Contact) -> None:
        period = self.profile.timing.control_period_s
        dated = dataclasses.replace(
            contact, time_s=self.executive.time_s - period + contact.fraction * period)
        self.plant.contact = dated
        self.last_contact = dated
        if self.first_contact is None:
            self.first_contact = dated
        self.contact_count += 1
        if self.telemetry is not None:
            self.telemetry.note_contact(dated)

    def _record(self, row: bytes, true: Pose, pulses_left: float, pulses_right: float,
                aim_x: float, aim_y: float) -> None:
        """Keep this tick's packed telemetry row, noting the state and the sonar first when
        they changed, or hold it back while at rest and unchanged (:data:`REST_ROW_PERIOD_S`).
        The telemetry computes the path pose and the target in the reference frame when
        read, for all rows at once.

        Whether the state changed is known without computing it: the executive bumps
        ``changes`` where it may have (and IDLE follows the wheels), so the key of a row is
        that count, complemented while both wheel commands are zero; ``_sense`` clears the
        keys seen when the sonar's values changed. ``_moving_seen`` is the key of the last
        kept row when it was moving with all noted: the next moving row with that key is
        only appended (:meth:`tick`)."""
        ex = self.executive
        left, right = ex.cmd_left_mm_s, ex.cmd_right_mm_s
        if pulses_left or pulses_right:  # moving: every tick (and a wheel command not zero)
            key = ex.changes
            if self._rest_state is not None:
                self._rest_state = None
                self._flush_held()
        else:
            key = ex.changes if left or right else ~ex.changes
            state = (true, ex.x_mm, ex.y_mm, ex.theta_rad, aim_x, aim_y, left, right,
                     self._state_of(key), math.isfinite(self._sonar_range))
            if state == self._rest_state:
                if ex.time_s - self._rest_row_time_s < self.rest_row_period_s - 1e-9:
                    self._held_row = row
                    self._held_sonar = self._sonar_values() if self._sonar_new else None
                    return
                self._held_row = None  # this period's row stands for the ones held back
            else:
                self._flush_held()
            self._rest_state = state
            self._rest_row_time_s = ex.time_s
        if key != self._seen:
            self._note(key)
        self._inbox.append(row)
        self._moving_seen = key if self._rest_state is None else None

    def _state_of(self, key: int) -> tuple[int, int, int, int]:
        """The path frame's number, status word, active command and FIFO depth, computed
        again only when the state key changed."""
        if key != self._state_key:
            ex, telemetry = self.executive, self.telemetry
            assert telemetry is not None
            self._state = (telemetry.frame_number(ex.frame), ex.status_word, ex.active_seq,
                           len(ex.fifo))
            self._state_key = key
        return self._state

    def _note(self, key: int) -> None:
        """Note in the telemetry the state and the sonar of the row about to be appended
        (each kept once per change)."""
        telemetry = self.telemetry
        assert telemetry is not None
        if key != self._noted:
            frame, status, seq, depth = self._state_of(key)
            telemetry.note_state(frame, frame, status, seq, depth)
            self._noted = key
        if self._sonar_new:
            echo, sensor = self._echo, self._sensor
            telemetry.note_sonar(self._sonar_early, self._sonar_range, echo[0], echo[1],
                                 sensor[0], sensor[1])
            self._sonar_new = False
        self._seen = key

    def _flush_held(self) -> None:
        """Append the row held back at rest, if any (its state is the last row's)."""
        if self._held_row is None:
            return
        if self._held_sonar is not None:
            assert self.telemetry is not None
            self.telemetry.note_sonar(*self._held_sonar)
        self._inbox.append(self._held_row)
        self._held_row = None

    def _sonar_values(self) -> tuple[float, ...]:
        """The sonar's values as ``robot.telemetry.SONAR`` orders them."""
        return (self._sonar_early, self._sonar_range, *self._echo, *self._sensor)

    def _sense(self) -> None:
        """The two 5 ms readings of the last period, halfway through it and at its end, of
        every sonar the stop rule heeds (``robot.sonar_ring.heeded``: those that look where
        the robot is going); each instant's reading is the nearest echo of those sonars.
        One sonar is read with ``cast_cone`` (or ``cast_beam``) per reading, a ring with one
        ``cast_cones`` call for all its readings of the period."""
        obstacles = self._obstacles
        assert obstacles is not None  # tick senses only with obstacles
        before = (self._sonar_early, self._sonar_range, self._echo, self._sensor)
        s = self.profile.sonar
        a, b = self._last_true, self.plant.pose
        sensors = []  # (x, y, heading, half angle): every heeded sonar halfway, then at the end
        for px, py, pt in (((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2), b):
            c, sn = math.cos(pt), math.sin(pt)
            for mx, my, mh, half in self._mounts:
                sensors.append((px + c * mx - sn * my, py + sn * mx + c * my, pt + mh, half))
        k = len(self._mounts)
        if s.n_rays:
            got = [cast_beam(obstacles, *q, s.max_range_mm, s.n_rays) for q in sensors]
        elif k == 1:
            got = [cast_cone(obstacles, *q, s.max_range_mm) for q in sensors]
        else:
            q = np.array(sensors)
            ranges, ex, ey = cast_cones(obstacles, q[:, 0], q[:, 1], q[:, 2], q[:, 3],
                                        s.max_range_mm)
            got = list(zip(ranges.tolist(), ex.tolist(), ey.tolist(), strict=True))
        noise = s.range_noise_mm
        best = INF
        j = k
        for i, reading in enumerate(got):
            rng_mm = reading[0]
            if noise and rng_mm != INF:
                rng_mm = max(0.0, rng_mm + noise * float(self.rng.standard_normal()))
            if i == k:
                self._sonar_early = best
                best = INF
            if rng_mm < best or i == k:
                best, j = rng_mm, i
        self._sonar_range = best
        if best != INF:
            self._echo = (float(got[j][1]), float(got[j][2]))
            self._sensor = (sensors[j][0], sensors[j][1])
        else:
            self._echo = self._sensor = (NAN, NAN)
        if (self._sonar_early, best, self._echo, self._sensor) != before:  # noted when kept
            self._sonar_new = True
            self._seen = self._moving_seen = None

    def run(self, duration_s: float) -> None:
        """Advance by ``duration_s`` of simulated time (whole periods)."""
        for _ in range(round(duration_s / self.profile.timing.control_period_s)):
            self.tick()

    def run_until_idle(self, max_s: float = 600.0) -> bool:
        """Tick until every queued command is done and the robot rests, at most ``max_s``
        simulated seconds; True when it went idle."""
        ex = self.executive
        for _ in range(round(max_s / self.profile.timing.control_period_s)):
            if ex.is_idle:
                return True
            self.tick()
        return ex.is_idle

    # ------------------------------------------------------------------ state

    @property
    def true_pose(self) -> Pose:
        """Where the body really is (reference frame)."""
        return self.plant.pose

    @property
    def estimated_pose(self) -> Pose:
        """Where the robot believes it is (reference frame)."""
        return self.executive.estimated_pose

    @property
    def sonar(self) -> tuple[float, float, float]:
        """The latest sonar reading: range (mm from the sensor, inf for no echo) and echo point."""
        return (self._sonar_range, *self._echo)

    def clone(self) -> SimRobot:
        """An independent copy in the same state, random stream included (SIMULATION mode)."""
        return copy.deepcopy(self)
