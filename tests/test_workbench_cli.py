"""The command line as a whole: one-line errors for every bad option value, --version, shell
completion, `python -m workbench`, help without value placeholders on flags."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from tests.line_helpers import ROOT
from workbench import cli


def run_main(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    """``workbench ARGS`` through the console-script entry point, in this process."""
    monkeypatch.setattr(sys, "argv", ["workbench", *args])
    with pytest.raises(SystemExit) as done:
        cli.main()
    out, err = capsys.readouterr()
    code = done.value.code
    return (code if isinstance(code, int) else 0 if code is None else 1), out, err


@pytest.mark.parametrize(("args", "expected"), [
    (["run", "examples/square.rob", "--seed", "-1"], "--seed -1: a seed must be a whole number"),
    (["run", "examples/square.rob", "--max-s", "nan"], "--max-s nan: must be a finite number"),
    (["run", "examples/square.rob", "--max-s", "inf"], "--max-s inf: must be a finite number"),
    (["run", "examples/square.rob", "--max-s", "-3"], "--max-s -3: must be a finite number"),
    (["run", "examples/square.rob", "--dry-run", "--limit", "-5"], "--limit -5: must be a whole"),
    (["run", "examples/square.rob", "--baud", "0"], "--baud 0: must be a line speed"),
    (["run", "examples/square.rob", "--seed", "abc"], "run: Invalid value for '--seed'"),
    (["run", "examples/square.rob", "--robot", "256=sim"], "robot number must be 1..255"),
    (["run"], "run: Missing argument 'PROGRAM'"),
    (["console", "--seed", "-1"], "--seed -1: a seed must be a whole number"),
    (["robot", "serve", "--pty", "--seed", "-1"], "--seed -1: a seed must be a whole number"),
    (["robot", "serve", "--pty", "--poll-ms", "nan"], "--poll-ms nan: must be a finite number"),
    (["robot", "serve", "--pty", "--id", "0"], "--id 0: a robot number must be 1..255"),
    (["robot", "serve", "--pty", "--baud", "-9600"], "--baud -9600: must be a line speed"),
    (["--bogus"], "No such option: --bogus"),
])
def test_a_bad_option_value_is_one_line_that_names_it_and_exits_2(monkeypatch, capsys, args,
                                                                   expected):
    code, out, err = run_main(monkeypatch, capsys, *args)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("workbench: error: "), err
    assert expected in err


def test_version_prints_the_installed_version(monkeypatch, capsys):
    from importlib.metadata import version

    code, out, _ = run_main(monkeypatch, capsys, "--version")
    assert code == 0
    assert out == f"workbench {version('locomotion-workbench')}\n"


def test_python_dash_m_workbench_is_the_same_command_line():
    done = subprocess.run([sys.executable, "-m", "workbench", "check", "examples/square.rob"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("examples/square.rob: ok (")


def test_flags_show_no_value_placeholder_in_the_help():
    cli._register()
    for args in (["--help"], ["run", "--help"], ["trial", "--help"], ["robot", "serve",
                                                                     "--help"]):
        result = CliRunner().invoke(cli.app, args, env={"COLUMNS": "120"})
        assert result.exit_code == 0, result.output
        assert "<bool>" not in result.output, args
    run_help = CliRunner().invoke(cli.app, ["run", "--help"], env={"COLUMNS": "120"}).output
    assert "--json" in run_help and "--robot" in run_help and "N=SPEC" in run_help


def test_shell_completion_completes_commands_and_options():
    cli._register()
    # The script a shell sources, asked for by name: `--show-completion` would ask shellingham
    # which shell is the parent, which a suite started outside a shell cannot answer.
    script = CliRunner().invoke(cli.app, [], env={"_WORKBENCH_COMPLETE": "source_bash"},
                                prog_name="workbench")
    assert script.exit_code == 0 and "_WORKBENCH_COMPLETE=complete_bash" in script.output
    env = {**os.environ, "_WORKBENCH_COMPLETE": "complete_bash", "COMP_CWORD": "1",
           "COMP_WORDS": "workbench ru"}
    done = subprocess.run([sys.executable, "-m", "workbench"], env=env, capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert done.stdout.split() == ["run"]
    env.update(COMP_CWORD="2", COMP_WORDS="workbench run --pro")
    done = subprocess.run([sys.executable, "-m", "workbench"], env=env, capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert done.stdout.split() == ["--profile", "--progress"]
