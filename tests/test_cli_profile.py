"""`workbench profile fit` and `workbench profile judge` (in process: typer's CliRunner)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

import workbench.cli as cli
from robot.profile import load_profile

runner = CliRunner()


def _run(*args: str):
    cli._register()
    return runner.invoke(cli.app, list(args), catch_exceptions=False)


def test_profile_fit_writes_a_profile_that_says_what_it_was_fitted_on(tmp_path):
    out = tmp_path / "refit.toml"
    result = _run("profile", "fit", "--n", "3", "--data-seeds", "100", "--starts", "2",
                  "--rounds", "1", "--held-out", "5", "--write", str(out))
    assert result.exit_code == 0, result.output
    fitted = load_profile(out)
    assert fitted.fit is not None and fitted.fit.data_seeds == (100,)
    assert fitted.fit.runs_per_maneuver == 3 and "workbench profile fit" in fitted.fit.method
    assert fitted.fit.held_out_seeds == (5,)
    assert "# in-sample (data seeds)" in result.stdout and "# held out" in result.stdout
    assert "[errors]" in result.stdout and "data_seeds = [100]" in result.stdout
    lines = [ln for ln in result.stdout.splitlines() if ln.startswith("#    5 ")]
    assert len(lines) == 1  # the held-out seed is judged after the fit


@pytest.mark.parametrize(("args", "message"), [
    (("--data-seeds", "3-1"), "--data-seeds 3-1: a range A-B needs 0 <= A <= B"),
    (("--data-seeds", "x"), "--data-seeds x: seeds are whole numbers or ranges"),
    (("--data-seeds", "1-4", "--held-out", "4-9"), "seed 4 is also a data seed"),
    (("--engine", "gpu"), "--engine gpu: must be one of auto, scalar, batch"),
])
def test_profile_fit_refuses_bad_seeds_in_one_line(args, message):
    result = _run("profile", "fit", *args)
    assert result.exit_code == 2 and message in result.stderr
    assert "Traceback" not in result.output


def test_profile_judge_splits_in_sample_from_held_out_seeds_and_pools_each_group():
    result = _run("profile", "judge", "paper", "--n", "3", "--seeds", "0,1,100")
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert text.index("# in-sample") < text.index("#  100 ") < text.index("# held out")
    assert text.index("# held out") < text.index("#    0 ") < text.index("#    1 ")
    # a group of one seed has nothing to pool; the two held-out seeds pool 6 runs a maneuver
    pooled = [ln for ln in text.splitlines() if ln.startswith("# pooled")]
    assert len(pooled) == 1 and pooled[0].startswith("# pooled (6 runs a maneuver): ")
    assert text.index("#    1 ") < text.index("# pooled")
