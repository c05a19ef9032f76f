"""The accuracy reports of a trial set: a CSV of every run, a JSON summary, Markdown and HTML
reports with the Table-2-style table beside the paper's values, the ablation, and the
figures (trials.report_figures: PNG with SVG beside, drawn with matplotlib, in a process
pool when one is given)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from robot.files import write_atomic
from robot.units import mm_to_cm, rad_to_deg
from trials.ablation import SOURCES, findings
from trials.document import Document, to_html, to_markdown
from trials.errors import TrialError
from trials.maneuvers import load_maneuver
from trials.paper import (
    FACTOR,
    PAPER_ORDER,
    PAPER_TABLE2,
    cells,
    order_agrees,
    order_by,
    verdict,
)
from trials.report_figures import figure_captions, figure_tasks
from trials.stats import ERRORS, rounded
from trials.trial import TrialSet

NOT_DRAWN = ("Not drawn: the trial ran with `--no-figures` (the tables above, the CSV and "
             "the JSON are complete without them).")
"""The Figures paragraph of a report whose figures were not drawn."""

LABEL = {"x_e_cm": "x_e (cm)", "y_e_cm": "y_e (cm)", "theta_e_deg": "θ_e (deg)"}


def stem_for(spec: str) -> str:
    """File name stem of the report of ``workbench trial SPEC``."""
    return f"trial-{spec}"


def _f(v: float, digits: int = 3) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def draw_figures(ts: TrialSet, out: Path, stem: str, pool: Executor | None = None
                 ) -> list[Path]:
    """Draw every figure (in ``pool`` when given); returns the files (PNG, SVG, ...)."""
    tasks = figure_tasks(ts, out, stem)
    if pool is None:
        return [f for fn, args in tasks for f in fn(*args)]
    futures = [pool.submit(fn, *args) for fn, args in tasks]
    return [f for fut in futures for f in fut.result()]


# ---------------------------------------------------------------------- the document

def build_document(ts: TrialSet, spec: str, stem: str, figures: bool = True) -> Document:
    """The report's content (rendered to both Markdown and HTML); ``figures`` False: the
    report says that its figures were not drawn (``workbench trial --no-figures``)."""
    names = ts.maneuvers
    title = ("Accuracy trials of the four basic maneuvers" if len(names) > 1
             else f"Accuracy trial: {load_maneuver(names[0]).title}")
    doc = Document(title)
    _measured(doc, ts)
    _maneuvers(doc, ts)
    _table2(doc, ts)
    _failures(doc, ts)
    _measures(doc, ts)
    doc.h(2, "Figures")
    if figures:
        doc.p("Each figure is a PNG with an SVG of the same name beside it.")
        for src, alt in figure_captions(ts, stem):
            doc.img(src, alt)
    else:
        doc.p(NOT_DRAWN)
    if ts.ablation:
        _ablation(doc, ts)
    doc.h(2, "Files")
    doc.ul([f"`{stem}.csv`: every run (errors of the measured end pose; measured, true and "
            "estimated end poses; seed, run index; why a run failed)",
            f"`{stem}.json`: the statistics (the `--json` output)",
            f"`{stem}.md`, `{stem}.html`: this report"])
    return doc


def run_counts(ts: TrialSet) -> str:
    """``"30 runs per maneuver"``, with the failed ones counted when there are any."""
    failed = ts.failures
    text = f"{ts.n} run{'s' if ts.n != 1 else ''} per maneuver"
    if failed:
        hits = sum(r.collided for r in failed)
        text += (f"; {len(failed)} of {ts.n * len(ts.maneuvers)} failed (listed below"
                 + (f"; {hits} of them hit an obstacle" if hits else "")
                 + "), the statistics are of the finished runs")
    return text


def _measured(doc: Document, ts: TrialSet) -> None:
    rec = ts.record
    doc.h(2, "What was measured")
    items = [f"Runs: {run_counts(ts)}."]
    if rec is not None:
        items += [f"Robot: {rec.robot}.", f"Profile: {rec.profile}.",
                  f"Error sources: {rec.error_sources}"
                  + (": " + ", ".join(
                      f"{k} = {str(v).lower() if isinstance(v, bool) else format(v, 'g')}"
                      for k, v in ts.error_model.items()) if ts.error_model else "") + ".",
                  f"Placement: {rec.placement}.", f"Measurement of the end pose: "
                  f"{rec.measurement}.", f"Seed: {rec.seeds}.",
                  f"Fitted to the data it is compared with: {rec.fit}."]
        if rec.wear:
            items.append(f"Wheel wear: {rec.wear}.")
        items += [f"Reported by the robot: {r}." for r in rec.reported]
    if ts.command:
        items.append(f"Regenerate with: `{ts.command}`.")
    doc.ul(items)
    doc.p("Each run runs the maneuver's program from the start pose, waits for rest and "
          "measures the end pose in the target's path frame: x_e along the target heading, "
          "y_e to its left (cm), θ_e counter-clockwise (deg). The CSV has the measured "
          "(`meas_*`), true (`true_*`) and estimated (`est_*`) end poses.")


def _maneuvers(doc: Document, ts: TrialSet) -> None:
    doc.h(2, "Maneuvers")
    items = []
    for name in ts.maneuvers:
        m = load_maneuver(name)
        tx, ty, tt = m.target_pose
        items.append(f"{m.title} (paper Figure {m.figure}, `{m.program_path.name}`): "
                     f"{m.description} Target ({mm_to_cm(tx):g} cm, {mm_to_cm(ty):g} cm, "
                     f"{rad_to_deg(tt):g} deg).")
    doc.ul(items)


def verdict_line(ts: TrialSet) -> str:
    """``"24 of 24 cells within x2, 7 within x1.25"`` and whether that is in-sample; empty
    without a Table 2 maneuver."""
    table = cells(ts.summary)
    if not table:
        return ""
    text = verdict(table)
    note = ts.record.sample_note if ts.record is not None else ""
    return f"{text} ({note})" if note else text


def _table2(doc: Document, ts: TrialSet) -> None:
    doc.h(2, "Table 2 side by side (ours / paper)")
    doc.p("As we read the paper, Table 2's means are of error magnitudes, so our mean "
          "absolute error stands beside the paper's mean, and our sample standard deviation "
          f"(ddof = 1) beside its σ. ✓: within a factor of {FACTOR:g} of the paper's value.")
    header = ["maneuver", "mean |x_e| (cm)", "σ x_e (cm)", "mean |y_e| (cm)", "σ y_e (cm)",
              "mean |θ_e| (deg)", "σ θ_e (deg)"]
    by = {(c["maneuver"], c["error"], c["stat"]): c for c in cells(ts.summary)}
    rows = []
    for name in ts.maneuvers:
        row = [name]
        for err in ERRORS:
            s = ts.summary[name][err]
            for stat, ours in (("mean", s["mae"]), ("std", s["std"])):
                c = by.get((name, err, stat))
                row.append(_f(ours) if c is None else f"{_f(ours)} / {c['paper']:g}"
                           + ("" if math.isnan(ours) else f" {'✓' if c['ok'] else '✗'}"))
        rows.append(row)
    doc.table(header, rows)
    line = verdict_line(ts)
    if line:
        doc.p(f"**{line[0].upper()}{line[1:]}.**")
    agree = order_agrees(ts.summary)
    if agree:
        mine = order_by(ts.summary, "y_e_cm")
        doc.p("Order of the maneuvers from smallest to largest error, paper: "
              f"{' < '.join(PAPER_ORDER)} (the same in all six columns). Ours agrees in "
              f"{sum(agree.values())} of 6 columns"
              + ("" if all(agree.values()) else
                 f" (disagrees in {', '.join(k for k, v in agree.items() if not v)})")
              + f"; by mean |y_e|: {' < '.join(mine)}.")


def _failures(doc: Document, ts: TrialSet) -> None:
    failed = ts.failures
    if not failed:
        return
    doc.h(2, "Failed runs")
    doc.p(f"{len(failed)} run{'s' if len(failed) != 1 else ''} could not finish and "
          f"{'are' if len(failed) != 1 else 'is'} left out of the statistics (the trial went "
          "on with the next run):")
    doc.table(["maneuver", "run", "why"], [[r.maneuver, str(r.run), r.failure or ""]
                                          for r in failed])
    hits = {name: sum(r.collided for r in ts.runs_of(name)) for name in ts.maneuvers}
    if any(hits.values()):
        doc.p("Collisions (runs whose body hit an obstacle of the layout: the robot stopped "
              "against it in ERROR): " + ", ".join(
                  f"{name} {k} of {len(ts.runs_of(name))}" for name, k in hits.items())
              + ". Where each hit is in the CSV (`contact_x_cm`, `contact_y_cm`, the "
              "maneuver's frame).")


def _measures(doc: Document, ts: TrialSet) -> None:
    doc.h(2, "All measures (signed errors)")
    rows = []
    for name in ts.maneuvers:
        for err in ERRORS:
            s = ts.summary[name][err]
            lo, hi = s["ci95"]
            rows.append([f"{name} {LABEL[err]}", _f(s["mean"]), _f(s["std"]), _f(s["mae"]),
                         _f(s["rms"]), _f(s["max"]), f"[{_f(lo)}, {_f(hi)}]"])
    doc.table(["maneuver, error", "mean", "std", "mean |e|", "RMS", "max |e|",
               "95% CI of the mean"], rows)


def _ablation(doc: Document, ts: TrialSet) -> None:
    doc.h(2, "Ablation: one error source at a time")
    doc.p(f"The same {ts.ablation_n} runs of each maneuver (same seeds and run indexes) "
          "with only one error source of the profile switched on (`ErrorModel.only`; "
          "whole pulses stay on in every row) and the end pose measured exactly; the row "
          "`measurement`: no robot error source, the end pose read with the profile's "
          "`[measurement]` errors (the same draws as above). Each cell: RMS of the signed "
          "error, and in brackets that source's share of the sum of squared RMS over the "
          "sources.")
    for name in ts.maneuvers:
        doc.h(3, load_maneuver(name).title)
        totals = {err: sum(ts.ablation[s][name][err]["rms"] ** 2 for s in SOURCES)
                  for err in ERRORS}
        rows = []
        for src in SOURCES:
            row = [src]
            for err in ERRORS:
                rms = ts.ablation[src][name][err]["rms"]
                share = rms**2 / totals[err] if totals[err] > 0 else math.nan
                row.append(f"{_f(rms)} ({_f(100 * share, 0)}%)")
            rows.append(row)
        rows.append(["all sources"] + [_f(ts.summary[name][err]["rms"]) for err in ERRORS])
        doc.table(["source", "x_e RMS (cm)", "y_e RMS (cm)", "θ_e RMS (deg)"], rows)
    doc.p("Sources that carry at least 20% of each error:")
    doc.ul(findings(ts.ablation, ts.maneuvers))


def summary_json(ts: TrialSet) -> dict[str, Any]:
    """The ``--json`` object: maneuver -> {n, failed, x_e_cm, y_e_cm, theta_e_deg}."""
    return rounded(ts.summary, 4)


def write_reports(ts: TrialSet, out: Path, spec: str, pool: Executor | None = None,
                  while_plotting: Callable[[], None] | None = None,
                  figures: bool = True) -> list[Path]:
    """Write every file of the report into ``out`` (created); returns them, the Markdown
    report first (Markdown, HTML, CSV, JSON, then the figures). With a ``pool`` the plots
    are drawn there while this process writes the text files and then calls
    ``while_plotting`` (e.g. to write a recording). ``figures`` False: no figure is drawn
    (the report says so); the text files are the same but for that paragraph."""
    out.mkdir(parents=True, exist_ok=True)
    stem = stem_for(spec)
    futures = None
    if pool is not None and figures:
        futures = [pool.submit(fn, *args) for fn, args in figure_tasks(ts, out, stem)]
    csv = out / f"{stem}.csv"
    write_atomic(csv, ts.frame.to_csv(index=False, float_format="%.6f", lineterminator="\n"),
                 TrialError)
    js = out / f"{stem}.json"
    write_atomic(js, json.dumps(summary_json(ts), indent=1) + "\n", TrialError)
    doc = build_document(ts, spec, stem, figures)
    md = out / f"{stem}.md"
    write_atomic(md, to_markdown(doc), TrialError)
    page = out / f"{stem}.html"
    write_atomic(page, to_html(doc), TrialError)
    if while_plotting is not None:
        while_plotting()
    if not figures:
        return [md, page, csv, js]
    drawn = ([f for fut in futures for f in fut.result()] if futures is not None
             else draw_figures(ts, out, stem))
    return [md, page, csv, js, *drawn]


__all__ = ["NOT_DRAWN", "PAPER_TABLE2", "draw_figures", "stem_for", "summary_json",
           "write_reports"]
