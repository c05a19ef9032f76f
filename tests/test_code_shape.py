"""The shape of the code that docs/engineering.md promises: modules under 500 lines,
packages that depend downward only (workbench -> trials -> interpreter, protocol -> robot),
counting the lazy imports inside functions too, and units converted in one module
(robot/units.py). Read from the source with ``ast``."""

from __future__ import annotations

import ast
import functools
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


@functools.cache
def _facts(path: Path) -> tuple[frozenset[str], tuple[tuple[int, int, str], ...]]:
    """What the checks below read from one module, from one parse: the project packages it
    imports and its inline unit conversions. The tree is not kept (some 200 modules' trees
    alive slow every garbage collection of the test process after)."""
    text = path.read_text(encoding="utf-8")
    imported, conversions = _scan(text, ast.parse(text, filename=str(path)))
    return frozenset(imported), tuple(sorted(conversions))


def _imported_packages(node: ast.Import | ast.ImportFrom) -> set[str]:
    """The project packages one import statement imports."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif node.level == 0 and node.module:
        names = [node.module]
    else:
        return set()
    return {n.split(".")[0] for n in names if n.split(".")[0] in MAY_IMPORT}


def test_the_five_packages_are_all_found():
    assert {p.relative_to(ROOT).parts[0] for p in MODULES} == set(MAY_IMPORT)


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_a_module_stays_under_500_lines(path: Path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines < MAX_MODULE_LINES, f"{_name(path)} has {lines} lines"


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_a_module_imports_only_the_packages_below_its_own(path: Path):
    own = path.relative_to(ROOT).parts[0]
    upward = _facts(path)[0] - MAY_IMPORT[own] - {own}
    assert not upward, f"{_name(path)} imports {sorted(upward)} ({own} may import " \
        f"{sorted(MAY_IMPORT[own]) or 'none of the others'})"


# ---------------------------------------------------------------- units in one module

UNITS_MODULE = ROOT / "robot" / "units.py"
UNIT_FACTORS = (10, 0.1)
"""cm <-> mm, degrees <-> the wire's 0.1 degree: a product or quotient with one of these."""
UNIT_CONSTANTS = frozenset({"MM_PER_CM", "DDEG_PER_DEG", "UM_PER_MM", "URAD_PER_RAD"})
"""robot.units' own factors: used inline elsewhere they are an inline conversion too."""
ANGLE_CALLS = frozenset({"radians", "degrees", "deg2rad", "rad2deg"})
"""math's and numpy's degree <-> radian functions (robot.units wraps them)."""
NOT_UNITS: dict[tuple[str, str], str] = {}
"""(module, expression) -> why it is no unit conversion. Empty: the few factors of ten that
are no unit are named constants where they are used (``DECADE`` in
workbench/recording/grid.py). Add an entry only with its reason."""


def _number(node: ast.expr, values: tuple[float, ...]) -> bool:
    return (isinstance(node, ast.Constant) and type(node.value) in (int, float)
            and node.value in values)


def _unit_factor(node: ast.expr) -> bool:
    if isinstance(node, ast.Name | ast.Attribute):
        return (node.id if isinstance(node, ast.Name) else node.attr) in UNIT_CONSTANTS
    return _number(node, UNIT_FACTORS)


def _is_pi(node: ast.expr) -> bool:
    return (isinstance(node, ast.Attribute) and node.attr == "pi") or (
        isinstance(node, ast.Name) and node.id == "pi")


def _chain(node: ast.expr) -> list[ast.expr]:
    """The operands of a chain of products and quotients (``a * b / c`` -> a, b, c)."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult | ast.Div):
        return _chain(node.left) + _chain(node.right)
    return [node]


_PRODUCT = (ast.Mult, ast.Div)


def _conversion(node: ast.expr | ast.stmt, top: bool) -> bool:
    """Whether ``node`` converts a unit inline (see the module docstring of robot.units);
    ``top``: it is no operand of a product or quotient (where a chain ``t * pi / 180`` is
    judged as one)."""
    if isinstance(node, ast.Call):
        f = node.func
        return (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")) in ANGLE_CALLS
    if isinstance(node, ast.AugAssign):
        return isinstance(node.op, _PRODUCT) and _unit_factor(node.value)
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, _PRODUCT)):
        return False
    if _unit_factor(node.right) or (isinstance(node.op, ast.Mult) and _unit_factor(node.left)):
        return True
    operands = _chain(node) if top else []
    return any(map(_is_pi, operands)) and any(_number(o, (180,)) for o in operands)


def _scan(text: str, tree: ast.Module) -> tuple[set[str], list[tuple[int, int, str]]]:
    """One walk over a module's ``tree``: the project packages it imports anywhere in it (top
    level or in a function), and (line, column, expression) of each inline unit conversion."""
    imported: set[str] = set()
    found = []
    inner: set[int] = set()  # products and quotients that are an operand of another
    for n in ast.walk(tree):  # parents before children
        if isinstance(n, ast.BinOp) and isinstance(n.op, _PRODUCT):
            inner.update(id(o) for o in (n.left, n.right)
                         if isinstance(o, ast.BinOp) and isinstance(o.op, _PRODUCT))
        elif isinstance(n, ast.Import | ast.ImportFrom):
            imported |= _imported_packages(n)
            continue
        elif not isinstance(n, ast.Call | ast.AugAssign):
            continue
        if _conversion(n, id(n) not in inner):
            found.append((n.lineno, n.col_offset + 1, ast.get_source_segment(text, n) or ""))
    return imported, found


def inline_conversions(text: str) -> list[tuple[int, int, str]]:
    """(line, column, expression) of each inline unit conversion in the Python ``text``."""
    return sorted(_scan(text, ast.parse(text))[1])


def test_units_are_converted_only_in_robot_units():
    found = []
    for path in MODULES:
        if path == UNITS_MODULE:
            continue
        found += [f"{_name(path)}:{line}:{col}: {expr}" for line, col, expr in _facts(path)[1]
                  if (_name(path), expr) not in NOT_UNITS]
    assert not found, (f"{len(found)} inline unit conversions; use robot.units (cm_to_mm, "
                       "mm_to_cm, deg_to_rad, rad_to_deg, ...) or name a factor that is no "
                       "unit:\n" + "\n".join(found))


@pytest.mark.parametrize("line", [
    "x_cm = x_mm / 10.0", "x_mm = 10 * x_cm", "theta_ddeg = theta_deg * 10",
    "theta_deg = ddeg * 0.1", "x /= 10", "y = p.x_mm / MM_PER_CM", "w = d * units.DDEG_PER_DEG",
    "t = math.radians(d)", "d = np.degrees(t)", "t = numpy.deg2rad(d)", "d = rad2deg(t)",
    "d = t * (180.0 / math.pi)", "t = d * pi / 180", "d = 180 * t / np.pi",
])
def test_the_unit_check_finds_a_conversion_written_inline(line: str):
    assert [expr for _, _, expr in inline_conversions(line)] != [], line


@pytest.mark.parametrize("line", [
    "n = runs * DECADE", "step = 10.0 ** k", "y = x + 10", "share = part / 100",
    "half = x / 2.0", "turn = 2 * math.pi", "t = deg_to_rad(d)", "x_mm = cm_to_mm(x_cm)",
])
def test_the_unit_check_leaves_what_is_no_conversion(line: str):
    assert inline_conversions(line) == [], line


def test_the_unit_check_says_where_a_conversion_is():
    assert inline_conversions("a = 1\nb = (a + 2) / 10.0\n") == [(2, 5, "(a + 2) / 10.0")]
