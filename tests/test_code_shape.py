"""The shape of the code that docs/engineering.md promises: modules under 500 lines, and
packages that depend downward only (workbench -> trials -> interpreter, protocol -> robot),
counting the lazy imports inside functions too. Read from the source with ``ast``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.line_helpers import ROOT

MAX_MODULE_LINES = 500

MAY_IMPORT: dict[str, frozenset[str]] = {
    "robot": frozenset(),
    "protocol": frozenset({"robot"}),
    "interpreter": frozenset({"robot"}),
    "trials": frozenset({"robot", "protocol", "interpreter"}),
    "workbench": frozenset({"robot", "protocol", "interpreter", "trials"}),
}
"""For each of the project's packages, the others it may import (the table is the rule)."""

MODULES = sorted(p for package in MAY_IMPORT for p in (ROOT / package).rglob("*.py"))


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _imported_packages(path: Path) -> set[str]:
    """The project packages ``path`` imports anywhere in it (top level or in a function)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        found.update(n.split(".")[0] for n in names if n.split(".")[0] in MAY_IMPORT)
    return found


def test_the_five_packages_are_all_found():
    assert {p.relative_to(ROOT).parts[0] for p in MODULES} == set(MAY_IMPORT)


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_a_module_stays_under_500_lines(path: Path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines < MAX_MODULE_LINES, f"{_name(path)} has {lines} lines"


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_a_module_imports_only_the_packages_below_its_own(path: Path):
    own = path.relative_to(ROOT).parts[0]
    upward = _imported_packages(path) - MAY_IMPORT[own] - {own}
    assert not upward, f"{_name(path)} imports {sorted(upward)} ({own} may import " \
        f"{sorted(MAY_IMPORT[own]) or 'none of the others'})"
