"""Text for the numpy-only plots: glyph outlines from the font, filled by the winding rule."""

import numpy as np
import pytest

from qd_addon import assets
from scripts.qd_pipeline import raster_text
from tests.core.truetype import advances


def test_coverage_is_the_area_inside_each_pixel():
    square = np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 3.5], [1.0, 3.5]])
    cover = raster_text.coverage([square], 6, 5)
    expected = np.zeros((5, 6))
    expected[1:3, 1:4] = 1.0
    expected[3, 1:4] = 0.5
    np.testing.assert_allclose(cover, expected)
    hole = np.array([[2.0, 2.0], [2.0, 3.0], [3.0, 3.0], [3.0, 2.0]])  # wound the other way: a hole
    assert raster_text.coverage([square, hole], 6, 5)[2, 2] == 0.0


def test_the_layout_advances_by_the_fonts_own_widths():
    widths = advances(assets.path(raster_text.FONT), "\u22121 ik=")
    _, width = raster_text.layout("\u22121 ik=")
    assert width == pytest.approx(sum(widths.values()))


def test_glyphs_have_their_shapes():
    """An i is a stem and a dot (two pieces of ink, one above the other); a 1 is taller than it is
    wide; a minus sign a bar; both sides of the o's hole are ink and its middle is not."""
    size = 60
    i, _ = raster_text.text_mask("i", size)
    rows = np.nonzero((i > 0.5).any(axis=1))[0]
    assert np.count_nonzero(np.diff(rows) > 1) == 1  # one gap: the dot above the stem
    one, _ = raster_text.text_mask("1", size)
    ys, xs = np.nonzero(one > 0.5)
    assert np.ptp(ys) > 1.5 * np.ptp(xs)
    minus, _ = raster_text.text_mask("\u2212", size)
    ys, xs = np.nonzero(minus > 0.5)
    assert np.ptp(xs) > 4 * np.ptp(ys)
    o, baseline = raster_text.text_mask("o", size)
    row = o[int(baseline - 0.27 * size)]
    ink = np.nonzero(row > 0.5)[0]
    assert row[(ink[0] + ink[-1]) // 2] < 0.1 and np.count_nonzero(np.diff(ink) > 1) == 1


def test_a_character_the_font_lacks_is_named():
    with pytest.raises(ValueError, match="\u03b3"):
        raster_text.layout("\u03b3(s)")
