"""The ablation: the same trials with one error source at a time (``ErrorModel.only``), so a
report can say which source drives which error (paper section 5's discussion, measured)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from robot.profile import ErrorModel, RobotProfile
from trials.batch import Job
from trials.stats import ERRORS

SOURCES: tuple[str, ...] = ErrorModel.SOURCES


def ablation_label(source: str, maneuver: str) -> str:
    """The job label of one ablation trial."""
    return f"only:{source}:{maneuver}"


def ablation_jobs(profile: RobotProfile, maneuvers: Sequence[str], n: int, seed: int
                  ) -> list[Job]:
    """One job per (error source, maneuver): ``profile`` with only that source on, the same
    seeds and run indexes as the full trial."""
    return [Job(ablation_label(src, name), profile.with_errors(profile.errors.only(src)),
                name, n, seed) for src in SOURCES for name in maneuvers]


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
