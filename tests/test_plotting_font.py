"""The bitmap font: every character the reports use has a glyph, and text scales cleanly."""

from __future__ import annotations

import numpy as np
import pytest

from trials.plotting import font
from trials.plotting.raster import Canvas


def test_every_printable_ascii_character_and_the_report_symbols_have_glyphs():
    wanted = [chr(c) for c in range(32, 127)] + list("°σθμΔ±−×")
    missing = [c for c in wanted if not font.has_glyph(c)]
    assert missing == []
    inked = [c for c in wanted if c != " " and not font.text_mask(c).any()]
    assert inked == []


def test_unknown_characters_draw_a_box_not_nothing():
    assert not font.has_glyph("€")
    box = font.text_mask("€")
    assert box[0].all() and box[6].all()  # top and bottom edges of the box


def test_digits_share_one_width_so_numbers_line_up():
    widths = {font.text_width(d) for d in "0123456789"}
    assert widths == {5}
    # four digits advance 6 each, the point its ink plus one; no spacing after the last
    assert font.text_width("12.50") == 4 * 6 + (font.text_width(".") + 1) - 1


def test_descenders_go_below_the_baseline_and_other_letters_do_not():
    assert font.text_mask("g")[font.ASCENT :].any()
    assert not font.text_mask("a")[font.ASCENT :].any()


@pytest.mark.parametrize("size_px", [7.0, 14.0, 21.0])
def test_text_ink_height_is_the_cap_height_in_pixels(size_px):
    canvas = Canvas(120, 60, (1.0, 1.0, 1.0))
    canvas.text("HI", 10, 10, size_px, (0.0, 0.0, 0.0), va="top")
    rows = np.flatnonzero((canvas.img[:, :, 0] < 0.5).any(axis=1))
    assert rows.min() == 10 and rows.max() - rows.min() + 1 == int(size_px)
    scale = int(size_px / 7)
    cols = np.flatnonzero((canvas.img[:, :, 0] < 0.5).any(axis=0))
    assert cols.max() - cols.min() + 1 == font.text_width("HI") * scale


def test_rotated_text_reads_bottom_to_top():
    canvas = Canvas(60, 120, (1.0, 1.0, 1.0))
    canvas.text("L", 20, 60, 14.0, (0.0, 0.0, 0.0), ha="center", va="top", rotate=True)
    ink = canvas.img[:, :, 0] < 0.5
    rows, cols = np.nonzero(ink)
    # "L" turned 90° counter-clockwise: its stem becomes the bottom bar, its foot the right side
    assert rows.max() - rows.min() + 1 == 2 * font.text_width("L")
    assert cols.max() - cols.min() + 1 == 2 * font.ASCENT
    assert ink[rows.max(), cols.min() : cols.max() + 1].all()
    assert ink[rows.min() : rows.max() + 1, cols.max()].all()
    assert not ink[rows.min(), cols.min()]
