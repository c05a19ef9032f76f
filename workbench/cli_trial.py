"""`workbench trial MANEUVER|all`: repeated runs of the paper's basic maneuvers, the Table-2
statistics beside the paper's, the ablation, and the reports (CSV, JSON, Markdown, HTML, PNG;
a Rerun recording with --save).

Thin: the runs, statistics and reports are ``trials``; this module does the I/O: options,
the progress bar, the serial robot's session and the person's typed measurements, the Rerun
recording, and the printed table.
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from workbench.cli import app, fail
from workbench.dialect_option import DialectName, DialectOption

if TYPE_CHECKING:
    from trials.batch import Progress
    from trials.provenance import Invocation
    from trials.trial import TrialSet


@contextlib.contextmanager
def progress_bars(enabled: bool) -> Iterator[Callable[[str], Progress] | None]:
    """rich progress bars on stderr (``trial ━━━━━━ 120/840 runs 0:00:02``): yields a maker
    of one bar per label, each a ``progress(done, total)`` callback; None when disabled."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
    from rich.progress import Progress as Bars

    with Bars(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
              TextColumn("runs"), TimeElapsedColumn(), console=Console(stderr=True)) as bars:

        def make(label: str) -> Progress:
            task = bars.add_task(label, total=None)

            def update(done: int, total: int) -> None:
                bars.update(task, completed=done, total=total)

            return update

        yield make


def _print_table(ts: TrialSet) -> None:
    from trials.paper import cells

    by = {(c["maneuver"], c["error"], c["stat"]): c for c in cells(ts.summary)}
    simulated = ts.profile is not None
    typer.echo(f"{ts.n} runs per maneuver, seed {ts.seed if simulated else 'none'}, profile "
               f"{ts.profile_name if simulated else 'unknown'}, robot {ts.robot}. Errors at "
               "the target (its path frame); ours / paper (Table 2); * = outside a factor of 2")
    typer.echo(f"{'maneuver':<12} {'n':>4} {'mean|x_e| cm':>15} {'sd x_e':>15} "
               f"{'mean|y_e| cm':>15} {'sd y_e':>15} {'mean|th_e| deg':>15} {'sd th_e':>15}")
    for name in ts.maneuvers:
        parts = []
        for err in ("x_e_cm", "y_e_cm", "theta_e_deg"):
            s = ts.summary[name][err]
            for stat, ours in (("mean", s["mae"]), ("std", s["std"])):
                c = by.get((name, err, stat))
                text = "n/a" if math.isnan(ours) else f"{ours:.3f}"
                if c is not None:
                    text += f"/{c['paper']:g}" + ("" if c["ok"] or math.isnan(ours) else "*")
                parts.append(f"{text:>15}")
        typer.echo(f"{name:<12} {ts.summary[name]['n']:>4} " + " ".join(parts))


def _warn(message: str) -> None:
    typer.echo(f"workbench: warning: {message}", err=True)


def _warn_wear(profile_arg: str, n: int, maneuver: str) -> None:
    """Say before the runs start when ``n`` runs wear the robot beyond what holds steady."""
    from robot.profile import load_profile
    from robot.wear import STEADY_WEAR
    from trials.maneuvers import MANEUVER_NAMES
    from trials.wearplan import trial_forecast

    prof = load_profile(profile_arg)
    names = MANEUVER_NAMES if maneuver == "all" else (maneuver,)
    if maneuver != "all" and maneuver not in MANEUVER_NAMES:
        return  # the trial itself says what is wrong with the name
    f = trial_forecast(prof, names, n)
    if not f.steady:
        _warn(f"--n {n}: the wheels of profile {prof.name!r} lose {100 * f.change:.2f}% of "
              f"their mm per pulse from the first run to the last (wear_per_m "
              f"{prof.errors.wear_per_m:g}{', down to the worn ring' if f.capped else ''}), "
              f"more than the {100 * STEADY_WEAR:g}% within which the robot holds steady (up "
              f"to {f.steady_runs} runs per maneuver): the later runs measure a different "
              "robot than the first")


def _report_failures(ts: TrialSet) -> list[str]:
    """Warn of every failed run; return the maneuvers none of whose runs finished."""
    for r in ts.failures:
        _warn(f"{r.maneuver} run {r.run} failed and is left out: {r.failure}")
    return [name for name in ts.maneuvers if ts.summary[name]["n"] == 0]


@app.command()
def trial(
    maneuver: Annotated[str, typer.Argument(
        help="straight, left-turn, u-turn, lane-change, or all (Table 2's four).")],
    n: Annotated[int, typer.Option("--n", min=1, help="Runs per maneuver.")] = 30,
    seed: Annotated[int, typer.Option(min=0, help="Seed; each run's random stream comes "
                                      "from (seed, maneuver, run index).")] = 0,
    profile: Annotated[str, typer.Option(help="Robot profile name or TOML path.")] = "paper",
    robot: Annotated[str, typer.Option(
        "--robot", help="N=SPEC: 'sim' (default) or 'serial:URL' (typed or emulator-read "
        "end poses).")] = "1=sim",
    out: Annotated[Path, typer.Option(help="Directory for the reports.")] = Path("reports"),
    save: Annotated[Path | None, typer.Option(help="Write a Rerun recording of all runs "
                                              "(.rrd).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object: the "
                                           "statistics by maneuver.")] = False,
    ablation: Annotated[bool, typer.Option(
        "--ablation/--no-ablation", help="Also run each error source alone (simulated "
        "robots).")] = True,
    layout: Annotated[Path | None, typer.Option(
        help="Workspace layout (JSON): the simulated sonar sees it, the recording draws it.")
    ] = None,
    start: Annotated[str | None, typer.Option(
        help="The layout pose each maneuver starts from (default: the pose 'start', if any, "
        "else the layout's origin).")] = None,
    engine: Annotated[str, typer.Option(
        help="Simulation engine: auto (the lockstep kernel where it covers the runs, "
        "docs/robot.md), scalar (one SimRobot per run) or batch (the kernel, or an error). "
        "The runs are the same on every engine.")] = "auto",
    dialect: DialectOption = DialectName.paper,
    figures: Annotated[bool, typer.Option(
        "--figures/--no-figures", help="Draw the figures (PNG and SVG); --no-figures writes "
        "the tables, CSV and JSON only, in a fraction of the time.")] = True,
) -> None:
    """Run MANEUVER n times, compare the end-point errors with the paper's Table 2, and write
    the reports into --out."""
    from robot.errors import RobotError
    from trials.errors import TrialError
    from trials.lockstep_runs import ENGINES
    from trials.provenance import Invocation
    from trials.report import verdict_line
    from workbench.runner import parse_robot_spec

    _, spec = parse_robot_spec(robot)
    if engine not in ENGINES:
        raise fail(f"--engine {engine}: must be one of {', '.join(ENGINES)}", 2)
    if engine == "batch" and spec != "sim":
        raise fail(f"--engine batch: the kernel simulates robots; --robot {robot} is not "
                   "simulated", 2)
    if save is not None and save.suffix != ".rrd":
        raise fail(f"--save {save}: the recording must be a .rrd file", 2)
    progress = not json_out and sys.stdout.isatty()
    invocation = Invocation(maneuver, n, seed, profile, robot, layout, start, ablation,
                            dialect.value)
    try:
        if spec == "sim":
            _warn_wear(profile, n, maneuver)
        ts, files = _trial(invocation, spec, out, save, progress, engine, figures)
    except (TrialError, RobotError) as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{exc.filename or out}: {exc.strerror or exc}") from None
    unmeasured = _report_failures(ts)
    if json_out:
        from trials.report import summary_json

        typer.echo(json.dumps(summary_json(ts)))
    else:
        _print_table(ts)
        typer.echo(f"report: {files[0]} and {files[1]}")
        typer.echo(f"runs: {files[2]}; statistics: {files[3]}")
        pngs = [str(p) for p in files[4:] if p.suffix == ".png"]
        typer.echo(f"figures (an SVG beside each PNG): {', '.join(pngs)}" if figures
                   else "figures: not drawn (--no-figures)")
        if save is not None:
            typer.echo(f"recording: {save} (open with: workbench view {save})")
        line = verdict_line(ts)
        if line:
            typer.echo(line)
    if unmeasured:
        raise fail(f"no run of {', '.join(unmeasured)} finished: nothing was measured there "
                   f"(the reports in {out} list why)")


def _trial(inv: Invocation, spec: str, out: Path, save: Path | None, progress: bool,
           engine: str = "auto", figures: bool = True) -> tuple[TrialSet, list[Path]]:
    from robot.profile import load_profile
    from trials.batch import make_pool
    from trials.maneuvers import resolve_names
    from trials.provenance import command_line
    from trials.report import write_reports
    from trials.trial import PLOTTED_RUNS, TrialSet, run_trial_set, summarize_runs

    maneuver, n, seed, profile, layout, start = (inv.maneuver, inv.n, inv.seed, inv.profile,
                                                 inv.layout, inv.start)
    names = resolve_names(maneuver)
    prof = load_profile(profile)
    room = None
    if layout is not None:
        from workbench.trial_layout import maneuver_rooms

        room = maneuver_rooms(layout, start, names)
    elif start is not None:
        raise fail(f"--start {start!r} names a layout pose: give --layout FILE too", 2)
    with make_pool() as pool, progress_bars(progress) as bars:
        pool.submit(int).result()  # start the workers before the import thread below
        _preload(["pandas"] + (["rerun", "rerun.blueprint"] if save else []))
        if spec == "sim":
            ts = run_trial_set(prof, names, n, seed, profile_name=profile,
                               ablation=inv.ablation, record_first=PLOTTED_RUNS,
                               pool=pool, progress=bars("trial") if bars else None,
                               obstacles=room[2] if room else None, engine=engine)
        else:
            from workbench.trial_serial import run_serial

            runs, known = run_serial(inv.robot, names, n, profile, seed, bars, inv.dialect)
            frame, summary = summarize_runs(runs, names)
            ts = TrialSet(profile, seed, n, names, runs, frame, summary, robot=spec,
                          record=known)
        ts.command = command_line(inv)

        def record() -> None:
            if save is not None:
                save.parent.mkdir(parents=True, exist_ok=True)
                from workbench.recording.trials import save_recording

                save_recording(ts, save, maneuver, room=room[:2] if room else None)

        files = write_reports(ts, out, maneuver, pool=pool, while_plotting=record,
                              figures=figures)
    return ts, files


def _preload(modules: list[str]) -> None:
    """Import heavy modules in a background thread while the workers simulate (the main
    thread only waits then); an import in the main thread waits for it on the module lock."""
    import importlib
    import threading

    def load() -> None:
        for name in modules:
            importlib.import_module(name)

    threading.Thread(target=load, name="preload", daemon=True).start()
