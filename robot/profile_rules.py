"""The rules a profile's values are checked by: one function per kind of value (``positive``
and the like: ``None`` when the value holds, else what it must be), the whole-number markers
``int`` (>= 1) and :data:`COUNT` (>= 0), ``bool``, and the checks of one key, one table and one
list of seeds, each raising :class:`robot.errors.ProfileError` that names the key
(``controller.k1: must be in [0, 1), got 1.2``). ``robot.profile`` holds the tables of which
key takes which rule."""

from __future__ import annotations

import math
from typing import Any

from robot.errors import ProfileError


def positive(v: float) -> str | None:
    """A length, period, speed or gain above zero."""
    return None if v > 0 else "must be > 0"


def non_negative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def any_number(_: float) -> str | None:
    return None


def unit_interval(v: float) -> str | None:
    return None if 0 <= v < 1 else "must be in [0, 1)"


def half_angle_deg(v: float) -> str | None:
    return None if 0 <= v < 90 else "must be in [0, 90)"


COUNT = "count"
"""Rule of a whole number >= 0 (``int`` is the rule of one >= 1)."""


def check_field(where: str, key: str, raw: Any, rule: Any) -> Any:
    if rule is bool:
        if not isinstance(raw, bool):
            raise ProfileError(f"{where}.{key}: must be true or false, got {raw!r}")
        return raw
    if rule is int or rule is COUNT:
        least = 1 if rule is int else 0
        if isinstance(raw, bool) or not isinstance(raw, int) or raw < least:
            raise ProfileError(f"{where}.{key}: must be a whole number >= {least}, got {raw!r}")
        return raw
    if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw):
        raise ProfileError(f"{where}.{key}: must be a finite number, got {raw!r}")
    problem = rule(float(raw))
    if problem:
        raise ProfileError(f"{where}.{key}: {problem}, got {raw!r}")
    return float(raw)


def exact_table(where: str, table: dict[str, Any], rules: dict[str, Any]) -> dict[str, Any]:
    """The values of a table that must have exactly the keys of ``rules``, each checked."""
    extra = set(table) - set(rules)
    if extra:
        raise ProfileError(f"{where}.{sorted(extra)[0]}: unknown key")
    values = {}
    for key, rule in rules.items():
        if key not in table:
            raise ProfileError(f"{where}.{key}: missing")
        values[key] = check_field(where, key, table[key], rule)
    return values


def seed_list(where: str, key: str, raw: Any, *, empty: bool) -> list[int]:
    """A list of whole numbers >= 0 (seeds); ``empty``: whether ``[]`` is allowed."""
    if (not isinstance(raw, list) or (not raw and not empty)
            or any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in raw)):
        raise ProfileError(f"{where}.{key}: must be a list of whole numbers >= 0, got {raw!r}")
    return raw
