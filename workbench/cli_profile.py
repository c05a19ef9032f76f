"""`workbench profile fit` and `workbench profile judge`: fit a simulated robot's error
sources to the paper's Table 2 on some trial seeds, and judge a profile on seeds the fit
never saw (``trials.calibrate``; docs/trials.md, "Calibration")."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from workbench.cli import app, fail

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from trials.judge import Judgement

profile_app = typer.Typer(
    help="Fit a simulated robot's error sources to Table 2, and judge a profile on held-out "
         "seeds.", no_args_is_help=True, add_completion=False,
    pretty_exceptions_enable=False)
app.add_typer(profile_app, name="profile")


def parse_seeds(text: str, option: str) -> tuple[int, ...]:
    """``0-11`` or ``100,101,105`` (or both, comma-separated) as a tuple of seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            first, last = int(lo), int(hi or lo)
        except ValueError:
            raise fail(f"{option} {text}: seeds are whole numbers or ranges A-B, e.g. 0-11",
                       2) from None
        if first < 0 or last < first:
            raise fail(f"{option} {text}: a range A-B needs 0 <= A <= B", 2)
        seeds += range(first, last + 1)
    if len(set(seeds)) != len(seeds):
        raise fail(f"{option} {text}: a seed is named twice", 2)
    return tuple(seeds)


@contextlib.contextmanager
def _bar(enabled: bool, label: str) -> Iterator[Callable[[str], None]]:
    """A rich progress bar on stderr with a step counter; yields ``step(text)``."""
    if not enabled:
        yield lambda text: typer.echo(text, err=True)
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    with Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.description}"), TimeElapsedColumn(),
                  console=Console(stderr=True)) as bars:
        task = bars.add_task("", total=None)
        done = 0

        def step(text: str) -> None:
            nonlocal done
            done += 1
            bars.update(task, completed=done, description=text)

        yield step


def _judge(profile: RobotProfile, n: int, seeds: tuple[int, ...], engine: str,
           step: Callable[[str], None]) -> Judgement:
    from trials.batch import make_pool
    from trials.judge import judge

    with make_pool() as pool:
        return judge(profile, n, seeds, pool, engine, step)


def _column_label(column: str) -> str:
    """``"theta_e_deg.std"`` as ``"theta_e sigma"``: a column of Table 2 as a user reads it."""
    err, _, stat = column.partition(".")
    return f"{err.rsplit('_', 1)[0]} {'sigma' if stat == 'std' else 'mean'}"


def _table(title: str, scores: dict[int, dict[str, int]],
           judged: Judgement | None = None) -> list[str]:
    """The lines of a table of ``scores`` by seed, with a line for ``judged``'s pooled runs
    when it judged more than one seed."""
    import statistics

    lines = [f"# {title}", "# seed  within x2  within x1.25  columns in the paper's order"]
    lines += [f"# {s:>4}  {v['x2']:>9}  {v['x1.25']:>12}  {v['order']:>4} of 6"
              for s, v in scores.items()]
    if scores:
        med = {k: statistics.median(v[k] for v in scores.values()) for k in ("x2", "x1.25")}
        lines.append(f"# median {med['x2']:g} within x2, {med['x1.25']:g} within x1.25; "
                     f"fewest within x2 {min(v['x2'] for v in scores.values())}; all six "
                     f"columns in order on {sum(v['order'] == 6 for v in scores.values())} "
                     f"of {len(scores)} seeds")
    if judged is not None and len(judged.per_seed) > 1:
        pooled = judged.pooled
        out = [_column_label(c) for c, ok in judged.pooled_columns.items() if not ok]
        lines.append(f"# pooled ({judged.runs_per_maneuver} runs a maneuver): "
                     f"{pooled['x2']} within x2, {pooled['x1.25']} within x1.25, "
                     f"{pooled['order']} of 6 columns in the paper's order"
                     + (f" (out: {', '.join(out)})" if out else ""))
    return lines


Engine = Annotated[str, typer.Option("--engine", help="auto, scalar or batch (the kernel).")]
Runs = Annotated[int, typer.Option("--n", min=2, help="Runs per maneuver on each seed.")]


@profile_app.command("fit")
def fit_command(
    profile: Annotated[str, typer.Option(help="Profile to start from and write (name or "
                                              "TOML path).")] = "paper",
    n: Runs = 30,
    data_seeds: Annotated[str, typer.Option(
        "--data-seeds", help="Trial seeds whose runs the fit compares with Table 2.")
    ] = "100-103",
    held_out: Annotated[str, typer.Option(
        "--held-out", help="Seeds to judge the fitted profile on afterwards (never run by "
                           "the fit); '' for none.")] = "0-11",
    starts: Annotated[int, typer.Option(min=1, help="Random starts of the model search.")
                      ] = 60,
    rounds: Annotated[int, typer.Option(min=1, help="Simulate-and-correct rounds.")] = 3,
    fit_seed: Annotated[int, typer.Option(help="Seed of the random starts.")] = 1,
    engine: Engine = "auto",
    write: Annotated[Path | None, typer.Option(
        help="Write the fitted profile here (its [fit] table says what it was fitted to).")
    ] = None,
) -> None:
    """Fit the error sources of a profile to Table 2 on the data seeds, within their
    plausible ranges (trials/plausible.py), then judge it on the held-out seeds."""
    from robot.profile import ProfileError, load_profile
    from trials.calibrate import calibrate, fit_table, format_values, score, with_fitted_values
    from trials.lockstep_runs import ENGINES

    if engine not in ENGINES:
        raise fail(f"--engine {engine}: must be one of {', '.join(ENGINES)}", 2)
    seeds = parse_seeds(data_seeds, "--data-seeds")
    judged = parse_seeds(held_out, "--held-out") if held_out else ()
    if set(seeds) & set(judged):
        raise fail(f"--held-out {held_out}: seed {min(set(seeds) & set(judged))} is also a "
                   "data seed; held-out seeds must be ones the fit never saw", 2)
    try:
        start = load_profile(profile)
    except ProfileError as exc:
        raise fail(str(exc)) from None
    t0 = time.perf_counter()
    tty = sys.stderr.isatty()
    with _bar(tty, "fit") as step:
        fitted, value, summaries = calibrate(
            start, n=n, seeds=seeds, starts=starts, rounds=rounds, fit_seed=fit_seed,
            engine=engine, log=(lambda _s: None) if tty else step,
            step=(lambda: step("round")) if tty else None)
    fit_s = time.perf_counter() - t0
    argv = ["workbench profile fit", f"--n {n}", f"--data-seeds {data_seeds}",
            f"--starts {starts}", f"--rounds {rounds}", f"--fit-seed {fit_seed}"]
    table = fit_table(seeds, n, " ".join(argv), judged)
    typer.echo(format_values(fitted))
    typer.echo(table)
    lines = [f"# objective {value:.4f} over the data seeds; fit {fit_s:.1f} s"]
    lines += _table("in-sample (data seeds)", {int(s): score(v) for s, v in summaries.items()})
    if write is not None:
        source = Path(profile) if profile.endswith(".toml") else None
        from robot.profile import PROFILE_DIR

        text = (source or PROFILE_DIR / f"{profile}.toml").read_text(encoding="utf-8")
        from robot.files import write_atomic

        write_atomic(write, with_fitted_values(text, fitted, table))
        lines.append(f"# wrote {write}")
    if judged:
        with _bar(tty, "held out") as step:
            held = _judge(fitted, n, judged, engine, step)
            lines += _table("held out", held.per_seed, held)
    typer.echo("\n".join(lines))


@profile_app.command("judge")
def judge_command(
    profile: Annotated[str, typer.Argument(help="Profile (name or TOML path).")] = "paper",
    n: Runs = 30,
    seeds: Annotated[str, typer.Option("--seeds", help="Trial seeds to judge it on.")
                     ] = "0-11",
    engine: Engine = "auto",
) -> None:
    """Cells of Table 2 within x2 and x1.25 and the paper's order, seed by seed, saying
    which seeds the profile was fitted on (in-sample) and which it never saw."""
    from robot.profile import ProfileError, load_profile

    chosen = parse_seeds(seeds, "--seeds")
    try:
        prof = load_profile(profile)
    except ProfileError as exc:
        raise fail(str(exc)) from None
    fitted_on = set(prof.fit.data_seeds) if prof.fit is not None else set()
    groups = [("in-sample (the profile was fitted on these seeds)",
               tuple(s for s in chosen if s in fitted_on)),
              ("held out" if prof.fit is not None else "not fitted to data",
               tuple(s for s in chosen if s not in fitted_on))]
    lines = []
    with _bar(sys.stderr.isatty(), "judge") as step:
        for title, group in groups:
            if group:
                found = _judge(prof, n, group, engine, step)
                lines += _table(title, found.per_seed, found)
    typer.echo("\n".join(lines))
