"""Shared test set-up: no analytics from rerun, the repository root on sys.path, bytecode
caches written, and one deterministic hypothesis profile (docs/engineering.md, "Suite-time
budget")."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import pytest
from hypothesis import settings

from tests.cpu_durations import (  # noqa: F401  (pytest --cpu-durations=N)
    pytest_addoption,
    pytest_configure,
    pytest_runtest_call,
    pytest_runtest_makereport,
    pytest_runtest_setup,
    pytest_runtest_teardown,
)

os.environ.setdefault("RERUN_ANALYTICS", "false")

# A suite started in the background of a script without job control (`pytest ... &` in sh)
# inherits SIGINT ignored, and so would every child it starts: the tests that press Ctrl-C on a
# workbench would see it ignored. Python installs its KeyboardInterrupt handler at start-up only
# where SIGINT is not ignored, so give the suite's processes the handler a terminal would.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Bytecode caches are written even where PYTHONDONTWRITEBYTECODE is set (some shells and
# containers set it): each of the four xdist workers would otherwise compile every changed
# module and rewrite every changed test module's asserts again on every run, and so would
# each `workbench` subprocess (about 0.6 CPU s per worker's collection here). __pycache__/
# is ignored by git.
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

# Property tests draw the same examples on every run and machine (CI, xdist workers, a
# laptop): a failure seen once is seen again. HYPOTHESIS_PROFILE=explore draws fresh ones.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def workbench_cli(capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
                  ) -> Callable[..., subprocess.CompletedProcess[str]]:
    """``workbench ARGS`` in this process, through the console script's entry point
    (``workbench.cli.main``): what ``subprocess.run(..., capture_output=True, text=True)``
    of the command would give (returncode, stdout, stderr), without a new interpreter.

    Output is captured at the file descriptors (rerun's own log lines too) and Python
    warnings are shown on stderr under a fresh interpreter's default filters, so "no
    traceback, no warning on stderr" holds as strictly as for a subprocess. ``cwd``,
    ``input`` (stdin text) and ``env`` (added variables) as for ``subprocess.run``. Use a
    subprocess instead where the process is the point: signals, a terminal, start-up imports.
    """

    def run(*args: str, cwd: Path | str | None = None, input: str | None = None,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
        from workbench.cli import main

        capfd.readouterr()
        with monkeypatch.context() as patch, warnings.catch_warnings():
            patch.setattr(sys, "argv", ["workbench", *args])
            patch.setattr(sys, "stdin", io.StringIO(input or ""))
            for key, value in (env or {}).items():
                patch.setenv(key, value)
            if cwd is not None:
                patch.chdir(cwd)
            _fresh_interpreter_warnings()
            code: int = 0
            try:
                main()
            except SystemExit as exc:
                if isinstance(exc.code, str):
                    print(exc.code, file=sys.stderr)
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        out, err = capfd.readouterr()
        return subprocess.CompletedProcess(["workbench", *args], code, out, err)

    return run


def _fresh_interpreter_warnings() -> None:
    """The warning filters of a fresh ``python`` (no -W, no PYTHONWARNINGS), shown on
    stderr as it shows them (inside a ``warnings.catch_warnings()``)."""
    warnings.resetwarnings()
    for category in (ResourceWarning, ImportWarning, PendingDeprecationWarning,
                     DeprecationWarning):
        warnings.filterwarnings("ignore", category=category)
    warnings.filterwarnings("default", category=DeprecationWarning, module="__main__")

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: TextIO | None = None, line: str | None = None) -> None:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    warnings.showwarning = show


@pytest.fixture(scope="session", autouse=True)
def _plotting_loaded_before_pools_fork() -> None:
    """Load matplotlib's figure machinery (with its font list) and pandas once per test
    process. Trials run in process fork their worker pool from this process, and forked
    workers start with what it has loaded: without this, every trial's workers import them
    again (about 1 s of CPU per trial). Tests that check what a command imports run in
    fresh interpreters and are not affected."""
    import importlib

    for name in ("matplotlib.figure", "matplotlib.backends.backend_agg",
                 "matplotlib.backends.backend_svg", "matplotlib.font_manager", "pandas"):
        importlib.import_module(name)
