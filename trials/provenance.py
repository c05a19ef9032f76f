"""What a trial measured, said plainly in its report: the robot and profile actually used
("unknown" where the trial cannot know, as for a robot behind a port), the seed, whether the
profile was fitted to the data it is compared with (its ``[fit]`` record), what the wear
model predicts for this many runs, and the command line that repeats the experiment."""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from robot.profile import PROFILE_DIR, RobotProfile
from robot.wear import STEADY_WEAR
from trials.maneuvers import MANEUVER_NAMES
from trials.wearplan import trial_forecast

DEFAULT_PROFILE = "paper"
DEFAULT_ROBOT = "1=sim"


@dataclass(frozen=True)
class RobotRecord:
    """What a trial knows of the robot it measured, each a phrase for the report:
    ``robot``, ``profile``, ``error_sources``, ``placement``, ``measurement``, ``seeds``;
    ``reported``: what a robot behind a port told about itself; ``fit``: whether the
    profile was fitted to the data of this comparison; ``sample``: its short form,
    ``"in-sample"``, ``"in-sample in part"``, ``"held out"``, or None when it cannot be said
    (no fit, or an unknown profile); ``wear``: what the wear model predicts."""

    robot: str
    profile: str
    error_sources: str
    placement: str
    measurement: str
    seeds: str
    reported: tuple[str, ...] = ()
    fit: str = ""
    sample: str | None = None
    wear: str = ""

    @property
    def sample_note(self) -> str:
        """``sample`` with its reason, for the verdict line (empty when unknown)."""
        return {"in-sample": "in-sample: the profile was fitted to these runs",
                "in-sample in part": "in-sample in part: the profile was fitted to the first "
                                     "runs of this seed",
                "held out": "held out: the profile was fitted to other runs",
                }.get(self.sample or "", "")


@dataclass(frozen=True)
class Invocation:
    """The options of one ``workbench trial`` that define the experiment (not where its
    files go): see :func:`command_line`."""

    maneuver: str
    n: int
    seed: int
    profile: str = DEFAULT_PROFILE
    robot: str = DEFAULT_ROBOT
    layout: Path | None = None
    start: str | None = None
    ablation: bool = True
    dialect: str = "paper"

    @property
    def simulated(self) -> bool:
        """The robot is simulated in this process."""
        return self.robot.split("=", 1)[-1] == "sim"


def command_line(inv: Invocation) -> str:
    """The ``workbench trial`` command that repeats the experiment: every option that changes
    what is measured (robot, profile, layout, start pose, ablation, a serial robot's wire
    dialect); the seed only for a simulated robot (a robot behind a port draws its own
    randomness)."""
    words = ["workbench", "trial", inv.maneuver, "--n", str(inv.n)]
    if inv.simulated:
        words += ["--seed", str(inv.seed)]
    if inv.robot != DEFAULT_ROBOT:
        words += ["--robot", inv.robot]
    if inv.profile != DEFAULT_PROFILE and inv.simulated:
        words += ["--profile", inv.profile]
    if inv.layout is not None:
        words += ["--layout", str(inv.layout)]
    if inv.start is not None:
        words += ["--start", inv.start]
    if not inv.ablation and inv.simulated:
        words.append("--no-ablation")
    if inv.dialect != "paper" and not inv.simulated:
        words += ["--dialect", inv.dialect]
    return shlex.join(words)


def profile_source(profile_arg: str) -> str:
    """Where a ``--profile`` came from: a file of ``robot/profiles`` or the path given."""
    path = Path(profile_arg)
    if path.suffix == ".toml" or len(path.parts) > 1:
        return str(path)
    return f"robot/profiles/{(PROFILE_DIR / f'{profile_arg}.toml').name}"


def fit_statement(profile: RobotProfile, seed: int, n: int, open_floor: bool = True
                  ) -> tuple[str, str | None]:
    """Whether this trial compares ``profile`` with the data it was fitted to: a sentence
    and ``"in-sample"``, ``"in-sample in part"``, ``"held out"`` or None (not fitted).
    The fits run on open floor: a trial in a layout (``open_floor`` False) is held out."""
    fit = profile.fit
    if fit is None:
        return (f"the profile `{profile.name}` declares no fit (no `[fit]` table): its numbers "
                "were not fitted to data", None)
    seeds = ", ".join(str(s) for s in fit.data_seeds)
    source = (f"fitted to {fit.target} on data seed{'s' if len(fit.data_seeds) > 1 else ''} "
              f"{seeds}, {fit.runs_per_maneuver} runs per maneuver (`{fit.method}`)")
    if not fit.in_sample(seed):
        judged = (f" (it is one of the held-out seeds the fitted profile was judged on, "
                  f"{_seed_list(fit.held_out_seeds)})" if seed in fit.held_out_seeds else "")
        return (f"**held out**: the profile `{profile.name}` was {source}; this trial's seed "
                f"{seed} was not among them{judged}", "held out")
    if not open_floor:
        return (f"**held out**: the profile `{profile.name}` was {source} on open floor; this "
                "trial runs in a layout, whose sonar and obstacles change the runs",
                "held out")
    if n <= fit.runs_per_maneuver:
        return (f"**in-sample**: the profile `{profile.name}` was {source}, and this trial "
                f"(seed {seed}, {n} runs) reruns those runs: the comparison with "
                f"{fit.target} shows the fit's own residuals, not a test of the model (a "
                "trial on another seed is held out)", "in-sample")
    return (f"**in-sample in part**: the profile `{profile.name}` was {source}; of this "
            f"trial's {n} runs per maneuver (seed {seed}) the first "
            f"{fit.runs_per_maneuver} are the fit's own and the rest are held out",
            "in-sample in part")


def _seed_list(seeds: Sequence[int]) -> str:
    """``0 to 11`` for a run of consecutive seeds, else ``0, 3, 7``."""
    if len(seeds) > 2 and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]} to {seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def wear_statement(profile: RobotProfile, n: int,
                   maneuvers: Sequence[str] = MANEUVER_NAMES) -> tuple[str, bool]:
    """What the profile's wear model predicts for ``n`` runs of each of ``maneuvers`` driven
    in turn by one robot, and whether the robot stays steady over them (robot.wear)."""
    f = trial_forecast(profile, maneuvers, n)
    if profile.errors.wear_per_m <= 0:
        return ("the profile has no wheel wear: every run measures the same robot", True)
    text = (f"one robot drives the maneuvers in turn ({', '.join(maneuvers)}); from the "
            f"first run to the last the wheels lose {100 * f.change:.2f}% of their "
            f"mm per pulse (`wear_per_m` {profile.errors.wear_per_m:g} per metre rolled"
            + (", down to the worn ring" if f.capped else "") + ")")
    if f.steady:
        return text + f"; within the {100 * STEADY_WEAR:g}% the robot holds steady", True
    return (text + f": more than the {100 * STEADY_WEAR:g}% within which it holds steady "
            f"(up to {f.steady_runs} runs of each), so the last runs measure a different robot "
            "than the first", False)


def simulated_record(profile: RobotProfile, profile_arg: str, seed: int, n: int,
                     open_floor: bool = True, maneuvers: Sequence[str] = MANEUVER_NAMES
                     ) -> RobotRecord:
    """The record of a trial on a robot simulated here (in a layout: ``open_floor`` False)."""
    e, m = profile.errors, profile.measurement
    fit, sample = fit_statement(profile, seed, n, open_floor)
    return RobotRecord(
        robot="simulated in this process (`robot.sim.SimRobot`, one body per run, put down "
              "anew at the start pose)",
        profile=f"`{profile.name}` ({profile_source(profile_arg)})",
        error_sources="the profile's `[errors]`",
        placement=(f"the profile's placement error (σ {e.placement_sigma_mm:g} mm in x and y, "
                   f"{e.placement_sigma_deg:g} deg of heading)"),
        measurement=("from marks at where the body was truly put down (the placement does "
                     "not enter the errors), plus the profile's `[measurement]` reading errors "
                     f"(σ {m.position_sigma_mm:g} mm in x and y, {m.heading_sigma_deg:g} deg "
                     "for an end on the start line; off it "
                     f"+{m.off_line_position_per_m_mm:g} mm per metre of reach and "
                     f"{m.off_line_heading_sigma_deg:g} deg "
                     f"+{m.off_line_heading_per_m_deg:g} deg per metre)"),
        seeds=(f"{seed}: run i of maneuver M draws only from (seed {seed}, crc32(M), i), the "
               "CSV's `seed` column"),
        fit=fit, sample=sample, wear=wear_statement(profile, n, maneuvers)[0])


def serial_record(robot_spec: str, truth_runs: int, typed_runs: int,
                  reported: tuple[str, ...]) -> RobotRecord:
    """The record of a trial on a robot behind a port: ``truth_runs`` measured through its
    true-pose query, ``typed_runs`` typed by the person who measured them; ``reported``:
    what the robot told about itself."""
    if typed_runs == 0:
        placement = ("none: the robot (the emulator) is not put down again; each run is "
                     "measured from where its body truly stood when the run began")
        measurement = "the robot's true-pose query (`Y`: the emulator's own body), exact"
    elif truth_runs == 0:
        placement = "by hand, on the start pose (its error unknown)"
        measurement = "typed in by the person who measured the end pose (reading error unknown)"
    else:
        placement = "mixed: see the measurement"
        measurement = (f"{truth_runs} runs through the robot's true-pose query, {typed_runs} "
                       "typed in by hand")
    return RobotRecord(
        robot=f"behind a port (`{robot_spec}`)",
        profile="unknown: a robot behind a port does not report its profile",
        error_sources="unknown", placement=placement, measurement=measurement,
        seeds="none: the robot's randomness is its own (the emulator's `--seed`), unknown "
              "here; the CSV's `seed` column is empty",
        reported=reported, fit="unknown (the robot's profile is unknown)", sample=None,
        wear="unknown")

