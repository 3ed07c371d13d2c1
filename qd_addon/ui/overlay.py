"""The quaternion readout in the 3D viewport, typeset as in the movies, beside each demonstrator.

Drawn by the viewport itself (a POST_PIXEL draw handler with blf), so it costs nothing when
frames change; renders carry the same state as the render stamp's note (``stamp``). The
glyphs are ``presentation.typeset.readout``'s: bold i, j, k in light tints of the axes'
colours, true minus signs, the exponent raised.

The block stands on an opaque backdrop, so it reads on any background (a light sphere, a
white world): the viewport blends in scene-linear light, and a translucent backdrop over
white would need to be nearly opaque anyway to keep 4.5:1. It is placed where it never
covers its rig: above (or else beside or below) the part of the view that the belt and tag
can reach in any state (``blender.placement.reach_points``), or, where that leaves no room
(a view zoomed in), beside where they are now; always inside the part of the view that no
header, toolbar or sidebar covers, and not at all when the rig is off screen.
"""

from dataclasses import dataclass

import blf
import bpy
import gpu
import numpy as np
from gpu_extras.batch import batch_for_shader

from ..blender import assets, lookup, placement
from ..core.belt import as_belt_state
from ..presentation import typeset

EM_PIXELS = 15  # the readout's size at a UI scale of 1
MARGIN = 8  # pixels kept clear of the view's edges, of what covers it and of the rig
PADDING = 0.4  # ems of backdrop around the text
TEXT = (0.95, 0.95, 0.95, 1.0)
# The axes' colours lightened, each at 4.5:1 or more on the backdrop (tests/addon/test_overlay.py
# measures it, whether the viewport takes the colours as scene-linear or as sRGB).
IMAGINARY = {"i": (1.0, 0.56, 0.5, 1.0), "j": (0.55, 0.95, 0.5, 1.0), "k": (0.62, 0.72, 1.0, 1.0)}
BACKDROP = (0.012, 0.012, 0.014, 1.0)  # opaque, near black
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


def overlap(a, b):
    """The area two rectangles (x0, y0, x1, y1) share."""
    return max(0.0, min(a[2], b[2]) - max(a[0], b[0])) * max(0.0, min(a[3], b[3]) - max(a[1], b[1]))


def places(box, size, clear, avoid=(), margin=MARGIN):
    """Where a block of ``size`` may go next to ``box`` (x0, y0, x1, y1), in order: above it
    (flush left), left of it, right of it, below it, then the corners of ``clear``; each moved
    inside ``clear`` and below ``avoid`` (see ``placed``). Rectangles (x0, y0, x1, y1)."""
    width, height = size
    x0, y0, x1, y1 = clear
    anchors = (
        (box[0], box[3] + margin + height),
        (box[0] - margin - width, box[3]),
        (box[2] + margin, box[3]),
        (box[0], box[1] - margin),
        (x0, y1),
        (x1, y1),
        (x0, y0 + height),
        (x1, y0 + height),
    )
    found = []
    for anchor in anchors:
        x, y = placed(anchor, size, clear, avoid, margin)
        found.append((x, y - height, x + width, y))
    return found


def covers(place, rig, margin=MARGIN):
    """Whether a rectangle, widened by ``margin``, covers any of ``rig``: (pixels (n, 2) of the
    belt's vertices, rectangles of the parts drawn whole: the tag, the stand)."""
    pixels, boxes = rig
    x0, y0, x1, y1 = place[0] - margin, place[1] - margin, place[2] + margin, place[3] + margin
    inside = (pixels[:, 0] > x0) & (pixels[:, 0] < x1) & (pixels[:, 1] > y0) & (pixels[:, 1] < y1)
    return bool(np.any(inside)) or any(overlap((x0, y0, x1, y1), box) > 0.0 for box in boxes)


def block_size(ui_scale, glyphs=None):
    """(width, height) in pixels of a readout's backdrop (default: the readout of a state with an
    axis, the longest)."""
    glyphs = typeset.readout((0.0, 0.0, 1.0)) if glyphs is None else glyphs
    em = EM_PIXELS * ui_scale
    width, top, bottom = extent(glyphs)
    return width * em + 2 * PADDING * em, (top - bottom) * em + 2 * PADDING * em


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


FLOATING = ("HUD",)  # regions that float in a corner of the view (the redo panel), cutting off no side


def _covering(area, region, ui_scale):
    """Rectangles over the view that cut off a side of it: the other regions (with region overlap)
    but the floating ones, and the navigation gizmo."""
    covering = [
        (r.x, r.y, r.width, r.height)
        for r in area.regions
        if r != region and r.width > 1 and r.height > 1 and r.type not in FLOATING
    ]
    space = area.spaces.active
    if getattr(space, "show_gizmo", False) and getattr(space, "show_gizmo_navigate", False):
        x0, _, x1, y1 = clear_rectangle((region.x, region.y, region.width, region.height), covering)
        width, height = (ui_scale * size for size in NAVIGATION_GIZMO)
        covering.append((region.x + x1 - width, region.y + y1 - height, width, height))
    return covering


def _floating(area, region):
    """Where the floating regions are (x0, y0, x1, y1 in the region): the redo panel once shown."""
    return [
        (r.x - region.x, r.y - region.y, r.x - region.x + r.width, r.y - region.y + r.height)
        for r in area.regions
        if r.type in FLOATING and r.width > 1 and r.height > 1
    ]


def top_band(area, region, ui_scale):
    """The pixels at the top of the view that the readout takes, with the text info above it
    when the view shows it: what a view framed for a demonstrator leaves free above it."""
    clear = clear_rectangle((region.x, region.y, region.width, region.height), _covering(area, region, ui_scale))
    info = sum(y1 - y0 for _, y0, _, y1 in _info_text(area, clear, ui_scale))
    return info + block_size(ui_scale)[1] + 2 * MARGIN


def _info_text(area, clear, ui_scale):
    """Where the viewport writes its text info (x0, y0, x1, y1 in the region), if it does."""
    overlay = getattr(area.spaces.active, "overlay", None)
    if overlay is None or not getattr(overlay, "show_overlays", True) or not getattr(overlay, "show_text", False):
        return []
    width, height = (ui_scale * size for size in (STATISTICS if getattr(overlay, "show_stats", False) else INFO_TEXT))
    x0, _, _, y1 = clear
    return [(x0, y1 - height, x0 + width, y1)]


def projected(region, view, points):
    """The pixels (n, 2) in ``region`` of world ``points`` (n, 3), and which lie in front of the eye."""
    matrix = np.array(view.perspective_matrix, dtype=float)
    clip = np.asarray(points, dtype=float) @ matrix[:3, :3].T + matrix[:3, 3]
    depth = np.asarray(points, dtype=float) @ matrix[3, :3] + matrix[3, 3]
    front = depth > 1e-6
    ndc = clip[:, :2] / np.where(front, depth, 1.0)[:, None]
    return (ndc + 1.0) * 0.5 * np.array([region.width, region.height], dtype=float), front


def screen_box(region, view, points):
    """(x0, y0, x1, y1) in the region's pixels around world ``points``; None if any lies behind
    the eye (the box would be unbounded) or there are none."""
    pixels, front = projected(region, view, points)
    if not len(pixels) or not front.all():
        return None
    return (*pixels.min(axis=0), *pixels.max(axis=0))


def rig_now(belt, region, view):
    """Where a demonstrator is now in the region, for ``covers``: (pixels of every vertex of its
    belt, boxes of its tag and stand), only what lies in front of the eye; None if nothing does."""
    pixels, front = projected(region, view, placement.mesh_points(belt))
    boxes = []
    for part in (belt.parent, lookup.tag_of(belt)):
        corners, in_front = projected(region, view, placement.box_corners(part)) if part else (None, ())
        if np.all(in_front) and len(in_front):
            boxes.append((*corners.min(axis=0), *corners.max(axis=0)))
        elif np.any(in_front):  # partly behind the eye: its box is unbounded
            boxes.append((-np.inf, -np.inf, np.inf, np.inf))
    pixels = pixels[front]
    if not len(pixels) and not boxes:
        return None
    return pixels, boxes


@dataclass(frozen=True)
class Readout:
    """A readout as the overlay draws it: the glyphs, the em in pixels, its backdrop (x0, y0, x1,
    y1 in the region's pixels) and the first line's baseline (x, y)."""

    glyphs: tuple
    em: float
    backdrop: tuple
    origin: tuple


def readout_of(belt, area, region, view, ui_scale):
    """Where and how the overlay draws the belt's readout in a viewport's region, or None when
    the rig is off screen or covers every place it could go (see the module's docstring)."""
    clear = clear_rectangle((region.x, region.y, region.width, region.height), _covering(area, region, ui_scale))
    now = rig_now(belt, region, view)
    if now is None or not covers(clear, now, margin=0.0):  # nothing of it in front of the eye, in the view
        return None
    em = EM_PIXELS * ui_scale
    glyphs = typeset.readout(as_belt_state(belt.qd.w), angles=belt.qd.readout_angles)
    size, top, pad = block_size(ui_scale, glyphs), extent(glyphs)[1], PADDING * em
    avoid = _info_text(area, clear, ui_scale)
    floating = _floating(area, region)
    free = lambda place: not any(overlap(place, other) > 0.0 for other in floating)  # noqa: E731
    reach = screen_box(region, view, placement.reach_points(belt))
    if reach is not None:  # the same place whatever the state, clear of wherever the rig goes
        held = next((p for p in places(reach, size, clear, avoid)[:4] if overlap(p, reach) <= 0.0 and free(p)), None)
        if held is not None and not covers(held, now):
            return Readout(glyphs, em, held, (held[0] + pad, held[3] - pad - top * em))
    pixels, boxes = now
    extremes = np.concatenate([pixels.reshape(-1, 2), np.array(boxes).reshape(-1, 2)])
    box = (*extremes.min(axis=0), *extremes.max(axis=0))
    place = next((p for p in places(box, size, clear, avoid) if not covers(p, now) and free(p)), None)
    return None if place is None else Readout(glyphs, em, place, (place[0] + pad, place[3] - pad - top * em))


def draw():
    context = bpy.context
    region, view, area = context.region, context.region_data, context.area
    if context.scene is None or view is None or area is None:
        return
    ui_scale = context.preferences.system.ui_scale
    for belt in lookup.belts(context.scene):
        if not belt.qd.show_readout or not belt.visible_get():
            continue
        readout = readout_of(belt, area, region, view, ui_scale)
        if readout is not None:
            _draw_backdrop(readout.backdrop)
            _draw_glyphs(readout.glyphs, *readout.origin, readout.em)


def _draw_backdrop(box):
    x0, y0, x1, y1 = box
    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    batch = batch_for_shader(shader, "TRIS", {"pos": [(x0, y0), (x1, y0), (x1, y1), (x0, y0), (x1, y1), (x0, y1)]})
    gpu.state.blend_set("ALPHA")
    shader.bind()
    shader.uniform_float("color", BACKDROP)
    batch.draw(shader)
    gpu.state.blend_set("NONE")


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
