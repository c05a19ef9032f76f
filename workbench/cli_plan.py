"""`workbench plan LAYOUT --from A --to B`: plan a path and write it as a robot program.

Thin: parse the options, call :func:`workbench.planning.planner.plan`, write or print the
program; ``--run`` / ``--save`` drive it at once on a simulated robot (and record it).
Imports shapely and scipy only when it plans (``workbench --help`` never does).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from robot.units import mm_to_cm
from workbench.cli import app, fail

if TYPE_CHECKING:
    from workbench.planning.evaluate import RunOutcome
    from workbench.planning.planner import Plan


def _summary(plan: Plan) -> list[str]:
    d, t = plan.drive.end_error(plan.request.goal.pose_mm)
    from workbench.planning.planner import legs_text

    lines = [f"{legs_text(len(plan.legs))}, {mm_to_cm(plan.length_mm):.1f} cm (shortest "
             f"{mm_to_cm(plan.shortest_mm):.1f} cm); in the planner's simulation the body keeps "
             f"{mm_to_cm(plan.drive.min_clearance_mm):.1f} cm or more and ends "
             f"{mm_to_cm(d):.1f} cm, "
             f"{t:.1f} deg off the goal"]
    lines += [f"changed: {c}" for c in plan.changes]
    return lines


def _outcome_line(outcome: RunOutcome, profile: str, seed: int) -> str:
    state = "ended" if outcome.finished else "stopped before the end (still busy)"
    return (f"driven ({profile} profile, seed {seed}): the body kept "
            f"{mm_to_cm(outcome.clearance_mm):.1f} cm or more from every obstacle and {state} "
            f"{mm_to_cm(outcome.end_error_mm):.1f} cm and {outcome.end_error_deg:.1f} deg off the "
            "goal")


@app.command()
def plan(
    layout: Annotated[Path, typer.Argument(help="The layout file (.json).", show_default=False)],
    from_: Annotated[str, typer.Option(
        "--from", help='Start: a pose of the layout, or "X Y THETA" (cm, cm, deg).',
        show_default=False)],
    to: Annotated[str, typer.Option(
        "--to", help='Goal: a pose of the layout, or "X Y THETA" (cm, cm, deg).',
        show_default=False)],
    robot_profile: Annotated[str, typer.Option(
        "--robot-profile", help="Robot profile (body size, speeds, controller).")] = "ideal",
    clearance: Annotated[float, typer.Option(
        help="Distance (cm) the body's circle keeps from every obstacle.")] = 10.0,
    speed: Annotated[float | None, typer.Option(
        help="Cruise speed (mm/s, 200..1000); default the profile's.", show_default=False)
    ] = None,
    output: Annotated[Path | None, typer.Option(
        "-o", "--output", help="Write the program here (else print it).", show_default=False)
    ] = None,
    run: Annotated[bool, typer.Option(
        "--run", help="Drive the program at once on a simulated robot at the start.")] = False,
    save: Annotated[Path | None, typer.Option(
        "--save", help="Drive it and record the run, the plan and the grown obstacles "
                       "(.rrd).", show_default=False)] = None,
    seed: Annotated[int, typer.Option(help="Seed of the driven robot's randomness.")] = 0,
    json_out: Annotated[bool, typer.Option(
        "--json", help="Print one JSON object (plan and drive) instead of text.")] = False,
) -> None:
    """Plan a collision-free path from --from to --to and write it as a robot program."""
    from robot.errors import LocomotionError
    from workbench.errors import UsageError, user_message

    try:
        _check_options(clearance, speed, seed)
    except UsageError as exc:
        raise fail(str(exc), 2) from None
    try:
        result = _plan(layout, from_, to, robot_profile, clearance, speed, output)
        if output is not None:
            from robot.files import write_atomic
            from workbench.planning.errors import PlanError

            write_atomic(output, result.text, PlanError)
        outcome = None
        if run or save is not None:
            outcome = _drive(result, robot_profile, seed, save)
    except LocomotionError as exc:
        raise fail(user_message(exc)) from None
    if json_out:
        typer.echo(json.dumps(_json(result, outcome, output)))
        return
    if output is None and not (run or save is not None):
        typer.echo(result.text, nl=False)
        return
    if output is not None:
        typer.echo(f"wrote {output}")
    for line in _summary(result):
        typer.echo(line)
    if outcome is not None:
        typer.echo(_outcome_line(outcome, robot_profile, seed))
    if save is not None:
        typer.echo(f"recorded {save}")


def _check_options(clearance_cm: float, speed_mm_s: float | None, seed: int) -> None:
    """Option values that make no sense: exit 2 (docs/cli.md)."""
    from robot.commands import SPEED_MAX_MM_S, SPEED_MIN_MM_S
    from workbench import option_checks as check
    from workbench.errors import UsageError

    check.seed(seed)
    check.clearance(clearance_cm)
    if speed_mm_s is not None and not SPEED_MIN_MM_S <= speed_mm_s <= SPEED_MAX_MM_S:
        raise UsageError(f"--speed {speed_mm_s:g}: must lie in {SPEED_MIN_MM_S:g}.."
                         f"{SPEED_MAX_MM_S:g} mm/s (the robot's VELOCITY range)")


def _plan(layout_path: Path, start: str, goal: str, profile_name: str, clearance_cm: float,
          speed: float | None, output: Path | None) -> Plan:
    from robot.profile import load_profile
    from workbench.layout import load
    from workbench.planning.planner import plan_words

    return plan_words(load(layout_path), str(layout_path), start, goal,
                      load_profile(profile_name), profile_name, clearance_cm=clearance_cm,
                      speed_mm_s=speed, output=None if output is None else str(output))


def _drive(result: Plan, profile_name: str, seed: int, save: Path | None) -> RunOutcome:
    from workbench.planning.evaluate import drive_session

    recorder = None
    if save is not None:
        from workbench.recording.plan import log_plan
        from workbench.recording.recorder import SessionRecorder

        recorder = SessionRecorder.open(save=save, name=save.name)
        log_plan(recorder.rec, result)
    r = result.request
    try:
        outcome, _ = drive_session(result.text, r.layout, r.profile, r.start, r.goal, seed,
                                   max_s=3.0 * result.drive.time_s + 60.0, recorder=recorder)
    finally:
        if recorder is not None:
            recorder.close()
    return outcome


def _json(result: Plan, outcome: RunOutcome | None, output: Path | None) -> dict[str, Any]:
    d, t = result.drive.end_error(result.request.goal.pose_mm)

    def cm(mm: float) -> float | None:
        return round(mm_to_cm(mm), 2) if math.isfinite(mm) else None

    out: dict[str, Any] = {
        "legs": len(result.legs),
        "length_cm": cm(result.length_mm),
        "shortest_cm": cm(result.shortest_mm),
        "waypoints_cm": [[cm(x), cm(y)] for x, y in result.waypoints_mm],
        "check": {"clearance_cm": cm(result.drive.min_clearance_mm),
                  "end_error_cm": cm(d), "end_error_deg": round(t, 2),
                  "time_s": round(result.drive.time_s, 2)},
        "changes": result.changes,
    }
    if output is not None:
        out["program"] = str(output)
    else:
        out["program_text"] = result.text
    if outcome is not None:
        out["drive"] = {"clearance_cm": cm(outcome.clearance_mm),
                        "end_error_cm": cm(outcome.end_error_mm),
                        "end_error_deg": round(outcome.end_error_deg, 2),
                        "finished": outcome.finished}
    return out
