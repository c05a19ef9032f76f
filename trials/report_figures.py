"""Which figures a trial report has, their files, and the drawing tasks (each a top-level
function and picklable arguments, so that a process pool can draw them in parallel). The
figures themselves are trials.figures (matplotlib, imported only by the drawing)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robot.units import mm_to_cm
from trials.maneuvers import load_maneuver
from trials.paper import PAPER_TABLE2, cells

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from trials.simrun import RunResult
    from trials.trial import TrialSet

Task = tuple[Any, tuple[Any, ...]]
"""(function, arguments); the function returns the files it wrote."""


def figure_file(stem: str, maneuver: str | None, kind: str) -> str:
    """The PNG file name of a figure of report ``stem``: ``kind`` of one maneuver
    (deviation, errors), or of the whole set (``maneuver`` None: endpoints, table2). A report
    of one maneuver does not repeat its name."""
    if maneuver is None or stem == f"trial-{maneuver}":
        return f"{stem}-{kind}.png"
    return f"{stem}-{maneuver}-{kind}.png"


def figure_captions(ts: TrialSet, stem: str) -> list[tuple[str, str]]:
    """(PNG file, what it shows) of every figure of the report, in the report's order."""
    out = [(figure_file(stem, None, "endpoints"),
            "end points in the target's frame with 1σ and 2σ ellipses, one panel per "
            "maneuver at its own scale")]
    if any(name in PAPER_TABLE2 for name in ts.maneuvers):
        out.append((figure_file(stem, None, "table2"),
                    "ours / paper for each Table 2 cell, log axis, x2 and x1.25 bands"))
    for name in ts.maneuvers:
        if _traced(ts.runs_of(name)) and ts.profile is not None:
            out.append((figure_file(stem, name, "deviation"),
                        f"{name}: deviation from the nominal path against the distance "
                        "along it, and the end region"))
        out.append((figure_file(stem, name, "errors"), f"{name}: error distributions"))
    return out


def _finished(runs: list[RunResult]) -> list[RunResult]:
    return [r for r in runs if r.failure is None]


def _traced(runs: list[RunResult]) -> list[RunResult]:
    """The finished runs whose paths were kept (a failed run's path ends where it gave up)."""
    return [r for r in runs if r.trace is not None and r.failure is None]


def figure_tasks(ts: TrialSet, out: Path, stem: str) -> list[Task]:
    """The drawing tasks of :func:`figure_captions`' figures, in the same order."""
    tasks: list[Task] = []
    ends = []
    for name in ts.maneuvers:
        done = _finished(ts.runs_of(name))
        ends.append((name, load_maneuver(name).title,
                     np.array([[r.x_e_cm, r.y_e_cm, r.theta_e_deg, r.run] for r in done],
                              dtype=np.float64).reshape(-1, 4)))
    tasks.append((draw_endpoints, (out / figure_file(stem, None, "endpoints"), ends, ts.n)))
    table = cells(ts.summary)
    if table:
        tasks.append((draw_table2, (out / figure_file(stem, None, "table2"), table)))
    for name, title, e in ends:
        runs = ts.runs_of(name)
        traced = _traced(runs)
        if traced and ts.profile is not None:
            paths = [mm_to_cm(np.column_stack((r.trace["true_x_mm"], r.trace["true_y_mm"])))
                     for r in traced if r.trace is not None]
            tasks.append((draw_deviation, (out / figure_file(stem, name, "deviation"),
                                           ts.profile, name, np.array([r.run for r in traced]),
                                           paths, len(runs))))
        paper = PAPER_TABLE2.get(name)
        tasks.append((draw_errors, (out / figure_file(stem, name, "errors"), name, title, e,
                                    paper)))
    return tasks


def draw_endpoints(png: Path, ends: list[tuple[str, str, np.ndarray]], n: int) -> list[Path]:
    """The end-point small multiples; ``ends``: (maneuver, title, (R, 4) array of x_e_cm,
    y_e_cm, theta_e_deg, run) per maneuver."""
    from trials.figures.endpoints import EndPoints, endpoints_figure
    from trials.figures.style import save

    panels = [EndPoints(name, title, e[:, 0], e[:, 1], e[:, 2], e[:, 3].astype(int))
              for name, title, e in ends]
    return save(endpoints_figure(panels, n), png)


def draw_table2(png: Path, table: list[dict[str, Any]]) -> list[Path]:
    """The Table 2 ratio chart of trials.paper.cells."""
    from trials.figures.style import save
    from trials.figures.table2 import table2_figure

    return save(table2_figure(table), png)


def draw_deviation(png: Path, profile: RobotProfile, name: str, runs: np.ndarray,
                   paths: list[np.ndarray], n_total: int) -> list[Path]:
    """One maneuver's deviation figure; ``paths``: each traced run's true path (cm)."""
    from trials.figures.deviation import PathData, deviation_figure
    from trials.figures.style import save
    from trials.paths import reference_path_cm

    m = load_maneuver(name)
    data = PathData(m.title, reference_path_cm(profile, m), [np.array(line) for line in
                                                             m.path_cm],
                    (mm_to_cm(m.target_pose[0]), mm_to_cm(m.target_pose[1]), m.target_pose[2]),
                    runs, paths, n_total)
    return save(deviation_figure(data), png)


def draw_errors(png: Path, name: str, title: str, e: np.ndarray,
                paper: dict[str, tuple[float, float]] | None) -> list[Path]:
    """One maneuver's error distributions; ``e`` as in :func:`draw_endpoints`."""
    from trials.figures.distributions import ErrorColumn, distributions_figure
    from trials.figures.style import save

    labels = (("x_e_cm", "x_e", "cm"), ("y_e_cm", "y_e", "cm"), ("theta_e_deg", "θ_e", "deg"))
    columns = [ErrorColumn(label, unit, e[:, i], *(paper[key] if paper else (None, None)))
               for i, (key, label, unit) in enumerate(labels)]
    return save(distributions_figure(title, columns, e[:, 3].astype(int), name), png)
