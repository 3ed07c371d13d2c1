"""The viewport's readout: typeset glyphs in fonts that survive a file load, placed clear of the
header, toolbar and sidebar, i, j and k in colours that read on the viewport's background."""

import blf
import bpy
import numpy as np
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


def linear_luminance(rgb):
    """WCAG 2's relative luminance of a colour given in linear light."""
    return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]


@pytest.mark.parametrize("luminance", [relative_luminance, linear_luminance])
def test_i_j_k_and_the_text_read_at_4_5_to_1_on_the_opaque_backdrop(luminance):
    """At least 4.5:1 (WCAG's text contrast) against the backdrop, which is opaque, so the same on
    any background (a light sphere, a white world), whether the viewport takes the colours as
    sRGB or, as Blender's does, as linear light; the axes' hues kept."""
    assert overlay.BACKDROP[3] == 1.0
    back = luminance(overlay.BACKDROP)
    for name, colour in {**overlay.IMAGINARY, "text": overlay.TEXT}.items():
        assert (luminance(colour) + 0.05) / (back + 0.05) >= 4.5, name
    for name, colour in overlay.IMAGINARY.items():
        assert max(range(3), key=lambda n: colour[n]) == "ijk".index(name)


def rig_box(belt, view, size):
    """The pixel box (x0, y0, x1, y1) of the demonstrator's vertices as they are (stand, belt, tag)."""
    from tests.addon.test_placement import pixels_from, world_points

    pixels, _ = pixels_from(view, world_points(belt.parent), size=size)
    return (*pixels.min(axis=0), *pixels.max(axis=0))


def readouts(context, belt, states):
    from tests.addon.helpers import UI_SCALE

    for w in states:
        belt.qd.w = w
        bpy.context.view_layer.update()  # evaluated, as before the viewport draws
        yield overlay.readout_of(belt, context.area, context.region, context.region_data, UI_SCALE)


def added_in_viewport():
    from qd_addon.ui import operators
    from tests.addon.helpers import ViewportContext

    context = ViewportContext()
    operators.QD_OT_add_demonstrator.execute(None, context)
    return context, bpy.context.active_object


def test_the_readout_never_covers_its_rig_and_holds_still():
    """In the view Add makes (the real binary's layout), the readout stands above the rig: in no
    state of STATES does its backdrop overlap the rig's vertices, it lies in the clear part of
    the view, and it stays where it is (the panel of a still rig, not a label that jumps)."""
    from tests.addon.test_placement import CLEAR, STATES

    context, belt = added_in_viewport()
    view = context.region_data
    corners = set()
    for readout, w in zip(readouts(context, belt, STATES), STATES):
        belt.qd.w = w
        assert overlay.overlap(readout.backdrop, rig_box(belt, view, view.size)) == 0.0, w
        x0, y0, x1, y1 = readout.backdrop
        assert CLEAR[0] <= x0 and x1 <= CLEAR[2] and CLEAR[1] <= y0 and y1 <= CLEAR[3], w
        corners.add((round(x0, 6), round(y1, 6)))
    assert len(corners) == 1


def test_zoomed_in_the_readout_stands_beside_the_rig_as_it_is():
    """With the view too close for the rig's reach, the readout goes where no vertex of the stand,
    belt or tag is now (in a free corner when the rig spans the view), or, with no such place,
    is not drawn at all rather than over the rig."""
    from tests.addon.test_placement import STATES, pixels_from, world_points

    context, belt = added_in_viewport()
    view = context.region_data
    view.view_distance *= 0.55
    drawn = 0
    for readout, w in zip(readouts(context, belt, STATES), STATES):
        belt.qd.w = w
        pixels, _ = pixels_from(view, world_points(belt.parent), size=view.size)
        if readout is not None:
            drawn += 1
            x0, y0, x1, y1 = readout.backdrop
            assert not np.any((pixels[:, 0] > x0) & (pixels[:, 0] < x1) & (pixels[:, 1] > y0) & (pixels[:, 1] < y1)), w
    assert drawn >= len(STATES) - 2


def test_no_readout_while_the_rig_is_off_screen():
    from mathutils import Quaternion, Vector

    context, belt = added_in_viewport()
    assert next(readouts(context, belt, [(0, 0, 0)])) is not None
    belt.parent.location.x += 40.0  # far to the right of the view
    bpy.context.view_layer.update()
    assert next(readouts(context, belt, [(0, 0, 0)])) is None
    belt.parent.location.x -= 40.0
    bpy.context.view_layer.update()
    view = context.region_data
    view.view_location = view.view_location + Quaternion(view.view_rotation) @ Vector((0, 0, -2 * view.view_distance))
    assert next(readouts(context, belt, [(0, 0, 0)])) is None  # the view moved on past it: behind the eye
