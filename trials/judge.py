"""Judging a profile against Table 2 on trial seeds: each seed's trial (``workbench trial all
--n n --seed s``) and all their runs pooled.

The pooled runs are the profile's own answer to "in which order do the maneuvers come?": a
30-run sample of a spread has about 13 % relative error, so two maneuvers whose spreads lie
within 25 % of each other swap on many single seeds even when the model's order is the
paper's (docs/trials.md, "The result: in-sample and held out")."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

    from robot.profile import RobotProfile


@dataclass(frozen=True)
class Judgement:
    """What a profile reaches on some trial seeds.

    ``per_seed``: by seed, the cells within x2 (``x2``) and x1.25 (``x1.25``) of 24 and the
    columns of 6 in the paper's order (``order``) of that seed's trial.
    ``pooled``: the same of all the seeds' runs pooled (each maneuver's runs as one sample).
    ``pooled_columns``: for each of the six columns (``"theta_e_deg.std"``...), whether the
    pooled runs put the four maneuvers in the paper's order."""

    per_seed: dict[int, dict[str, int]]
    pooled: dict[str, int]
    pooled_columns: dict[str, bool]
    runs_per_maneuver: int


def judge(profile: RobotProfile, n: int, seeds: Sequence[int],
          pool: ProcessPoolExecutor | None = None, engine: str = "auto",
          step: Callable[[str], None] | None = None) -> Judgement:
    """Run the trials of ``seeds`` (``n`` runs of each maneuver) on ``profile`` in one batch
    and judge them; ``step(text)`` is told each seed's result as it is scored."""
    from trials.calibrate import score, summary_of, trial_runs
    from trials.paper import order_agrees

    results = trial_runs([profile], n, seeds, pool, engine)
    per_seed = {}
    for s in seeds:
        per_seed[s] = score(summary_of(results, 0, s))
        if step is not None:
            step(f"seed {s}: {per_seed[s]['x2']} cells within x2")
    pooled = summary_of(results, 0, seeds)
    return Judgement(per_seed, score(pooled), order_agrees(pooled), n * len(seeds))
