"""The committed reference reports (reports/trial-all.*, from `workbench trial all --n 30
--seed 0`) are what the code and the paper profile produce today.

The trial is run and its text files written again (`--no-figures`); the Markdown report is
compared as the command writes it with its figures, and every figure it shows must be among
the committed files. The figures themselves are not drawn again here (4 of the 5 CPU seconds
of this module): the same drawing code is exercised by the smaller trials of
test_trials_cli.py and test_trials_failures.py and figure by figure in test_trials_figures.py.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from robot.profile import load_profile
from trials.batch import make_pool
from trials.document import to_markdown
from trials.maneuvers import MANEUVER_NAMES
from trials.report import NOT_DRAWN, build_document, write_reports
from trials.report_figures import figure_captions
from trials.trial import TrialSet, run_trial_set

REPORTS = Path(__file__).resolve().parent.parent / "reports"


@pytest.fixture(scope="module")
def trial_set() -> TrialSet:
    with make_pool() as pool:
        return run_trial_set(load_profile("paper"), MANEUVER_NAMES, 30, 0,
                             profile_name="paper", pool=pool)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory, trial_set):
    out = tmp_path_factory.mktemp("reference")
    files = write_reports(trial_set, out, "all", figures=False)
    assert [f.name for f in files] == ["trial-all.md", "trial-all.html", "trial-all.csv",
                                       "trial-all.json"]
    return out


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_every_run_of_the_reference_csv_is_regenerated_to_the_printed_digits(regenerated):
    ours, committed = _rows(regenerated / "trial-all.csv"), _rows(REPORTS / "trial-all.csv")
    assert len(committed) == 120
    assert ours == committed


def test_the_reference_statistics_and_reports_match(regenerated, trial_set):
    ours = json.loads((regenerated / "trial-all.json").read_text())
    committed = json.loads((REPORTS / "trial-all.json").read_text())
    assert ours == committed
    report = (REPORTS / "trial-all.md").read_text()
    assert to_markdown(build_document(trial_set, "all", "trial-all")) == report
    head, figures_and_after = report.split("## Figures\n", 1)
    after = figures_and_after[figures_and_after.index("\n## Ablation"):]
    assert (regenerated / "trial-all.md").read_text() == (
        f"{head}## Figures\n\n{NOT_DRAWN}\n{after}")  # the rest as committed
    names = ["trial-all-endpoints", "trial-all-table2"] + [
        f"trial-all-{m}-{kind}" for m in MANEUVER_NAMES for kind in ("deviation", "errors")]
    assert [src for src, _ in figure_captions(trial_set, "trial-all")] == [
        name + ".png" for name in names]
    for name in names:
        for suffix in (".png", ".svg"):
            assert (REPORTS / (name + suffix)).is_file(), name + suffix
            assert not (regenerated / (name + suffix)).exists(), name + suffix
