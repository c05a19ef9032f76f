"""The report of ``workbench calibrate umbmark``: Markdown and HTML (one document,
``trials.document``), a JSON of every number, and the figure (PNG with an SVG beside it),
each written whole or not at all (``robot.files.write_atomic``)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from robot.files import write_atomic
from robot.units import mm_to_cm, rad_to_deg
from trials.document import Document, to_html, to_markdown
from trials.errors import TrialError
from trials.umbmark.calibration import Calibration
from trials.umbmark.model import turns_factor
from trials.umbmark.runs import WORDS, SquareTest
from trials.umbmark.square import DIRECTIONS
from trials.umbmark.table2 import change_summary

ERROR_WORDS = {"x_e_cm": "x_e (cm)", "y_e_cm": "y_e (cm)", "theta_e_deg": "θ_e (deg)"}


def report_stem(profile_out: Path) -> str:
    """The report's file stem for a calibrated profile written to ``profile_out``."""
    return f"umbmark-{profile_out.stem}"


def _cm(mm: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(mm) else f"{mm_to_cm(mm):.{digits}f}"


def _factor(before: float, after: float) -> str:
    return f"{before / after:.1f}x smaller" if after > 0 else "to zero"


def firmware_lines(cal: Calibration) -> list[str]:
    """The corrected odometry constants, one line each, as a robot's firmware needs them."""
    old, new, d = cal.profile.geometry, cal.calibrated.geometry, cal.derivation
    return [f"mm per pulse, left wheel (H_L): {new.mm_per_pulse_left:.7g} "
            f"(was {old.mm_per_pulse_left:.7g}, x {d.c_left:.7f})",
            f"mm per pulse, right wheel (H_R): {new.mm_per_pulse_right:.7g} "
            f"(was {old.mm_per_pulse_right:.7g}, x {d.c_right:.7f})",
            f"wheelbase (T): {new.wheelbase_mm:.7g} mm "
            f"(was {old.wheelbase_mm:.7g} mm, x {d.e_b:.7f})"]


def found_lines(cal: Calibration) -> list[str]:
    """What the test found, with the true values of a simulated robot beside."""
    d = cal.derivation
    radius = "infinite (no curvature)" if math.isinf(d.radius_mm) else \
        f"{d.radius_mm / 1000.0:.1f} m"
    lines = [f"alpha {rad_to_deg(d.alpha_rad):+.4f} deg per 90-degree turn (first order "
             f"{rad_to_deg(d.alpha_first_rad):+.4f}), beta {rad_to_deg(d.beta_rad):+.4f} "
             f"deg per leg (first order {rad_to_deg(d.beta_first_rad):+.4f}); the two leave "
             f"{mm_to_cm(d.residual_mm):.2f} cm of the centres of gravity unexplained",
             f"R {radius}, E_d {d.e_d:.6f}, E_b {d.e_b:.6f}"]
    if cal.truth is not None:
        t_d, t_b = cal.truth
        lines.append(f"the simulated body: E_d {t_d:.6f}, E_b {t_b:.6f} (found: E_d - 1 "
                     f"{_off(d.e_d, t_d)}, E_b - 1 {_off(d.e_b, t_b)} of the true deviation "
                     "from 1)")
        e = cal.profile.errors
        if e.scale_error:
            t_turn = turns_factor(cal.profile)
            lines.append(f"with its wheels' scale error ({e.scale_error:+.5f}) the turns need "
                         f"E_b {t_turn:.6f} (found: E_b - 1 {_off(d.e_b, t_turn)} of that)")
        if e.slip_per_accel_s2 or e.slip_accel_sigma_s2 or e.wear_per_m or e.scale_error:
            lines.append("the body's E_b is its wheelbase alone; wheels that roll smaller "
                         "than believed (the scale error, wear) and slip while they speed "
                         "up and slow down in the turns make every turn short too, which the "
                         "test measures with alpha and E_b corrects")
        if e.diameter_mismatch_sigma or e.scale_sigma:
            lines.append(f"the wheels vary from run to run (their ratio by σ "
                         f"{e.diameter_mismatch_sigma:.2g} around the fixed mismatch "
                         f"{e.diameter_mismatch:.3g}, their common scale by σ "
                         f"{e.scale_sigma:.2g}): the centres of gravity of {cal.n} runs, "
                         "and so E_d and E_b, carry that noise")
    return lines


def _off(found: float, true: float) -> str:
    if true == 1.0:
        return f"{found - 1:+.2e} (true 0)"
    return f"{100 * (found - true) / (true - 1):+.1f}%"


# ---------------------------------------------------------------------- JSON

def _test_json(t: SquareTest) -> dict[str, Any]:
    out: dict[str, Any] = {"e_max_syst_cm": round(mm_to_cm(t.e_max_syst), 4),
                           "measured_by": t.measured_by}
    for d in DIRECTIONS:
        cx, cy = t.cg(d)
        out[d] = {"cg_x_cm": round(mm_to_cm(cx), 4), "cg_y_cm": round(mm_to_cm(cy), 4),
                  "r_cg_cm": round(mm_to_cm(t.r_cg(d)), 4),
                  "spread_cm": round(mm_to_cm(t.spread(d)), 4),
                  "runs": [{"run": r.run, "eps_x_cm": round(mm_to_cm(r.eps_mm[0]), 4),
                            "eps_y_cm": round(mm_to_cm(r.eps_mm[1]), 4)} for r in t.of(d)]}
    return out


def report_json(cal: Calibration) -> dict[str, Any]:
    """Every number of the calibration (cm, degrees, factors)."""
    d, new = cal.derivation, cal.calibrated.geometry
    out: dict[str, Any] = {
        "side_cm": cal.side_cm, "n": cal.n, "seed": cal.seed, "profile": cal.profile.name,
        "before": _test_json(cal.before),
        "found": {"alpha_deg": rad_to_deg(d.alpha_rad), "beta_deg": rad_to_deg(d.beta_rad),
                  "alpha_first_order_deg": rad_to_deg(d.alpha_first_rad),
                  "beta_first_order_deg": rad_to_deg(d.beta_first_rad),
                  "residual_cm": mm_to_cm(d.residual_mm),
                  "radius_cm": None if math.isinf(d.radius_mm) else mm_to_cm(d.radius_mm),
                  "e_d": d.e_d, "e_b": d.e_b, "c_left": d.c_left, "c_right": d.c_right},
        "corrected": {"mm_per_pulse_left": new.mm_per_pulse_left,
                      "mm_per_pulse_right": new.mm_per_pulse_right,
                      "wheelbase_mm": new.wheelbase_mm},
        "after": None if cal.after is None else _test_json(cal.after),
        "true": None if cal.truth is None else {
            "e_d": cal.truth[0], "e_b": cal.truth[1],
            "e_b_turns": turns_factor(cal.profile)},
        "systematic": None if cal.systematic is None else {
            "before_e_max_syst_cm": mm_to_cm(cal.systematic[0].e_max_syst),
            "after_e_max_syst_cm": mm_to_cm(cal.systematic[1].e_max_syst)},
        "table2": None if cal.table2 is None else [
            {"maneuver": c.maneuver, "error": c.error, "stat": c.stat, "paper": c.paper,
             "before": c.before, "after": c.after} for c in cal.table2],
    }
    return out


# ---------------------------------------------------------------------- the document

def _measured(doc: Document, cal: Calibration, command: str) -> None:
    doc.h(2, "What was measured")
    items = [f"**Test**: Borenstein and Feng's bidirectional square, side {cal.side_cm:g} cm, "
             f"{cal.n} runs each way, clockwise first and then alternating, each from rest at "
             "the start to rest at the start, at rest on every corner and turning there on "
             "the spot",
             f"**Return positions**: {cal.before.measured_by}; the return error of a run is "
             "the measured end position minus the one its odometry reports",
             f"**Robot**: profile `{cal.profile.name}`"
             + ("" if cal.seed is None else f", simulated, seed {cal.seed}")]
    if cal.after is not None:
        items.append("**After**: the same test on the calibrated profile, the runs in the same "
                     "states of wear (before run k the wheels rolled k squares), other random "
                     "draws")
    items.append(f"**Regenerate with**: `{command}`")
    doc.ul(items)


def _tests(doc: Document, cal: Calibration) -> None:
    doc.h(2, "Return position errors")
    tests = [("before", cal.before)] + ([("after", cal.after)] if cal.after else [])
    header = ["measure"] + [f"{name} (cm)" for name, _ in tests]
    rows = []
    for d in DIRECTIONS:
        rows.append([f"{WORDS[d]}: centre of gravity x, y"]
                    + [f"{_cm(t.cg(d)[0])}, {_cm(t.cg(d)[1])}" for _, t in tests])
        rows.append([f"{WORDS[d]}: r_cg"] + [_cm(t.r_cg(d)) for _, t in tests])
        rows.append([f"{WORDS[d]}: spread (non-systematic)"] + [_cm(t.spread(d))
                                                                 for _, t in tests])
    rows.append(["**E_max,syst**"] + [_cm(t.e_max_syst) for _, t in tests])
    doc.table(header, rows)
    if cal.after is not None:
        doc.p(f"E_max,syst {_cm(cal.before.e_max_syst)} -> {_cm(cal.after.e_max_syst)} cm: "
              f"{_factor(cal.before.e_max_syst, cal.after.e_max_syst)}. A centre of gravity "
              f"of {cal.n} runs whose points spread by s is known to about s / sqrt({cal.n}) "
              "per direction: where the after test's r_cg is of that size, its E_max,syst is "
              "the noise of the test rather than a systematic error.")
    if cal.systematic is not None:
        b, a = (t.e_max_syst for t in cal.systematic)
        doc.p(f"**The systematic errors alone** (the same robots with their random error "
              f"parts off: placement, run-to-run wheel sizes, the reading of the end pose; "
              f"the random slips by their means): E_max,syst {_cm(b)} -> {_cm(a)} cm, "
              f"{_factor(b, a)}.")


def _found(doc: Document, cal: Calibration) -> None:
    doc.h(2, "What the test found")
    doc.ul(found_lines(cal))
    doc.h(2, "The corrected odometry")
    doc.p("The calibrated profile corrects what the robot believes (`[geometry]`); its true "
          "body is declared in `[plant]`, unchanged. For a robot's firmware:")
    doc.ul(firmware_lines(cal))


def _table2(doc: Document, cal: Calibration) -> None:
    if not cal.table2:
        return
    doc.h(2, "Table 2 after calibration")
    doc.p(f"The paper's four maneuvers, the same runs (seed {cal.seed}, the same random "
          f"draws) on the robot before and after: {change_summary(cal.table2)}. A mean is of "
          "absolute errors, σ the standard deviation, as in Table 2; the calibration removes "
          "systematic errors, so the means shrink and the σ (the run-to-run part) stay.")
    rows = [[f"{c.maneuver} {ERROR_WORDS[c.error]} {'mean' if c.stat == 'mean' else 'σ'}",
             f"{c.paper:g}", f"{c.before:.3f}", f"{c.after:.3f}", f"{c.factor:.2f}",
             c.change] for c in cal.table2]
    doc.table(["cell", "paper", "before", "after", "after / before", "change"], rows)


def _runs(doc: Document, cal: Calibration) -> None:
    doc.h(2, "Every run")
    tests = [("before", cal.before)] + ([("after", cal.after)] if cal.after else [])
    rows = []
    for name, t in tests:
        for r in t.runs:
            rows.append([name, str(r.run), WORDS[r.direction], _cm(r.eps_mm[0]),
                         _cm(r.eps_mm[1]), f"{_cm(r.measured_end[0])}, "
                         f"{_cm(r.measured_end[1])}",
                         f"{_cm(r.estimated_end[0])}, {_cm(r.estimated_end[1])}"])
    doc.table(["test", "run", "direction", "ε_x (cm)", "ε_y (cm)", "measured end (cm)",
               "odometry's end (cm)"], rows)


def build_document(cal: Calibration, stem: str, command: str) -> Document:
    """The report's content (rendered to Markdown and HTML)."""
    doc = Document(f"Odometry calibration (UMBmark) of profile {cal.profile.name}")
    _measured(doc, cal, command)
    _tests(doc, cal)
    doc.img(f"{stem}.png", "return position errors before and after, with the centres of "
            "gravity, their 1σ and 2σ ellipses and the E_max,syst circle")
    _found(doc, cal)
    _table2(doc, cal)
    _runs(doc, cal)
    doc.h(2, "Files")
    doc.ul([f"`{stem}.md`, `{stem}.html`: this report", f"`{stem}.json`: every number",
            f"`{stem}.png` (an SVG beside it): the figure"])
    return doc


def _points(t: SquareTest, twin: SquareTest | None, title: str) -> Any:
    from trials.figures.umbmark import ReturnPoints

    sys = None if twin is None else {d: (mm_to_cm(twin.cg(d)[0]), mm_to_cm(twin.cg(d)[1]))
                                     for d in DIRECTIONS}
    return ReturnPoints(title, {d: mm_to_cm(t.eps(d)) for d in DIRECTIONS}, sys)


def figure(cal: Calibration) -> Any:
    """The report's figure (``trials.figures.umbmark``)."""
    from trials.figures.umbmark import umbmark_figure

    twins = cal.systematic or (None, None)
    before = _points(cal.before, twins[0], "Before calibration")
    after = None if cal.after is None else _points(cal.after, twins[1], "After calibration")
    what = f"E_max,syst {_cm(cal.before.e_max_syst)} cm"
    if cal.after is not None:
        what += f" -> {_cm(cal.after.e_max_syst)} cm"
    return umbmark_figure(before, after, (f"UMBmark return position errors, {cal.side_cm:g} cm "
                                          f"square, {cal.n} runs each way:", what))


def write_report(cal: Calibration, out: Path, stem: str, command: str) -> list[Path]:
    """Write the report files into ``out``; returns them (Markdown, HTML, JSON, PNG, SVG)."""
    from trials.figures.style import save

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TrialError(f"{out}: cannot make the report directory: "
                         f"{exc.strerror or exc}") from None
    doc = build_document(cal, stem, command)
    files = [out / f"{stem}.md", out / f"{stem}.html", out / f"{stem}.json"]
    write_atomic(files[0], to_markdown(doc), TrialError)
    write_atomic(files[1], to_html(doc), TrialError)
    write_atomic(files[2], json.dumps(report_json(cal), indent=1, allow_nan=False) + "\n",
                 TrialError)
    return files + save(figure(cal), out / f"{stem}.png")
