"""Text for the numpy-only plots: glyph outlines from the font, filled by the winding rule."""

import bpy
import numpy as np
import pytest

from qd_addon.blender import assets
from qd_addon.pipeline import glyphs, raster_text


def test_coverage_is_the_area_inside_each_pixel():
    square = np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 3.5], [1.0, 3.5]])
    cover = raster_text.coverage([square], 6, 5)
    expected = np.zeros((5, 6))
    expected[1:3, 1:4] = 1.0
    expected[3, 1:4] = 0.5
    np.testing.assert_allclose(cover, expected)
    hole = np.array([[2.0, 2.0], [2.0, 3.0], [3.0, 3.0], [3.0, 2.0]])  # wound the other way: a hole
    assert raster_text.coverage([square, hole], 6, 5)[2, 2] == 0.0


@pytest.mark.parametrize("text", ["1", "k", "\u2212", "o", "S", "ik"])
def test_outlines_and_advances_are_blenders(text):
    """The outline's extent, in ems, is that of Blender's own tessellation of the same text in
    the same font (Blender's text size 1 is the em times a factor, measured on "k")."""
    font = bpy.data.fonts.load(assets.path(raster_text.FONT), check_existing=True)
    try:
        scale = glyphs.units_per_em(font, "regular")
        curve = bpy.data.curves.new("text", type="FONT")
        curve.font, curve.body = font, text
        holder = bpy.data.objects.new("text", curve)
        bpy.context.scene.collection.objects.link(holder)
        mesh = bpy.data.meshes.new_from_object(holder.evaluated_get(bpy.context.evaluated_depsgraph_get()))
        blender = np.array([tuple(v.co)[:2] for v in mesh.vertices]) / scale
        bpy.data.objects.remove(holder)
        bpy.data.meshes.remove(mesh)
    finally:
        bpy.data.fonts.remove(font)
    polygons, _ = raster_text.layout(text)
    ours = np.vstack(polygons)
    np.testing.assert_allclose(ours.min(axis=0), blender.min(axis=0), atol=0.005)
    np.testing.assert_allclose(ours.max(axis=0), blender.max(axis=0), atol=0.005)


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
