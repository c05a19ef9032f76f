"""Layout files: the v1 format, validation with places, round trips, atomic saves."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.errors import LayoutError
from workbench.layout import (
    Circle,
    Label,
    Layout,
    NamedPose,
    Polygon,
    Polyline,
    Rect,
    Segment,
    dumps,
    load,
    parse_layout,
    save,
)
from workbench.layout.model import check_item

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "layouts"


def doc(*items: str, extra: str = "") -> str:
    body = ",\n".join(f"    {it}" for it in items)
    return ('{\n  "format": "workbench-layout",\n  "version": 1,\n  "units": "cm",\n'
            f'  "name": "t",{extra}\n  "items": [\n{body}\n  ]\n}}\n')


def problems(text: str) -> list:
    with pytest.raises(LayoutError) as info:
        parse_layout(text, "f.json")
    return info.value.problems


def test_every_item_kind_loads_with_its_values() -> None:
    text = doc(
        '{"id": 1, "type": "segment", "x0_cm": 0, "y0_cm": 0, "x1_cm": 100, "y1_cm": 0}',
        '{"id": 2, "type": "polyline", "points_cm": [[0, 0], [10, 0], [10, 10]]}',
        '{"id": 3, "type": "polygon", "points_cm": [[0, 0], [10, 0], [0, 10]]}',
        '{"id": 4, "type": "rect", "x_cm": 1, "y_cm": 2, "width_cm": 3, "height_cm": 4}',
        '{"id": 5, "type": "circle", "x_cm": 5, "y_cm": 6, "radius_cm": 7.5}',
        '{"id": 6, "type": "label", "x_cm": 1, "y_cm": 1, "text": "door"}',
        '{"id": 7, "type": "pose", "name": "dock", "x_cm": 50, "y_cm": 50, "theta_deg": 90}',
    )
    lay = parse_layout(text)
    assert lay.name == "t"
    assert lay.items == (
        Segment(1, 0, 0, 100, 0),
        Polyline(2, ((0, 0), (10, 0), (10, 10))),
        Polygon(3, ((0, 0), (10, 0), (0, 10))),
        Rect(4, 1, 2, 3, 4),
        Circle(5, 5, 6, 7.5),
        Label(6, 1, 1, "door"),
        NamedPose(7, "dock", 50, 50, 90),
    )
    assert lay.pose("dock").theta_deg == 90
    assert lay.bounds() == (-2.5, -1.5, 100, 50)  # circle 5,6 r 7.5; pose at 50,50


def test_bad_value_is_reported_with_line_column_and_json_path() -> None:
    text = doc(
        '{"id": 1, "type": "circle", "x_cm": 0, "y_cm": 0, "radius_cm": 10}',
        '{"id": 2, "type": "circle", "x_cm": 0, "y_cm": 0, "radius_cm": -5}',
    )
    (p,) = problems(text)
    assert p.path == "items[1].radius_cm"
    line = text.splitlines()[p.line - 1]
    assert line[p.col - 1:].startswith("-5")
    with pytest.raises(LayoutError, match=r"f\.json:8:\d+: items\[1\]\.radius_cm: must be > 0"):
        parse_layout(text, "f.json")


def test_all_problems_are_reported_at_once_in_file_order() -> None:
    text = doc(
        '{"id": 1, "type": "circle", "x_cm": "a", "y_cm": 0, "radius_cm": 0}',
        '{"id": 1, "type": "rect", "x_cm": 0, "y_cm": 0, "width_cm": 1}',
        '{"id": 3, "type": "blob"}',
        '{"id": 4, "type": "polygon", "points_cm": [[0, 0], [1, "x"], [2]]}',
        '{"id": 5, "type": "segment", "x0_cm": 0, "y0_cm": 0, "x1_cm": 1, "y1_cm": 1, "c": 3}',
        '{"id": 0, "type": "label", "x_cm": 0, "y_cm": 0, "text": ""}',
        extra=' "colour": "red",',
    )
    found = problems(text)
    paths = [p.path for p in found]
    assert paths == [
        "colour",
        "items[0].x_cm",
        "items[1]",
        "items[2].type",
        "items[3].points_cm[1][1]",
        "items[3].points_cm[2]",
        "items[4].c",
        "items[5].id",
    ]
    assert [(p.line, p.col) for p in found] == sorted((p.line, p.col) for p in found)
    assert "missing key 'height_cm'" in found[2].message
    with pytest.raises(LayoutError) as info:
        parse_layout(text, "f.json")
    assert str(info.value).startswith("f.json: 8 problems in the layout:")
    assert str(info.value).count("\n") == 8


def test_semantic_problems_of_a_valid_item_shape_are_each_reported() -> None:
    text = doc(
        '{"id": 1, "type": "rect", "x_cm": 0, "y_cm": 0, "width_cm": 0, "height_cm": -1}',
        '{"id": 2, "type": "polyline", "points_cm": [[0, 0]]}',
        '{"id": 3, "type": "pose", "name": "9 lives", "x_cm": 0, "y_cm": 0, "theta_deg": 720}',
        '{"id": 3, "type": "circle", "x_cm": 1e9, "y_cm": 0, "radius_cm": 1}',
    )
    paths = [p.path for p in problems(text)]
    assert paths == ["items[0].width_cm", "items[0].height_cm", "items[1].points_cm",
                     "items[2].name", "items[2].theta_deg", "items[3].x_cm"]


def test_duplicate_ids_and_pose_names_are_refused() -> None:
    text = doc(
        '{"id": 1, "type": "pose", "name": "dock", "x_cm": 0, "y_cm": 0, "theta_deg": 0}',
        '{"id": 1, "type": "circle", "x_cm": 0, "y_cm": 0, "radius_cm": 1}',
        '{"id": 2, "type": "pose", "name": "dock", "x_cm": 1, "y_cm": 0, "theta_deg": 0}',
    )
    found = problems(text)
    assert [p.path for p in found] == ["items[1].id", "items[2].name"]
    assert "already used by items[0]" in found[0].message


def test_header_is_checked() -> None:
    text = '{"format": "other", "version": 2, "units": "mm", "items": {}}'
    found = problems(text)
    assert [p.path for p in found] == ["format", "version", "units", "items"]
    assert "newer" in found[1].message
    assert [p.message for p in problems('{"items": []}')] == [
        "missing key 'format'", "missing key 'version'", "missing key 'units'"]
    assert problems("[1, 2]")[0].message.startswith("a layout must be a JSON object")


def test_json_syntax_error_gives_line_and_column() -> None:
    text = '{\n  "format": "workbench-layout",\n  "items": [1,, 2]\n}'
    (p,) = problems(text)
    assert (p.line, p.col) == (3, 15)
    assert p.message.startswith("bad JSON")


def test_duplicate_keys_and_deep_nesting_are_syntax_errors() -> None:
    assert "duplicate key" in problems('{"a": 1, "a": 2}')[0].message
    assert "nested deeper" in problems("[" * 5000 + "]" * 5000)[0].message
    assert "number longer" in problems("[" + "9" * 5000 + "]")[0].message


def test_canonical_text_round_trips_and_is_stable() -> None:
    lay = load(EXAMPLES / "room.json")
    text = dumps(lay)
    assert parse_layout(text) == lay
    assert dumps(parse_layout(text)) == text
    assert json.loads(text)["version"] == 1


@pytest.mark.parametrize("name", ["room.json", "corridor.json"])
def test_example_layouts_load_and_are_saved_canonically(name: str) -> None:
    path = EXAMPLES / name
    lay = load(path)
    assert path.read_text(encoding="utf-8") == dumps(lay)
    assert len(lay.poses) >= 2


coord = st.floats(-1e5, 1e5, allow_nan=False)
size = st.floats(0.01, 1e4, allow_nan=False)
point = st.tuples(coord, coord)
text_st = st.text(st.characters(min_codepoint=32, exclude_categories=("Cs",)), min_size=1,
                  max_size=30).filter(str.strip)
item_st = st.one_of(
    st.builds(Segment, st.just(0), coord, coord, coord, coord),
    st.builds(Polyline, st.just(0), st.lists(point, min_size=2, max_size=6).map(tuple)),
    st.builds(Polygon, st.just(0), st.lists(point, min_size=3, max_size=6).map(tuple)),
    st.builds(Rect, st.just(0), coord, coord, size, size),
    st.builds(Circle, st.just(0), coord, coord, size),
    st.builds(Label, st.just(0), coord, coord, text_st),
    st.builds(NamedPose, st.just(0), st.from_regex(r"[a-z_][a-z0-9_]{0,8}", fullmatch=True),
              coord, coord, st.floats(-360, 360)),
)


@st.composite
def layouts(draw: st.DrawFn) -> Layout:
    items = draw(st.lists(item_st, max_size=8))
    out, names = [], set()
    for i, it in enumerate(items, 1):
        if isinstance(it, NamedPose):
            if it.name in names:
                continue
            names.add(it.name)
        item = type(it)(i, *list(vars(it).values())[1:])
        if check_item(item):  # a zero-length wall, say: not a layout
            continue
        out.append(item)
    return Layout(name=draw(st.text(st.characters(min_codepoint=32, exclude_categories=("Cs",)),
                                    max_size=20)), items=tuple(out))


@settings(max_examples=150, deadline=None)
@given(lay=layouts())
def test_load_save_load_gives_the_same_layout(lay: Layout, tmp_path_factory) -> None:
    path = tmp_path_factory.mktemp("rt") / "x.json"
    save(lay, path)
    again = load(path)
    assert again == lay
    save(again, path)
    assert load(path) == lay


def test_save_replaces_through_a_temp_file_in_the_same_folder(tmp_path: Path,
                                                              monkeypatch) -> None:
    path = tmp_path / "room.json"
    save(Layout(name="a"), path)
    seen = []
    real = os.replace

    def spy(src, dst):  # type: ignore[no-untyped-def]
        seen.append((Path(src), Path(dst)))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    save(Layout(name="b"), path)
    (src, dst), = seen
    assert src.parent == dst.parent == tmp_path and dst == path and src != path
    assert load(path).name == "b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.json"]


def test_a_failed_save_leaves_the_old_file_whole_and_no_temp(tmp_path: Path,
                                                             monkeypatch) -> None:
    path = tmp_path / "room.json"
    save(Layout(name="old"), path)
    before = path.read_bytes()

    def broken(fd: int) -> None:
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "fsync", broken)
    with pytest.raises(LayoutError, match="cannot write"):
        save(Layout(name="new"), path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.json"]


def test_missing_directory_and_binary_files_are_layout_errors(tmp_path: Path) -> None:
    with pytest.raises(LayoutError, match="no such layout file"):
        load(tmp_path / "nope.json")
    with pytest.raises(LayoutError, match="is a directory"):
        load(tmp_path)
    bad = tmp_path / "bin.json"
    bad.write_bytes(b'{"a": "\xff\xfe"}')
    with pytest.raises(LayoutError, match="not UTF-8"):
        load(bad)
    with pytest.raises(LayoutError, match="cannot write"):
        save(Layout(), tmp_path / "no" / "such" / "dir.json")


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + dumps(Layout(name="x")).encode())
    assert load(path).name == "x"


def test_layouts_over_the_stated_limits_are_refused_with_the_limit(tmp_path) -> None:
    import json

    from workbench.errors import LayoutError
    from workbench.layout import load
    from workbench.layout.model import MAX_ITEMS, MAX_POINTS, MAX_WALLS

    def doc(items: list[dict]) -> str:
        return json.dumps({"format": "workbench-layout", "version": 1, "units": "cm",
                           "name": "x", "items": items})

    cases = {
        "items": ([{"id": i + 1, "type": "circle", "x_cm": i, "y_cm": 0, "radius_cm": 1}
                   for i in range(MAX_ITEMS + 1)], f"a layout holds at most {MAX_ITEMS}"),
        "points": ([{"id": 1, "type": "polygon",
                     "points_cm": [[i, i % 2] for i in range(MAX_POINTS + 1)]}],
                   f"at most {MAX_POINTS} points, got {MAX_POINTS + 1}"),
        "walls": ([{"id": k + 1, "type": "polyline",
                    "points_cm": [[i, k] for i in range(MAX_POINTS)]} for k in range(5)],
                  f"wall segments in all; a layout holds at most {MAX_WALLS}"),
    }
    for name, (items, expected) in cases.items():
        path = tmp_path / f"{name}.json"
        path.write_text(doc(items))
        with pytest.raises(LayoutError) as caught:
            load(path)
        assert expected in str(caught.value) and str(caught.value).startswith(str(path))
    huge = tmp_path / "huge.json"
    huge.write_text(doc([]) + " " * (1024 * 1024))
    with pytest.raises(LayoutError, match="larger than 1 MB, too large for a layout file"):
        load(huge)


def test_an_edit_that_would_break_a_limit_is_refused_and_the_layout_kept() -> None:
    from workbench.errors import LayoutError
    from workbench.layout import Layout, apply_edit
    from workbench.layout.model import MAX_POINTS, Circle

    full = Layout("x", tuple(Circle(i + 1, float(i), 0.0, 1.0) for i in range(1000)))
    with pytest.raises(LayoutError, match="1001 items; a layout holds at most 1000"):
        apply_edit(full, "add circle 5 5 1")
    points = " ".join(f"{i} {i % 2}" for i in range(MAX_POINTS + 1))
    with pytest.raises(LayoutError, match=f"at most {MAX_POINTS} points"):
        apply_edit(Layout("x"), f"add polygon {points}")
