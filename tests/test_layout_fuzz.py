"""No layout file or edit line, however malformed, raises anything but LayoutError."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from workbench.errors import LayoutError
from workbench.layout import Layout, apply_edit, dumps, load, parse_layout

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "layouts"
ROOM = (EXAMPLES / "room.json").read_text(encoding="utf-8")


def outcome(text: str) -> Layout | LayoutError:
    """Parse; a Layout must round-trip, an error must carry its problems."""
    try:
        lay = parse_layout(text, "fuzz.json")
    except LayoutError as exc:
        assert str(exc)
        return exc
    text_out = dumps(lay)
    assert parse_layout(text_out) == lay
    text_out.encode("utf-8")  # whatever loads can be saved
    return lay


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=400))
@example(data=b"\xef\xbb\xbf")
@example(data=b"[" * 100000)
@example(data=b'{"items": [' + b"{}," * 100 + b"{}]}")
def test_random_bytes_give_only_layout_errors(data: bytes, tmp_path_factory) -> None:
    path = tmp_path_factory.mktemp("fz") / "x.json"
    path.write_bytes(data)
    try:
        load(path)
    except LayoutError as exc:
        assert str(exc).startswith(str(path))


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_random_text_gives_only_layout_errors(text: str) -> None:
    outcome(text)


_JSONISH = '{}[]:,"0123456789.-eE+ \n\\truefalsnl'
mutation = st.tuples(
    st.sampled_from(["delete", "insert", "replace", "duplicate"]),
    st.integers(0, len(ROOM) - 1),
    st.integers(1, 12),
    st.text(alphabet=_JSONISH, min_size=1, max_size=4),
)


@settings(max_examples=500, deadline=None)
@given(st.lists(mutation, min_size=1, max_size=4))
def test_mutated_example_files_give_a_layout_or_a_layout_error(muts) -> None:
    text = ROOM
    for kind, at, n, s in muts:
        at %= max(1, len(text))
        if kind == "delete":
            text = text[:at] + text[at + n:]
        elif kind == "insert":
            text = text[:at] + s + text[at:]
        elif kind == "replace":
            text = text[:at] + s + text[at + len(s):]
        else:
            text = text[:at] + text[at:at + n] * 2 + text[at + n:]
    outcome(text)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**30, 10**30)
    | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                  max_size=4),
    max_leaves=12,
)
keys = st.sampled_from(["id", "type", "x_cm", "y_cm", "x0_cm", "y0_cm", "x1_cm", "y1_cm",
                        "width_cm", "height_cm", "radius_cm", "points_cm", "text", "name",
                        "theta_deg", "other"])
types = st.sampled_from(["segment", "polyline", "polygon", "rect", "circle", "label", "pose",
                         "blob"])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.dictionaries(keys, json_values | types, max_size=7)
                | json_values, max_size=5), json_values)
def test_structurally_random_items_give_a_layout_or_a_layout_error(items, name) -> None:
    doc = {"format": "workbench-layout", "version": 1, "units": "cm", "name": name,
           "items": items}
    outcome(json.dumps(doc, allow_nan=True))


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list('addremovelabelposemovecircle rect" 0123456789-.e#')
                                         ), max_size=40) | st.text(max_size=40))
def test_random_edit_lines_give_a_layout_or_a_layout_error(line: str) -> None:
    base = parse_layout(ROOM)
    try:
        out = apply_edit(base, line)
    except LayoutError as exc:
        assert str(exc).startswith("col ")
        return
    assert parse_layout(dumps(out)) == out


def test_unpaired_surrogates_are_refused_so_every_layout_can_be_saved() -> None:
    head = '{"format": "workbench-layout", "version": 1, "units": "cm", '
    for tail in ('"name": "\\ud800", "items": []}',
                 '"items": [{"id": 1, "type": "label", "x_cm": 0, "y_cm": 0, "text": "\\udc00"}]}'):
        err = outcome(head + tail)
        assert isinstance(err, LayoutError) and "one line" in str(err)
    try:
        apply_edit(Layout(), 'label 0 0 "\udc80"')
    except LayoutError as exc:
        assert "surrogates" in str(exc)
    else:
        raise AssertionError("a surrogate label was accepted")


def test_seeded_byte_flips_of_the_example() -> None:
    rng = np.random.default_rng(20261212)
    raw = ROOM.encode()
    kinds = {"ok": 0, "error": 0}
    for _ in range(400):
        buf = bytearray(raw)
        for _ in range(int(rng.integers(1, 4))):
            buf[int(rng.integers(len(buf)))] = int(rng.integers(256))
        try:
            parse_layout(bytes(buf).decode("utf-8", errors="replace"))
            kinds["ok"] += 1
        except LayoutError:
            kinds["error"] += 1
    assert kinds["error"] > 0 and sum(kinds.values()) == 400
