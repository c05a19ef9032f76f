"""A profile written back as TOML: every table ``robot.profile.load_profile`` reads, every key
in its order, each number written so that it reads back as the same float (the profile that
loads from the text equals the one written, tested).

Used where the workbench makes a profile for a person (``workbench calibrate umbmark``); the
file itself goes through the one atomic writer (``robot.files.write_atomic``)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from typing import Any

from robot.profile import RobotProfile

TABLES: tuple[str, ...] = ("geometry", "timing", "motion", "controller", "sonar", "errors",
                           "measurement", "plant", "fit")
"""The tables in the order they are written (``plant`` and ``fit`` only when present)."""


def toml_value(value: Any) -> str:
    """One TOML value: booleans, whole numbers, floats (``repr``, which reads back exactly),
    strings (basic strings; JSON's escapes are TOML's), and lists of those."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        return text if any(c in text for c in ".eE") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


RING_GIVES: dict[str, tuple[str, ...]] = {"geometry": ("sonar_offset_mm",),
                                           "sonar": ("cone_half_angle_deg", "ring")}
"""Keys a profile with a ring of sonars leaves out (the ring's first sonar gives them; the
ring itself is written as ``[[sonar.ring]]`` tables)."""


def _table_lines(header: str, part: Any, leave_out: Sequence[str] = ()) -> list[str]:
    """A blank line, ``header`` and a line per field of the dataclass ``part``."""
    lines = ["", header]
    for f in dataclasses.fields(part):
        if f.name not in leave_out:
            lines.append(f"{f.name} = {toml_value(getattr(part, f.name))}")
    return lines


def profile_toml(profile: RobotProfile, comments: Sequence[str] = ()) -> str:
    """The TOML text of ``profile``, with ``comments`` (one line each) at the top."""
    lines = [f"# {c}".rstrip() for c in comments]
    lines += [f"name = {toml_value(profile.name)}",
              f"description = {toml_value(profile.description)}"]
    ring = profile.sonar.ring
    for table in TABLES:
        part = getattr(profile, table)
        if part is None:
            continue
        leave_out = RING_GIVES.get(table, ()) if ring else ("ring",) if table == "sonar" else ()
        lines += _table_lines(f"[{table}]", part, leave_out)
        if table == "sonar":
            for mount in ring:
                lines += _table_lines("[[sonar.ring]]", mount)
    return "\n".join(lines) + "\n"
