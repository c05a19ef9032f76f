"""The ablation: the same trials with one error source at a time (``RobotProfile.only``), so a
report can say which source drives which error (paper section 5's discussion, measured); and
the measurement alone (the profile's ``[measurement]`` reading errors on a robot with no error
source), which the robot source rows leave out."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from robot.profile import ErrorModel, Measurement, RobotProfile
from trials.batch import Job
from trials.simrun import RunResult
from trials.stats import ERRORS

SOURCES: tuple[str, ...] = (*ErrorModel.SOURCES, "measurement")
"""The robot's error sources, then ``measurement`` (how the end pose is read, not the robot)."""


def ablation_label(source: str, maneuver: str) -> str:
    """The job label of one ablation trial."""
    return f"only:{source}:{maneuver}"


def draws_nothing(errors: ErrorModel) -> bool:
    """True when runs under ``errors`` are all the same: no placement error, no random slip,
    no run-to-run diameter mismatch and no wear (the distance driven before does not matter),
    so one run stands for every run."""
    return (errors.placement_sigma_mm == 0 and errors.placement_sigma_deg == 0
            and errors.slip_sigma == 0 and errors.slip_accel_sigma_s2 == 0
            and errors.diameter_mismatch_sigma == 0 and errors.wear_per_m == 0
            and errors.scale_sigma == 0)


def ablation_jobs(profile: RobotProfile, maneuvers: Sequence[str], n: int, seed: int,
                  driven: Mapping[str, tuple[float, float]] | None = None) -> list[Job]:
    """One job per (error source, maneuver): ``profile`` with only that source on, the same
    seeds and run indexes as the full trial, the end pose measured exactly (the row
    ``measurement``: no robot error source, the profile's reading errors, which are the same
    draws as in the full trial). A source whose runs are all alike
    (:func:`draws_nothing`: wheelbase, whole pulses, a fixed diameter mismatch) gets one run; see
    :func:`expand`. ``driven``: maneuver -> (metres before run 0, metres per run), the full
    trial's (``trials.wearplan.trial_driven``), so the wear row wears as the trial did."""
    jobs = []
    exact = Measurement(0.0, 0.0)
    for src in SOURCES:
        if src == "measurement":
            only = profile.error_free()
        else:
            only = dataclasses.replace(profile.only(src), measurement=exact)
        count = 1 if draws_nothing(only.errors) and only.measurement == exact else n
        jobs += [Job(ablation_label(src, name), only, name, count, seed,
                     driven_m=(driven or {}).get(name, (0.0, 0.0))[0],
                     run_m=(driven or {}).get(name, (0.0, 0.0))[1]) for name in maneuvers]
    return jobs


def expand(runs: list[RunResult], n: int) -> list[RunResult]:
    """``n`` runs from a job that ran once because all its runs are alike (run indexes 0..n-1;
    the one run repeated); a full list is returned as it is."""
    if len(runs) >= n:
        return runs
    return [dataclasses.replace(runs[0], run=i) for i in range(n)]


def dominant_sources(ablation: dict[str, dict[str, Any]], maneuver: str, err: str,
                     share_min: float = 0.2) -> list[tuple[str, float]]:
    """Sources whose RMS error, squared, is at least ``share_min`` of the sum of squares over
    all sources, with that share, largest first. ``ablation``: source -> summary."""
    squares = {src: ablation[src][maneuver][err]["rms"] ** 2 for src in ablation
               if maneuver in ablation[src]}
    total = sum(v for v in squares.values() if math.isfinite(v))
    if total <= 0:
        return []
    shares = sorted(((s, v / total) for s, v in squares.items()), key=lambda t: -t[1])
    return [(s, share) for s, share in shares if share >= share_min]


def findings(ablation: dict[str, dict[str, Any]], maneuvers: Sequence[str]) -> list[str]:
    """One sentence per maneuver naming the source(s) behind each error."""
    names = {"x_e_cm": "x_e", "y_e_cm": "y_e", "theta_e_deg": "theta_e"}
    out = []
    for m in maneuvers:
        parts = []
        for err in ERRORS:
            dom = dominant_sources(ablation, m, err)
            text = ", ".join(f"{s} {100 * share:.0f}%" for s, share in dom) or "none"
            parts.append(f"{names[err]}: {text}")
        out.append(f"{m}: " + "; ".join(parts))
    return out
