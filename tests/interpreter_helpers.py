"""Helpers shared by the interpreter tests (not a test module)."""

from __future__ import annotations

from interpreter import Evaluator, parse
from robot.commands import Command


def commands(source: str, budget: int = 100_000) -> list[tuple[int, Command]]:
    """The whole command stream of a program that ends."""
    return list(Evaluator(parse(source, "t.rob"), statement_budget=budget))


def final(source: str, budget: int = 100_000) -> Evaluator:
    """The evaluator after running ``source`` to its end (its commands are dropped)."""
    ev = Evaluator(parse(source, "t.rob"), statement_budget=budget)
    for _ in ev:
        pass
    return ev


def value(expr: str, setup: str = "") -> int:
    """The int16 value of ``expr`` as the language computes it."""
    return final(f"{setup}\nZ = {expr}\n").state.variable("Z")
