"""The syntax tree: frozen dataclasses, each with the source position it came from.

Expressions: :class:`Num`, :class:`Var`, :class:`Unary`, :class:`Binary`. Statements:
:class:`Command` (every slow and fast command), :class:`Assign`, :class:`If`, :class:`For`,
:class:`Next`, :class:`Goto`, :class:`Gosub`, :class:`Return`, :class:`End`. A
:class:`Program` is the tuple of its statements in source order plus the label table and the
FOR/NEXT pairing the checker established, so the evaluator needs no further analysis.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class Span:
    """Where a node starts: 1-based ``line`` and ``col``."""

    line: int
    col: int


@dataclass(frozen=True, slots=True)
class Num:
    """An integer constant, already in -32768..32767."""

    span: Span
    value: int


@dataclass(frozen=True, slots=True)
class Var:
    """One of the 26 variables; ``index`` 0..25 is A..Z."""

    span: Span
    index: int

    @property
    def name(self) -> str:
        """The variable's letter, upper case."""
        return chr(ord("A") + self.index)


@dataclass(frozen=True, slots=True)
class Unary:
    """``op operand`` with ``op`` one of ``+ -``."""

    span: Span
    op: str
    operand: Expr


@dataclass(frozen=True, slots=True)
class Binary:
    """``left op right`` with ``op`` one of ``+ - * / % ^``; ``span`` is the operator's."""

    span: Span
    op: str
    left: Expr
    right: Expr


Expr = Num | Var | Unary | Binary


@dataclass(frozen=True, slots=True)
class Command:
    """A slow or fast command: ``name`` is the paper's mnemonic, ``args`` its parameters
    in program units (cm, degrees, mm/s; robot numbers first for fast commands)."""

    span: Span
    name: str
    args: tuple[Expr, ...]


@dataclass(frozen=True, slots=True)
class Assign:
    """``V = expr``."""

    span: Span
    target: Var
    value: Expr


@dataclass(frozen=True, slots=True)
class Goto:
    """``GOTO label``; ``label_span`` is where the label number stands."""

    span: Span
    label: int
    label_span: Span


@dataclass(frozen=True, slots=True)
class Gosub:
    """``GOSUB label``; ``label_span`` is where the label number stands."""

    span: Span
    label: int
    label_span: Span


@dataclass(frozen=True, slots=True)
class Return:
    """``RETURN`` from the latest GOSUB."""

    span: Span


@dataclass(frozen=True, slots=True)
class End:
    """``END``: the program stops."""

    span: Span


@dataclass(frozen=True, slots=True)
class If:
    """``IF left relop right THEN then``; ``relop`` is one of ``= <> < > <= >=``."""

    span: Span
    left: Expr
    relop: str
    right: Expr
    then: Simple


@dataclass(frozen=True, slots=True)
class For:
    """``FOR var = start TO end``: the loop's head (step is always +1)."""

    span: Span
    var: Var
    start: Expr
    end: Expr


@dataclass(frozen=True, slots=True)
class Next:
    """``NEXT`` or ``NEXT var``: the loop's foot."""

    span: Span
    var: Var | None


Simple = Command | Assign | Goto | Gosub | Return | End | If
"""Statements that may follow THEN."""
Statement = Simple | For | Next


@dataclass(frozen=True, slots=True, eq=False)
class Program:
    """A parsed, checked program.

    ``statements`` in source order (blank and comment-only lines hold none); ``labels`` maps
    each label to the index of the first statement at or after its line (``len(statements)``
    for a label after the last statement); ``loops`` maps the index of each FOR to the index
    of its NEXT. Compared and hashed by identity (it holds dicts).
    """

    filename: str
    source: str = field(repr=False)
    statements: tuple[Statement, ...]
    labels: dict[int, int]
    loops: dict[int, int]
