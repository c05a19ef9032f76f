"""No input, however malformed, gets past the interpreter as anything but a diagnostic."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from interpreter import (
    Diagnostic,
    Evaluator,
    ProgramRuntimeError,
    check,
    parse,
)
from robot.commands import Command

VOCABULARY = [
    "GO", "STOP", "GOREL", "SPIN", "VELOCITY", "LOGON", "LOGOFF", "MANUAL", "AUTO", "GET",
    "GGET", "SET", "GSET", "HOLD", "START", "CANCEL", "IF", "THEN", "FOR", "TO", "NEXT",
    "GOTO", "GOSUB", "RETURN", "END", "REM", "RUN", "A", "b", "Z", "i", "AB", "0", "1", "10",
    "20", "32767", "32768", "99999", "-", "+", "*", "/", "%", "^", "(", ")", "=", "<", ">",
    "<>", "<=", ">=", ",", "'", "\n", "\n", "\n", " ", " ", "\t", "$", "\x00", "\u00e9",
]


def exercise(source: str) -> None:
    """check, parse and (when clean) run a bounded part of ``source``: only diagnostics."""
    diagnostics = check(source, "f.rob")
    assert all(isinstance(d, Diagnostic) and d.line >= 1 and d.col >= 1 for d in diagnostics)
    for d in diagnostics[:3]:
        assert d.format(source).startswith("f.rob:")
    if diagnostics:
        return
    program = parse(source, "f.rob")
    try:
        for robot, cmd in itertools.islice(Evaluator(program, statement_budget=2000), 200):
            assert robot >= 1 and isinstance(cmd, Command)
    except ProgramRuntimeError as exc:
        assert exc.diagnostic.format(source).startswith("f.rob:")


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(VOCABULARY), max_size=60).map(" ".join))
def test_token_soup_never_raises_anything_but_diagnostics(source):
    exercise(source)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_never_raises(source):
    exercise(source)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 3000), st.sampled_from(["(", "-", "+", "2^", "--", "(-"]))
def test_deep_nesting_of_any_kind_is_a_diagnostic_or_fine(depth, opener):
    closer = ")" * opener.count("(")
    source = f"A = {opener * depth}1{closer * depth}\n"
    exercise(source)


def test_random_bytes_fuzz_a_fixed_number_of_inputs():
    rng = np.random.default_rng(20260412)
    for _ in range(3000):  # about a second
        size = int(rng.integers(0, 400))
        data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        exercise(data.decode("latin-1"))
        exercise(data.decode("utf-8", errors="replace"))


def test_random_program_lines_fuzz_a_fixed_number_of_inputs():
    rng = np.random.default_rng(7)
    words = np.array(VOCABULARY, dtype=object)
    for _ in range(3000):  # about a second
        tokens = words[rng.integers(0, len(words), int(rng.integers(1, 80)))]
        exercise(" ".join(tokens))


def test_valid_random_programs_run_or_fail_with_a_diagnostic():
    # Built to pass check: labels on every line, jumps among them, so runs really happen.
    rng = np.random.default_rng(11)
    statements = ["A = A + 1", "B = A * 3 / (A % 7 + 1)", "IF A > 5 THEN GOTO {l}",
                  "GOSUB {l}", "RETURN", "LOGON 1", "GO A B 0 0", "SPIN A", "VELOCITY A",
                  "C = 2 ^ A", "GET 1", "GOTO {l}", "END"]
    ran = 0
    for _ in range(300):
        n = int(rng.integers(2, 12))
        lines = []
        for i in range(n):
            template = statements[int(rng.integers(0, len(statements)))]
            lines.append(f"{(i + 1) * 10} " + template.format(l=int(rng.integers(1, n + 1)) * 10))
        source = "\n".join(lines) + "\n"
        assert check(source, "f.rob") == []
        exercise(source)
        ran += 1
    assert ran == 300
