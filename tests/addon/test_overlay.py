"""The viewport's readout: typeset glyphs in fonts that survive a file load, placed clear of the
header, toolbar and sidebar, i, j and k in colours that read on the viewport's background."""

import blf
import bpy
import pytest

from qd_addon.presentation import typeset
from qd_addon.ui import overlay


def relative_luminance(rgb):
    """WCAG 2's relative luminance of an sRGB colour (components 0..1)."""
    linear = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb[:3]]
    return 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2]


def contrast(a, b):
    high, low = sorted((relative_luminance(a), relative_luminance(b)), reverse=True)
    return (high + 0.05) / (low + 0.05)


def test_the_fonts_are_loaded_again_after_a_file_load():
    """Blender drops an add-on's fonts when a file is read (File > New here): the readout's
    font is found again, not drawn with a dead id."""
    for style in ("regular", "bold"):
        font = overlay._font(style)
        blf.size(font, 15)
        assert blf.dimensions(font, "q")[0] > 0
    bpy.ops.wm.read_homefile(use_empty=True)
    assert blf.dimensions(overlay._fonts["regular"], "q")[0] == 0  # what Blender did
    for style in ("regular", "bold"):
        font = overlay._font(style)
        blf.size(font, 15)
        assert blf.dimensions(font, "q")[0] > 0


def test_the_clear_part_of_the_view_leaves_out_header_toolbar_and_sidebar():
    window = (100, 50, 1000, 600)  # x, y, width, height in screen pixels
    header, tools, sidebar = (100, 624, 1000, 26), (100, 50, 40, 574), (860, 50, 240, 574)
    elsewhere = (100, 700, 1000, 20)  # not over the view
    assert overlay.clear_rectangle(window, [header, tools, sidebar, elsewhere]) == (40, 0, 760, 574)
    assert overlay.clear_rectangle(window, []) == (0, 0, 1000, 600)


def test_a_readout_is_moved_inside_the_clear_part_only_as_far_as_needed():
    clear, size = (40, 0, 760, 574), (300, 40)
    assert overlay.placed((200, 300), size, clear) == (200, 300)  # already inside
    x, y = overlay.placed((700, 590), size, clear)  # under the sidebar and the header
    assert x + size[0] <= 760 - overlay.MARGIN and y <= 574 - overlay.MARGIN
    x, y = overlay.placed((-50, 10), size, clear)  # left of the toolbar and below the view
    assert x >= 40 + overlay.MARGIN and y - size[1] >= overlay.MARGIN


def test_a_readout_moves_below_the_views_text_info():
    clear, size, info = (0, 0, 1000, 600), (300, 40), (0, 536, 330, 600)
    x, y = overlay.placed((100, 590), size, clear, [info])
    assert y <= 536 - overlay.MARGIN and x == 100
    assert overlay.placed((500, 590), size, clear, [info]) == (500, 590)  # beside it: kept


def test_the_readout_is_the_movies_typeset_readout():
    glyphs = typeset.readout((0.0, 0.0, 1.2))
    width, top, bottom = overlay.extent(glyphs)
    assert width == pytest.approx(typeset.width(glyphs)) and top > 0 > bottom
    bold = [g for g in glyphs if g.style == "bold"]
    assert {g.character for g in bold} == {"i", "j", "k"}
    assert all(overlay.colour_of(g) == overlay.IMAGINARY[g.character] for g in bold)
    assert typeset.MINUS in "".join(g.character for g in typeset.readout((0.0, 0.0, -1.2)))


def test_i_j_k_read_on_the_default_themes_viewport_background():
    """At least 4.5:1 (WCAG's text contrast) against the background Blender's own default theme
    gives the 3D viewport, and the axes' hues kept (red, green, blue the largest component)."""
    background = tuple(bpy.context.preferences.themes[0].view_3d.space.gradients.high_gradient)
    for name, colour in overlay.IMAGINARY.items():
        assert contrast(colour, background) >= 4.5, name
        assert max(range(3), key=lambda n: colour[n]) == "ijk".index(name)
    assert contrast(overlay.TEXT, background) >= 4.5
