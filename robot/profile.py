"""Robot profiles: the geometry, timing, limits, gains, sonar and error model of one robot,
read from a TOML file (``robot/profiles/<name>.toml`` or any path).

Every key is required and checked; a bad value raises :class:`robot.errors.ProfileError`
naming the file and the key, e.g. ``paper.toml: controller.k1: must be in [0, 1), got 1.2``.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robot.controller import Gains
from robot.errors import ProfileError
from robot.files import read_user_text
from robot.profile_rules import (
    COUNT,
    any_number,
    check_field,
    exact_table,
    half_angle_deg,
    non_negative,
    positive,
    seed_list,
    unit_interval,
)

PROFILE_DIR = Path(__file__).with_name("profiles")
PROFILE_MAX_BYTES = 256 * 1024
"""Largest profile file read (a profile is a page of TOML)."""


@dataclass(frozen=True, slots=True)
class Geometry:
    """Wheelbase T and mm per pulse H_L, H_R as the robot believes them; body size for drawing."""

    wheelbase_mm: float
    mm_per_pulse_left: float
    mm_per_pulse_right: float
    body_length_mm: float
    body_width_mm: float
    sonar_offset_mm: float


@dataclass(frozen=True, slots=True)
class PlantGeometry:
    """The true body's wheelbase and mm per pulse of each wheel before the ``[errors]`` act on
    them (diameter mismatch, wheelbase error, wear): the optional table ``[plant]``. Absent,
    the body is what the robot believes (``[geometry]``); an odometry calibration
    (``workbench calibrate umbmark``) changes what the robot believes and declares here what
    the body was, so the true plant stays what it was (docs/calibration.md)."""

    wheelbase_mm: float
    mm_per_pulse_left: float
    mm_per_pulse_right: float

    @classmethod
    def of(cls, geometry: Geometry) -> PlantGeometry:
        """The wheelbase and mm per pulse of ``geometry``."""
        return cls(geometry.wheelbase_mm, geometry.mm_per_pulse_left,
                   geometry.mm_per_pulse_right)


@dataclass(frozen=True, slots=True)
class Timing:
    """Control period tau and sonar period, in seconds."""

    control_period_s: float
    sonar_period_s: float


@dataclass(frozen=True, slots=True)
class Motion:
    """Speed limits, acceleration limits, SPIN and manual speeds, FIFO capacity."""

    speed_min_mm_s: float
    speed_max_mm_s: float
    speed_default_mm_s: float
    wheel_accel_mm_s2: float
    path_decel_mm_s2: float
    spin_speed_mm_s: float
    manual_speed_mm_s: float
    manual_hold_s: float
    fifo_capacity: int


@dataclass(frozen=True, slots=True)
class SonarMount:
    """One sonar of a ring: where it sits on the body (``x_mm`` ahead of the wheel axle's
    centre, ``y_mm`` to its left), where it looks (``heading_deg``, counter-clockwise from
    the robot's heading) and its cone's half angle."""

    x_mm: float
    y_mm: float
    heading_deg: float
    cone_half_angle_deg: float


@dataclass(frozen=True, slots=True)
class SonarSpec:
    """The ultrasonic sensors: cone, range, noise, and the obstacle stop rule.
    ``n_rays``: 0 models each beam as the exact cone (the nearest point of anything inside
    it, ``robot.sonar.cast_cone``); N >= 1 as a fan of N rays (``cast_beam``).

    ``ring``: the sonars of a profile that has several (``[[sonar.ring]]``); empty for the
    paper's single forward sonar, which sits ``geometry.sonar_offset_mm`` ahead of the axle
    and has the cone ``cone_half_angle_deg`` (:attr:`RobotProfile.sonars` gives either as a
    list). With a ring, ``cone_half_angle_deg`` and ``sonar_offset_mm`` are its first
    sonar's (they are not written in such a file)."""

    max_range_mm: float
    cone_half_angle_deg: float
    n_rays: int
    range_noise_mm: float
    stop_margin_mm: float
    resume_hysteresis_mm: float
    ring: tuple[SonarMount, ...] = ()


@dataclass(frozen=True, slots=True)
class ErrorModel:
    """The error sources of paper section 5, each a named parameter of the simulated plant.

    - placement_sigma_mm / placement_sigma_deg: initial placement error (x, y each; heading).
    - slip_per_accel_s2: wheel slip fraction per mm/s^2 of the wheel's acceleration: a
      wheel speeding up loses that fraction of its travel, a wheel slowing down gains it (the
      body slides on: it goes farther than the wheel turns).
    - slip_accel_sigma_s2: random slip fraction per mm/s^2 of acceleration (half-normal, with
      the sign of slip_per_accel_s2's: lost speeding up, gained braking), so slip scatters
      most where the wheels speed up and slow down.
    - slip_sigma: random slip fraction per period (half-normal: slip only loses travel).
    - wear_per_m: fraction of mm/pulse lost per metre the wheels roll, as the rubber rings
      wear (``robot.wear``); it goes on across runs: the plant is told how far the wheels
      rolled before the run.
    - scale_error: both wheels' true mm/pulse over the nominal, minus one: the rubber ring
      under the robot's weight rolls on a radius a little smaller than the one it was built
      to (and the ring's cross-section has its tolerance).
    - scale_sigma: the run-to-run part of it: each time the robot is put down, a normal draw
      times this is added to scale_error (drawn even when the sigma is 0, after the
      diameter mismatch's).
    - diameter_mismatch: the right wheel's true mm/pulse over the left's, minus one.
    - diameter_mismatch_sigma: the run-to-run part of it: each time the robot is put down,
      a normal draw times this is added to diameter_mismatch (the rubber rings' rolling radii
      vary from run to run; paper section 5's third cause, "the parameters change").
    - wheelbase_error_mm: true wheelbase minus the nominal one.
    - pulse_quantization: whole pulses per period (true: the stepper's nature).
    """

    placement_sigma_mm: float
    placement_sigma_deg: float
    slip_per_accel_s2: float
    slip_accel_sigma_s2: float
    slip_sigma: float
    wear_per_m: float
    scale_error: float
    scale_sigma: float
    diameter_mismatch: float
    diameter_mismatch_sigma: float
    wheelbase_error_mm: float
    pulse_quantization: bool

    SOURCES = (
        "placement", "slip", "wear", "scale", "diameter", "wheelbase", "quantization",
    )

    def only(self, source: str) -> ErrorModel:
        """This model with every error source but ``source`` switched off (for ablations)."""
        if source not in self.SOURCES:
            raise ProfileError(f"unknown error source {source!r}; one of {', '.join(self.SOURCES)}")
        off = ErrorModel.none()
        keep = {
            "placement": ("placement_sigma_mm", "placement_sigma_deg"),
            "slip": ("slip_per_accel_s2", "slip_accel_sigma_s2", "slip_sigma"),
            "wear": ("wear_per_m",),
            "scale": ("scale_error", "scale_sigma"),
            "diameter": ("diameter_mismatch", "diameter_mismatch_sigma"),
            "wheelbase": ("wheelbase_error_mm",),
            "quantization": (),
        }[source]
        return dataclasses.replace(off, **{k: getattr(self, k) for k in keep},
                                   pulse_quantization=True)

    @staticmethod
    def none() -> ErrorModel:
        """No error source: the ideal robot (pulses stay whole)."""
        return ErrorModel(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, True)


@dataclass(frozen=True, slots=True)
class Measurement:
    """How a trial's end pose is measured (the paper's authors measured by hand): Gaussian
    reading errors of the measured end pose, per axis of x and y (mm) and of the heading
    (degrees), of an end on the line through the start marks (read with a rule along a
    straightedge laid on them); an end off that line is located from the start marks with a
    tape and the start direction carried over to it: its position sigma grows by
    ``off_line_position_per_m_mm`` per metre of reach, its heading sigma is
    ``off_line_heading_sigma_deg`` plus ``off_line_heading_per_m_deg`` per metre
    (``trials.measure.reading_sigmas``; docs/trials.md). Not an error source of the robot:
    robot code never reads it (the robot cannot see its true pose); only ``trials`` adds it
    to the true end pose of a simulated run."""

    position_sigma_mm: float
    heading_sigma_deg: float
    off_line_heading_sigma_deg: float = 0.0
    off_line_position_per_m_mm: float = 0.0
    off_line_heading_per_m_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class FitRecord:
    """What a profile's numbers were fitted to (its optional table ``[fit]``): ``target``,
    the data they were compared with (``"paper Table 2"``); ``data_seeds``, the trial seeds
    of the simulated runs that went into the fit, ``runs_per_maneuver`` of each; ``method``,
    how (the command); ``held_out_seeds`` (optional), the seeds the fitted profile was judged
    on, which the fit never ran. A trial on one of the data seeds compares the profile with
    the data it was fitted to (in-sample); on any other seed the comparison is held out."""

    target: str
    data_seeds: tuple[int, ...]
    runs_per_maneuver: int
    method: str
    held_out_seeds: tuple[int, ...] = ()

    def in_sample(self, seed: int) -> bool:
        """Whether a trial seeded ``seed`` reruns (some of) the fit's own data."""
        return seed in self.data_seeds


@dataclass(frozen=True, slots=True)
class RobotProfile:
    """Everything that describes one robot; see ``robot/profiles/ideal.toml``. ``fit``: what
    its numbers were fitted to, None for a profile not fitted to data (``ideal``).
    ``plant``: the true body's geometry where it differs from what the robot believes
    (``geometry``), None where it does not (:attr:`true_geometry`)."""

    name: str
    description: str
    geometry: Geometry
    timing: Timing
    motion: Motion
    controller: Gains
    sonar: SonarSpec
    errors: ErrorModel
    measurement: Measurement
    fit: FitRecord | None = None
    plant: PlantGeometry | None = None

    def with_errors(self, errors: ErrorModel) -> RobotProfile:
        """The same robot with another error model (the true body's geometry kept)."""
        return dataclasses.replace(self, errors=errors)

    @property
    def sonars(self) -> tuple[SonarMount, ...]:
        """Every sonar: the ring, or the single forward one (``sonar_offset_mm`` ahead of the
        axle, looking along the heading, cone ``cone_half_angle_deg``)."""
        s = self.sonar
        if s.ring:
            return s.ring
        return (SonarMount(self.geometry.sonar_offset_mm, 0.0, 0.0, s.cone_half_angle_deg),)

    def with_ring(self, ring: tuple[SonarMount, ...]) -> RobotProfile:
        """The same robot with these sonars (the first one's place and cone also in
        ``sonar_offset_mm`` and ``cone_half_angle_deg``)."""
        if not ring:
            raise ProfileError("a ring needs at least one sonar")
        first = ring[0]
        return dataclasses.replace(
            self, sonar=dataclasses.replace(self.sonar, ring=tuple(ring),
                                            cone_half_angle_deg=first.cone_half_angle_deg),
            geometry=dataclasses.replace(self.geometry, sonar_offset_mm=first.x_mm))

    @property
    def true_geometry(self) -> PlantGeometry:
        """The true body's wheelbase and mm per pulse before the ``[errors]``: ``plant``, or
        what the robot believes (``geometry``) when the profile declares no other."""
        return self.plant if self.plant is not None else PlantGeometry.of(self.geometry)

    def error_free(self) -> RobotProfile:
        """The ideal twin: no error source, and a body exactly as the robot believes it
        (``plant`` dropped); the measurement model is kept."""
        return dataclasses.replace(self, errors=ErrorModel.none(), plant=None)

    def only(self, source: str) -> RobotProfile:
        """This robot with one error source alone (``ErrorModel.only``, for ablations). A
        declared true body (``plant``) counts as part of the source its keys belong to: the
        wheels' mm per pulse to ``diameter``, the wheelbase to ``wheelbase``; with any other
        source the body is what the robot believes."""
        errors = self.errors.only(source)
        if self.plant is None:
            return dataclasses.replace(self, errors=errors)
        believed, body = self.geometry, self.plant
        wheels = body if source == "diameter" else PlantGeometry.of(believed)
        base = body if source == "wheelbase" else PlantGeometry.of(believed)
        plant = PlantGeometry(base.wheelbase_mm, wheels.mm_per_pulse_left,
                              wheels.mm_per_pulse_right)
        return dataclasses.replace(
            self, errors=errors, plant=None if plant == PlantGeometry.of(believed) else plant)


_SECTIONS: dict[str, tuple[type, dict[str, Any]]] = {
    "geometry": (Geometry, {
        "wheelbase_mm": positive, "mm_per_pulse_left": positive,
        "mm_per_pulse_right": positive, "body_length_mm": positive,
        "body_width_mm": positive, "sonar_offset_mm": non_negative,
    }),
    "timing": (Timing, {"control_period_s": positive, "sonar_period_s": positive}),
    "motion": (Motion, {
        "speed_min_mm_s": positive, "speed_max_mm_s": positive,
        "speed_default_mm_s": positive, "wheel_accel_mm_s2": positive,
        "path_decel_mm_s2": positive, "spin_speed_mm_s": positive,
        "manual_speed_mm_s": positive, "manual_hold_s": positive, "fifo_capacity": int,
    }),
    "controller": (Gains, {
        "k1": unit_interval, "k2_mm_per_rad": non_negative, "k3_s": positive,
        "k4_mm": positive,
    }),
    "sonar": (SonarSpec, {
        "max_range_mm": positive, "cone_half_angle_deg": half_angle_deg, "n_rays": COUNT,
        "range_noise_mm": non_negative, "stop_margin_mm": non_negative,
        "resume_hysteresis_mm": non_negative,
    }),
    "errors": (ErrorModel, {
        "placement_sigma_mm": non_negative, "placement_sigma_deg": non_negative,
        "slip_per_accel_s2": non_negative, "slip_accel_sigma_s2": non_negative,
        "slip_sigma": non_negative,
        "wear_per_m": non_negative, "scale_error": any_number,
        "scale_sigma": non_negative, "diameter_mismatch": any_number,
        "diameter_mismatch_sigma": non_negative,
        "wheelbase_error_mm": any_number, "pulse_quantization": bool,
    }),
    "measurement": (Measurement, {
        "position_sigma_mm": non_negative, "heading_sigma_deg": non_negative,
        "off_line_heading_sigma_deg": non_negative,
        "off_line_position_per_m_mm": non_negative, "off_line_heading_per_m_deg": non_negative,
    }),
}


def profile_from_dict(data: dict[str, Any], source: str = "<profile>") -> RobotProfile:
    """Build and validate a profile from parsed TOML; errors name ``source`` and the key."""
    try:
        return _profile_from_dict(data)
    except ProfileError as exc:
        raise ProfileError(f"{source}: {exc}") from None


def _fit_record(table: Any) -> FitRecord | None:
    """The optional ``[fit]`` table, checked."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ProfileError("fit: must be a table [fit]")
    keys = ("target", "data_seeds", "runs_per_maneuver", "method")
    extra = set(table) - set(keys) - {"held_out_seeds"}
    if extra:
        raise ProfileError(f"fit.{sorted(extra)[0]}: unknown key")
    for key in keys:
        if key not in table:
            raise ProfileError(f"fit.{key}: missing")
    for key in ("target", "method"):
        if not isinstance(table[key], str) or not table[key]:
            raise ProfileError(f"fit.{key}: must be a non-empty string, got {table[key]!r}")
    seeds = seed_list("fit", "data_seeds", table["data_seeds"], empty=False)
    runs = check_field("fit", "runs_per_maneuver", table["runs_per_maneuver"], int)
    held = seed_list("fit", "held_out_seeds", table.get("held_out_seeds", []), empty=True)
    if set(held) & set(seeds):
        raise ProfileError(f"fit.held_out_seeds: seed {min(set(held) & set(seeds))} is also "
                           "a data seed")
    return FitRecord(table["target"], tuple(seeds), runs, table["method"], tuple(held))


_RING_KEYS = {"x_mm": any_number, "y_mm": any_number, "heading_deg": any_number,
              "cone_half_angle_deg": half_angle_deg}
_RING_REPLACES = (("geometry", "sonar_offset_mm"), ("sonar", "cone_half_angle_deg"))
"""Keys of the single forward sonar that a profile with a ring must leave out."""
MAX_RING = 32


def _ring(raw: Any) -> tuple[SonarMount, ...]:
    """The optional ``[[sonar.ring]]`` array of tables, checked."""
    if raw is None:
        return ()
    if not isinstance(raw, list) or not raw or not all(isinstance(m, dict) for m in raw):
        raise ProfileError("sonar.ring: must be an array of tables [[sonar.ring]], one per "
                           "sonar")
    if len(raw) > MAX_RING:
        raise ProfileError(f"sonar.ring: at most {MAX_RING} sonars, got {len(raw)}")
    return tuple(SonarMount(**exact_table(f"sonar.ring[{i}]", table, _RING_KEYS))
                 for i, table in enumerate(raw))


def _section(section: str, table: Any, rules: dict[str, Any], derived: set[str]
             ) -> dict[str, Any]:
    """One section's values, checked; keys in ``derived`` must be absent (a ring gives
    them)."""
    if not isinstance(table, dict):
        raise ProfileError(f"{section}: missing table [{section}]")
    extra = set(table) - set(rules) - ({"ring"} if section == "sonar" else set())
    if extra:
        raise ProfileError(f"{section}.{sorted(extra)[0]}: unknown key")
    values = {}
    for key, rule in rules.items():
        if key in derived:
            if key in table:
                raise ProfileError(f"{section}.{key}: a profile with [[sonar.ring]] gives each "
                                   "sonar's place and cone there; leave this key out")
            values[key] = 0.0
        elif key not in table:
            raise ProfileError(f"{section}.{key}: missing")
        else:
            values[key] = check_field(section, key, table[key], rule)
    return values


_PLANT_RULES = {"wheelbase_mm": positive, "mm_per_pulse_left": positive,
                "mm_per_pulse_right": positive}
"""The optional table ``[plant]`` (:class:`PlantGeometry`)."""


def _plant(table: Any) -> PlantGeometry | None:
    """The optional ``[plant]`` table, checked (every key required when it is there)."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ProfileError("plant: must be a table [plant]")
    return PlantGeometry(**exact_table("plant", table, _PLANT_RULES))


def _profile_from_dict(data: dict[str, Any]) -> RobotProfile:
    unknown = set(data) - set(_SECTIONS) - {"name", "description", "fit", "plant"}
    if unknown:
        raise ProfileError(f"unknown key {sorted(unknown)[0]!r}")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ProfileError("name: must be a non-empty string")
    sonar_table = data.get("sonar")
    ring = _ring(sonar_table.get("ring") if isinstance(sonar_table, dict) else None)
    parts: dict[str, Any] = {}
    for section, (cls, rules) in _SECTIONS.items():
        derived = {key for sec, key in _RING_REPLACES if sec == section} if ring else set()
        parts[section] = cls(**_section(section, data.get(section), rules, derived))
    motion: Motion = parts["motion"]
    if not motion.speed_min_mm_s <= motion.speed_default_mm_s <= motion.speed_max_mm_s:
        raise ProfileError("motion.speed_default_mm_s: must lie between speed_min and speed_max")
    profile = RobotProfile(name=name, description=str(data.get("description", "")), **parts,
                           fit=_fit_record(data.get("fit")), plant=_plant(data.get("plant")))
    return profile.with_ring(ring) if ring else profile


def load_profile(name_or_path: str | Path) -> RobotProfile:
    """Load a profile by name (``ideal``, ``paper``: files in ``robot/profiles``) or path."""
    text = str(name_or_path)
    path = Path(text)
    if not text.endswith(".toml") and "/" not in text and "\\" not in text:
        path = PROFILE_DIR / f"{text}.toml"
        if not path.is_file():
            known = ", ".join(sorted(p.stem for p in PROFILE_DIR.glob("*.toml")))
            raise ProfileError(f"unknown profile {text!r}; known profiles: {known}")
    text = read_user_text(path, "profile", ProfileError, max_bytes=PROFILE_MAX_BYTES)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{path}: {exc}") from None
    return profile_from_dict(data, path.name)
