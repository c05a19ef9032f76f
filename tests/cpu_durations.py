"""``pytest --cpu-durations=N``: the N tests that cost the most CPU seconds, and the suite's
total, at the end of the run (docs/engineering.md, "Suite-time budget").

On a machine shared with other work, wall times (``--durations``) grow with the load; CPU
seconds hardly do. Each test's CPU is measured in the process that runs it (an xdist worker
or pytest itself): its own user + system time over set-up, call and tear-down, plus that of
the child processes it waited for (a ``workbench`` subprocess, a recording's reader, a
trial's pool workers once they have ended). The figure travels to the controller in the
test's report (``cpu_s`` among its user properties), so it works under ``-n 4``. What no test
pays is left out: interpreter and worker start-up, collection, session fixtures' own set-up
is counted in the first test that uses them.
"""

from __future__ import annotations

import resource
from collections.abc import Generator

import pytest

CPU_KEY = pytest.StashKey[float]()


def _cpu_s() -> float:
    """User + system seconds of this process and of its children that were waited for."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="show the N tests that cost the most CPU seconds (0: all) and "
                          "the total")


def _measured(item: pytest.Item) -> Generator[None, None, None]:
    start = _cpu_s()
    yield
    item.stash[CPU_KEY] = item.stash.get(CPU_KEY, 0.0) + _cpu_s() - start


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Generator[None, None, None]:
    yield from _measured(item)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Generator[None, None, None]:
    yield from _measured(item)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item: pytest.Item) -> Generator[None, None, None]:
    yield from _measured(item)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]
                              ) -> Generator[None, None, None]:
    outcome = yield
    if call.when == "teardown" and item.config.getoption("cpu_durations") is not None:
        report = outcome.get_result()
        report.user_properties.append(("cpu_s", item.stash.get(CPU_KEY, 0.0)))


class _Collected:
    """The CPU seconds of every test, as the reports reach this process."""

    def __init__(self) -> None:
        self.cpu_s: dict[str, float] = {}

    @pytest.hookimpl
    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        for key, value in report.user_properties:
            if key == "cpu_s" and report.when == "teardown":
                self.cpu_s[report.nodeid] = float(value)

    @pytest.hookimpl
    def pytest_terminal_summary(self, terminalreporter: pytest.TerminalReporter) -> None:
        if not self.cpu_s:
            return
        n = terminalreporter.config.getoption("cpu_durations")
        ranked = sorted(self.cpu_s.items(), key=lambda kv: -kv[1])
        shown = ranked if not n else ranked[:n]
        total = sum(self.cpu_s.values())
        terminalreporter.write_sep("=", f"{n or 'all'} most CPU-costly tests "
                                        "(user + system, children waited for)")
        for nodeid, cpu_s in shown:
            terminalreporter.write_line(f"{cpu_s:6.2f}s cpu  {nodeid}")
        terminalreporter.write_line(f"{total:.1f} CPU s in {len(self.cpu_s)} tests")


def pytest_configure(config: pytest.Config) -> None:
    worker = hasattr(config, "workerinput")
    if config.getoption("cpu_durations") is not None and not worker:
        config.pluginmanager.register(_Collected(), "cpu-durations")
