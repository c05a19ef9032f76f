"""Expressions: int16 wrap-around, C division, integer power, precedence and associativity."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interpreter import ProgramError, ProgramRuntimeError, parse, wrap16
from tests.interpreter_helpers import final, value

INT16 = st.integers(-32768, 32767)


def test_wrap16_wraps_as_twos_complement():
    assert [wrap16(x) for x in (0, 32767, 32768, -32768, -32769, 65536, 70000)] == [
        0, 32767, -32768, -32768, 32767, 0, 70000 - 65536,
    ]


@pytest.mark.parametrize(
    ("expr", "expected"),
    [
        ("32767 + 1", -32768), ("-32768 - 1", 32767), ("-32768 + -1", 32767),
        ("32767 + 32767", -2), ("0 - -32768", -32768),
        ("256 * 256", 0), ("200 * 200", 40000 - 65536), ("-32768 * -1", -32768),
        ("181 * 181", 32761), ("182 * 182", 33124 - 65536),
        ("7 / 2", 3), ("-7 / 2", -3), ("7 / -2", -3), ("-7 / -2", 3), ("-32768 / -1", -32768),
        ("32767 / 32767", 1), ("-32768 / 32767", -1), ("1 / 32767", 0),
        ("7 % 3", 1), ("-7 % 3", -1), ("7 % -3", 1), ("-7 % -3", -1), ("-32768 % -1", 0),
        ("32767 % 2", 1), ("-32768 % 32767", -1),
        ("2 ^ 14", 16384), ("2 ^ 15", -32768), ("2 ^ 16", 0), ("3 ^ 3", 27), ("(-2) ^ 3", -8),
        ("0 ^ 0", 1), ("5 ^ 0", 1), ("2 ^ -1", 0), ("1 ^ -5", 1), ("(-1) ^ -3", -1),
        ("(-1) ^ -2", 1), ("(-32768) ^ 1", -32768), ("3 ^ 32767", wrap16(pow(3, 32767, 65536))),
        ("-(-32768)", -32768), ("- -5", 5), ("+5", 5), ("-32768", -32768), ("32767", 32767),
    ],
)
def test_operator_at_int16_edges(expr, expected):
    assert value(expr) == expected


@pytest.mark.parametrize(
    ("expr", "expected"),
    [
        ("2 + 3 * 4", 14), ("(2 + 3) * 4", 20), ("10 - 4 - 3", 3), ("100 / 10 / 5", 2),
        ("2 * 3 ^ 2", 18), ("2 ^ 3 ^ 2", 512), ("-3 ^ 2", -9), ("(-3) ^ 2", 9),
        ("7 % 4 * 2", 6), ("7 * 4 % 5", 3), ("1 - -1", 2), ("2 ^ -1 + 1", 1),
        ("-2 * -3", 6), ("8 / 2 * 4", 16), ("2 ^ 2 * 3", 12), ("((((7))))", 7),
    ],
)
def test_precedence_and_associativity(expr, expected):
    assert value(expr) == expected


@pytest.mark.parametrize(
    ("expr", "expected"),
    [("A / -1", -32768), ("A % -1", 0), ("B % -3", 1), ("C % 3", -1), ("C / 2", -3),
     ("A ^ 1", -32768), ("B ^ 2", 49), ("C ^ 3", -343), ("B ^ -1", 0), ("A / 2", -16384),
     ("A - 1", 32767), ("B * C * A", -32768), ("A + B + C", -32768), ("C * 4681", -32767)],
)
def test_variable_with_constant_operands_at_int16_edges(expr, expected):
    assert value(expr, "A = -32768\nB = 7\nC = -7") == expected


def test_variables_in_expressions_wrap_each_use():
    assert value("A * A * A / 2", "A = 100") == wrap16(wrap16(100 * 100 * 100) // 2)
    assert value("A + 1", "A = 32767") == -32768


@pytest.mark.parametrize(
    ("expr", "op_col"),
    [("1 / 0", 3), ("1 % 0", 3), ("A / B", 3), ("0 ^ -1", 3), ("5 % (A - A)", 3),
     ("1 + 8 / B", 7)],
)
def test_division_by_zero_is_a_runtime_error_at_the_operator(expr, op_col):
    with pytest.raises(ProgramRuntimeError) as info:
        final(f"A = 3\nB = 0\n  Z = {expr}\n")
    d = info.value.diagnostic
    assert (d.line, d.col) == (3, 6 + op_col)
    assert "division by zero" in d.message


def test_literal_beyond_int16_is_a_static_error():
    with pytest.raises(ProgramError, match="outside the 16-bit range"):
        parse("A = 32768\n", "t.rob")
    with pytest.raises(ProgramError, match="outside the 16-bit range"):
        parse("A = 99999999999999999999999\n", "t.rob")
    with pytest.raises(ProgramError, match="outside the 16-bit range"):
        parse("A = -32768 ^ 1\n", "t.rob")  # that is -(32768 ^ 1)


def _c_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a < 0) == (b < 0) else -q


def _ref(op: str, a: int, b: int) -> int | None:
    """The C int16 result of ``a op b`` (None for division by zero), wrapping every step."""
    if op == "+":
        return wrap16(a + b)
    if op == "-":
        return wrap16(a - b)
    if op == "*":
        return wrap16(a * b)
    if b == 0 and op in "/%":
        return None
    if op == "/":
        return wrap16(_c_div(a, b))
    if op == "%":
        return wrap16(a - b * _c_div(a, b))
    raise AssertionError(op)


@settings(max_examples=300, deadline=None)
@given(a=INT16, b=INT16, op=st.sampled_from("+-*/%"))
def test_binary_operators_match_c_int16(a, b, op):
    expected = _ref(op, a, b)
    program = f"A = {a}\nB = {b}\nZ = A {op} B\n"
    if expected is None:
        with pytest.raises(ProgramRuntimeError):
            final(program)
    else:
        assert final(program).state.variable("Z") == expected


# A random expression, as text and as its value computed by a direct reference evaluator
# that wraps after every operation (the compiler only wraps where values are used).
_leaf = st.one_of(
    st.integers(0, 32767).map(lambda n: (str(n), n)),
    st.sampled_from("ABCD").map(lambda v: (v, None)),
)
VALUES = {"A": 32767, "B": -32768, "C": 181, "D": -3}


def _combine(children):
    return st.one_of(
        st.tuples(children, st.sampled_from("+-*/%"), children).map(
            lambda t: (f"({t[0][0]} {t[1]} {t[2][0]})", (t[1], t[0], t[2]))
        ),
        children.map(lambda c: (f"-({c[0]})", ("neg", c))),
    )


_tree = st.recursive(_leaf, _combine, max_leaves=12)


def _eval(node) -> int | None:
    text, payload = node
    if isinstance(payload, int):
        return payload
    if payload is None:
        return VALUES[text]
    if payload[0] == "neg":
        inner = _eval(payload[1])
        return None if inner is None else wrap16(-inner)
    op, left, right = payload
    a, b = _eval(left), _eval(right)
    if a is None or b is None:
        return None
    return _ref(op, a, b)


@settings(max_examples=300, deadline=None)
@given(tree=_tree)
def test_random_expressions_match_a_reference_that_wraps_every_step(tree):
    text, _ = tree
    expected = _eval(tree)
    setup = "\n".join(f"{k} = {v}" for k, v in VALUES.items())
    if expected is None:
        with pytest.raises(ProgramRuntimeError, match="division by zero"):
            value(text, setup)
    else:
        assert value(text, setup) == expected
