"""The quaternion readout in the 3D viewport, typeset as in the movies, beside each demonstrator.

Drawn by the viewport itself (a POST_PIXEL draw handler with blf), so it costs nothing when
frames change; renders carry the same state as the render stamp's note (``stamp``). The
glyphs are ``presentation.typeset.readout``'s: bold i, j, k in light tints of the axes'
colours, true minus signs, the exponent raised. The block hangs from a point above each
demonstrator, moved inside the part of the view that no header, toolbar or sidebar covers.
"""

import blf
import bpy
from bpy_extras.view3d_utils import location_3d_to_region_2d
from mathutils import Vector

from ..blender import assets, lookup
from ..core.belt import as_belt_state
from ..presentation import typeset

ANCHOR = Vector((-0.75, 0.62, 0.0))  # in a demonstrator's root frame (the paper's): above, to the left
EM_PIXELS = 15  # the readout's size at a UI scale of 1
MARGIN = 8  # pixels kept clear of the view's edges and of what covers it
TEXT = (0.95, 0.95, 0.95, 1.0)
# The axes' colours lightened until each reads at 4.5:1 or more on the default theme's viewport
# background (tests/addon/test_overlay.py measures it); the shadow behind the text adds to it.
IMAGINARY = {"i": (1.0, 0.56, 0.5, 1.0), "j": (0.55, 0.95, 0.5, 1.0), "k": (0.62, 0.72, 1.0, 1.0)}
_fonts = {}
_state = {"handle": None}


def _font(style):
    """The blf id of a typeset style's font, loaded again whenever Blender has dropped it (it
    unloads add-ons' fonts when a file is opened or File > New resets the session)."""
    font = _fonts.get(style)
    if font is None or blf.dimensions(font, "q")[0] <= 0:
        font = blf.load(assets.path(f"fonts/{typeset.FONTS[style]}"))
        _fonts[style] = font if font != -1 else 0  # -1: unreadable; 0 is Blender's default font
    return _fonts[style]


def clear_rectangle(window, covering):
    """(x0, y0, x1, y1) of ``window`` (a rectangle (x, y, width, height) in screen pixels) that
    none of the ``covering`` rectangles overlaps: each one that overlaps it (with region overlap
    the header, the toolbar and the sidebar lie over the viewport) cuts off the side it is on."""
    x, y, width, height = window
    x0, y0, x1, y1 = 0.0, 0.0, float(width), float(height)
    for cx, cy, cw, ch in covering:
        left, right = max(cx, x) - x, min(cx + cw, x + width) - x
        bottom, top = max(cy, y) - y, min(cy + ch, y + height) - y
        if right <= left or top <= bottom:
            continue
        if right - left >= 0.5 * width:  # a header or a footer: across the view
            if (bottom + top) > height:
                y1 = min(y1, bottom)
            else:
                y0 = max(y0, top)
        elif (left + right) > width:
            x1 = min(x1, left)
        else:
            x0 = max(x0, right)
    return x0, y0, x1, y1


def placed(anchor, size, clear, avoid=(), margin=MARGIN):
    """The top-left corner of a block of ``size`` (width, height) hung from ``anchor``, moved
    inside ``clear`` (x0, y0, x1, y1) by ``margin``, and below each rectangle of ``avoid`` (x0, y0,
    x1, y1) that it would cover; where it does not fit, its top-left is kept."""
    x0, y0, x1, y1 = clear
    width, height = size
    x = max(min(max(anchor[0], x0 + margin), x1 - margin - width), x0 + margin)
    y = min(max(min(anchor[1], y1 - margin), y0 + margin + height), y1 - margin)
    for a0, b0, a1, b1 in avoid:
        if x < a1 and a0 < x + width and y - height < b1 and b0 < y:
            y = b0 - margin
    return x, y


def extent(glyphs):
    """(width, top, bottom) of placed glyphs in ems, from the first baseline (top above it)."""
    width = typeset.width(glyphs)
    top = max(glyph.y + 0.76 * glyph.scale for glyph in glyphs)
    bottom = min(glyph.y - 0.24 * glyph.scale for glyph in glyphs)
    return width, top, bottom


def colour_of(glyph):
    return IMAGINARY[glyph.character] if glyph.style == "bold" and glyph.character in IMAGINARY else TEXT


NAVIGATION_GIZMO = 80, 250  # pixels at a UI scale of 1: the axes gizmo and the buttons below it
INFO_TEXT = 330, 64  # the view's name and the active object's, at the top left (Overlays > Text Info)
STATISTICS = 330, 200  # with Overlays > Statistics below it


def _covering(area, region, ui_scale):
    """Rectangles over the view: the other regions (with region overlap), the navigation gizmo."""
    covering = [(r.x, r.y, r.width, r.height) for r in area.regions if r != region and r.width > 1 and r.height > 1]
    space = area.spaces.active
    if getattr(space, "show_gizmo", False) and getattr(space, "show_gizmo_navigate", False):
        x0, _, x1, y1 = clear_rectangle((region.x, region.y, region.width, region.height), covering)
        width, height = (ui_scale * size for size in NAVIGATION_GIZMO)
        covering.append((region.x + x1 - width, region.y + y1 - height, width, height))
    return covering


def _info_text(area, clear, ui_scale):
    """Where the viewport writes its text info (x0, y0, x1, y1 in the region), if it does."""
    overlay = getattr(area.spaces.active, "overlay", None)
    if overlay is None or not getattr(overlay, "show_overlays", True) or not getattr(overlay, "show_text", False):
        return []
    width, height = (ui_scale * size for size in (STATISTICS if getattr(overlay, "show_stats", False) else INFO_TEXT))
    x0, _, _, y1 = clear
    return [(x0, y1 - height, x0 + width, y1)]


def draw():
    context = bpy.context
    region, view, area = context.region, context.region_data, context.area
    if context.scene is None or view is None or area is None:
        return
    ui_scale = context.preferences.system.ui_scale
    em = EM_PIXELS * ui_scale
    clear = clear_rectangle((region.x, region.y, region.width, region.height), _covering(area, region, ui_scale))
    avoid = _info_text(area, clear, ui_scale)
    for belt in lookup.belts(context.scene):
        if not belt.qd.show_readout or not belt.visible_get():
            continue
        root = belt.parent or belt
        anchor = location_3d_to_region_2d(region, view, root.matrix_world @ ANCHOR)
        if anchor is None:
            continue
        glyphs = typeset.readout(as_belt_state(belt.qd.w), angles=belt.qd.readout_angles)
        width, top, bottom = extent(glyphs)
        left, top_edge = placed(anchor, (width * em, (top - bottom) * em), clear, avoid)
        _draw_glyphs(glyphs, left, top_edge - top * em, em)


def _draw_glyphs(glyphs, x, baseline, em):
    for glyph in glyphs:
        if glyph.character == " ":
            continue
        font = _font(glyph.style)
        blf.size(font, em * glyph.scale)
        blf.color(font, *colour_of(glyph))
        blf.enable(font, blf.SHADOW)
        blf.shadow(font, 3, 0.0, 0.0, 0.0, 0.8)
        blf.position(font, x + glyph.x * em, baseline + glyph.y * em, 0)
        blf.draw(font, glyph.character)
        blf.disable(font, blf.SHADOW)


def register():
    _fonts.clear()
    _state["handle"] = bpy.types.SpaceView3D.draw_handler_add(draw, (), "WINDOW", "POST_PIXEL")


def unregister():
    if _state["handle"] is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_state["handle"], "WINDOW")
        _state["handle"] = None
