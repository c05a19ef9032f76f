"""`workbench calibrate umbmark`: measure a robot's systematic odometry errors with
Borenstein and Feng's bidirectional square, write a profile with corrected odometry
constants, and report before and after (docs/calibration.md).

Thin: the runs, the derivation and the reports are ``trials.umbmark``; this module checks the
options, opens a serial robot and asks its operator (``workbench.umbmark_serial``), puts the
square in a layout (``workbench.umbmark_layout``), writes the files and prints the results.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from robot.units import mm_to_cm
from workbench.cli import app, fail
from workbench.dialect_option import DialectName, DialectOption

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from trials.umbmark.calibration import Calibration

calibrate_app = typer.Typer(
    help="Calibrate a robot's odometry (UMBmark: the bidirectional square).",
    no_args_is_help=True,
)
app.add_typer(calibrate_app, name="calibrate")


def _check_out(out: Path) -> None:
    """The calibrated profile's path must be a .toml file in a folder that exists: said now,
    before any run."""
    from workbench.errors import UsageError

    if out.suffix != ".toml":
        raise UsageError(f"--out {out}: the calibrated profile must be a .toml file")
    if out.is_dir():
        raise UsageError(f"--out {out}: is a directory, not a profile file")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"--out {out}: no such directory {folder}")


def command_line(robot: str, profile: str, side: float, n: int, seed: int, out: Path,
                 layout: Path | None, start: str | None, table2_n: int,
                 dialect: str = "paper") -> str:
    """The command that repeats the calibration (the seed and Table 2 only where simulated,
    the wire dialect only where serial and not the default)."""
    words = ["workbench", "calibrate", "umbmark", "--robot", robot, "--profile", profile,
             "--side", f"{side:g}", "--n", str(n)]
    if not robot.endswith("=sim") and dialect != "paper":
        words += ["--dialect", dialect]
    if robot.endswith("=sim"):
        words += ["--seed", str(seed)]
        if table2_n != 30:
            words += ["--table2-n", str(table2_n)]
    if layout is not None:
        words += ["--layout", str(layout)] + (["--start", start] if start else [])
    return shlex.join([*words, "--out", str(out)])


@calibrate_app.command()
def umbmark(
    out: Annotated[Path, typer.Option(help="Where to write the calibrated profile (TOML).")],
    robot: Annotated[str, typer.Option(
        "--robot", help="N=SPEC: 'sim' (default) or 'serial:URL' (the emulator's true pose, "
        "or the return position typed by its operator).")] = "1=sim",
    profile: Annotated[str, typer.Option(
        help="Profile name or TOML path: the simulated robot, or what a serial robot's "
        "odometry believes.")] = "paper",
    side: Annotated[float, typer.Option(help="Side of the square, cm.")] = 400.0,
    n: Annotated[int, typer.Option("--n", help="Runs each way (at least 2).")] = 5,
    seed: Annotated[int, typer.Option(help="Seed of a simulated robot's runs.")] = 0,
    reports: Annotated[Path, typer.Option(help="Directory for the report.")] = Path("reports"),
    layout: Annotated[Path | None, typer.Option(
        help="Workspace layout (JSON) the square must fit in; a simulated sonar sees it.")
    ] = None,
    start: Annotated[str | None, typer.Option(
        help="The layout pose the square starts from (default: 'start', if any, else the "
        "layout's origin).")] = None,
    table2_n: Annotated[int, typer.Option(
        "--table2-n", help="Runs of each Table 2 maneuver before and after (simulated "
        "robots; 0 skips).")] = 30,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object: every "
                                           "number.")] = False,
    engine: Annotated[str, typer.Option(
        help="Simulation engine: auto (the lockstep kernel where it covers the runs, "
        "scalar robots elsewhere), scalar, or batch (the kernel, or an error where it cannot "
        "run). The runs are the same on every engine.")] = "auto",
    dialect: DialectOption = DialectName.paper,
) -> None:
    """Drive the UMBmark square n times each way, derive E_d and E_b, write a profile with
    corrected odometry constants to --out, run the test again on it (simulated robots), and
    report before and after."""
    from robot.errors import LocomotionError
    from robot.files import write_atomic
    from robot.profile import load_profile
    from robot.profile_text import profile_toml
    from trials.errors import TrialError
    from trials.lockstep_runs import ENGINES
    from trials.umbmark.calibration import calibrate_measured, calibrate_simulated
    from trials.umbmark.report import report_json, report_stem, write_report
    from trials.umbmark.runs import check_runs
    from trials.umbmark.square import check_side
    from workbench import option_checks as check
    from workbench.errors import UsageError, user_message
    from workbench.runner import parse_robot_spec

    _, spec = parse_robot_spec(robot)
    if engine not in ENGINES:
        raise UsageError(f"--engine {engine}: must be one of {', '.join(ENGINES)}")
    if engine == "batch" and spec != "sim":
        raise UsageError(f"--engine batch: the kernel simulates robots; --robot {robot} is "
                         "not simulated")
    check.seed(seed)
    check.count(table2_n, "--table2-n")
    _check_out(out)
    if start is not None and layout is None:
        raise UsageError(f"--start {start!r} names a layout pose: give --layout FILE too")
    check_side(side)
    check_runs(n)
    prof = load_profile(profile)
    if spec == "sim":
        _warn_wear(prof, side, n)
    room = None
    if layout is not None:
        from workbench.umbmark_layout import square_room

        room = square_room(layout, start, side, prof)
    command = command_line(robot, profile, side, n, seed, out, layout, start, table2_n,
                           dialect.value)
    stem = report_stem(out)
    try:
        reports.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TrialError(f"{reports}: cannot make the report directory: "
                         f"{exc.strerror or exc}") from None
    try:
        if spec == "sim":
            cal = calibrate_simulated(prof, side, n, seed, obstacles=room,
                                      table2_runs=table2_n, engine=engine,
                                      step=None if json_out else _step)
        else:
            from workbench.umbmark_serial import run_serial_test

            cal = calibrate_measured(prof, run_serial_test(robot, profile, side, n, seed,
                                                                 dialect.value))
    except LocomotionError as exc:
        raise fail(f"{user_message(exc)}; nothing was written") from None
    write_atomic(out, profile_toml(cal.calibrated, _header(cal, command, profile)), TrialError)
    files = write_report(cal, reports, stem, command)
    if json_out:
        typer.echo(json.dumps({**report_json(cal), "profile_out": str(out),
                               "report": [str(f) for f in files]}, allow_nan=False))
        return
    _print(cal, out, files)


def _warn_wear(prof: RobotProfile, side_cm: float, n: int) -> None:
    """Say before the runs when the test's 2n runs wear the simulated wheels beyond what
    holds steady (robot.wear, as ``workbench trial`` warns)."""
    from robot.wear import STEADY_WEAR, forecast
    from trials.umbmark.runs import square_metres

    f = forecast(prof.errors, 2 * n, [square_metres(prof, side_cm)])
    if not f.steady:
        typer.echo(f"workbench: warning: --n {n}: the test's {2 * n} runs wear the wheels of "
                   f"profile {prof.name!r} by {100 * f.change:.2f}% of their mm per pulse "
                   f"from the first run to the last, more than the {100 * STEADY_WEAR:g}% "
                   "within which the robot holds steady: the calibration measures their "
                   "average", err=True)


def _step(what: str) -> None:
    if sys.stderr.isatty():
        typer.echo(f"workbench: umbmark: {what} ...", err=True)


def _header(cal: Calibration, command: str, profile_arg: str) -> list[str]:
    d = cal.derivation
    lines = [f"Odometry calibrated by UMBmark (docs/calibration.md): {command}",
             f"Found E_d {d.e_d:.6f}, E_b {d.e_b:.6f}; E_max,syst "
             f"{mm_to_cm(cal.before.e_max_syst):.2f} cm before"
             + ("" if cal.after is None else f", {mm_to_cm(cal.after.e_max_syst):.2f} cm after")
             + f" ({cal.n} runs each way on a {cal.side_cm:g} cm square).",
             "[geometry] holds what the robot believes, corrected; [plant] its true body and "
             f"[errors], [measurement] its error model, as in profile {profile_arg!r}."]
    fit = cal.profile.fit
    if fit is not None:
        lines.append(f"Those were fitted to {fit.target} (data seeds "
                     f"{', '.join(map(str, fit.data_seeds))}, {fit.runs_per_maneuver} runs per "
                     f"maneuver: {fit.method}); this profile's odometry was not.")
    return lines


def _print(cal: Calibration, out: Path, files: list[Path]) -> None:
    from trials.umbmark.report import firmware_lines, found_lines
    from trials.umbmark.runs import WORDS
    from trials.umbmark.square import DIRECTIONS

    where = "simulated, seed " + str(cal.seed) if cal.seed is not None else "behind a port"
    typer.echo(f"UMBmark: {cal.side_cm:g} cm square, {cal.n} runs each way, profile "
               f"{cal.profile.name}, robot {where}. Return position errors (cm):")
    tests = [("before", cal.before)] + ([("after", cal.after)] if cal.after else [])
    typer.echo(f"{'':<30}" + "".join(f"{name:>12}" for name, _ in tests))
    for d in DIRECTIONS:
        typer.echo(f"{'r_cg ' + WORDS[d]:<30}"
                   + "".join(f"{mm_to_cm(t.r_cg(d)):>12.2f}" for _, t in tests))
        typer.echo(f"{'spread ' + WORDS[d]:<30}"
                   + "".join(f"{mm_to_cm(t.spread(d)):>12.2f}" for _, t in tests))
    typer.echo(f"{'E_max,syst':<30}"
               + "".join(f"{mm_to_cm(t.e_max_syst):>12.2f}" for _, t in tests))
    if cal.systematic is not None:
        typer.echo(f"{'E_max,syst, systematic alone':<30}"
                   + "".join(f"{mm_to_cm(t.e_max_syst):>12.2f}" for t in cal.systematic))
    for line in found_lines(cal):
        typer.echo(f"found: {line}")
    if cal.table2:
        from trials.umbmark.table2 import change_summary

        typer.echo(f"Table 2 after calibration: {change_summary(cal.table2)} (the report "
                   "lists each)")
    typer.echo(f"calibrated profile: {out}")
    if cal.after is None:
        typer.echo("odometry constants for the robot's firmware:")
        for line in firmware_lines(cal):
            typer.echo(f"  {line}")
    pngs = [str(f) for f in files if f.suffix == ".png"]
    typer.echo(f"report: {files[0]} and {files[1]}; numbers: {files[2]}; figure (an SVG "
               f"beside it): {', '.join(pngs)}")
