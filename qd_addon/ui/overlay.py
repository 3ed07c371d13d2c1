"""The quaternion readout in the 3D viewport: text drawn beside each demonstrator.

Drawn by the viewport itself (a POST_PIXEL draw handler with blf), so it costs nothing
when frames change; renders carry the same text as the render stamp's note (``stamp``).
"""

import blf
import bpy
from bpy_extras.view3d_utils import location_3d_to_region_2d
from mathutils import Vector

from ..blender import assets, lookup
from ..core.belt import as_belt_state
from ..presentation.readout import readout_text

ANCHOR = Vector((-0.75, 0.62, 0.0))  # in a demonstrator's root frame (the paper's): above, to the left
_state = {"handle": None, "font": 0}


def _monospace_font():
    font = blf.load(assets.path(assets.MONOSPACE_FONT))
    return font if font != -1 else 0  # -1: unreadable; 0 is Blender's default font


def draw():
    context = bpy.context
    region, view = context.region, context.region_data
    if context.scene is None or view is None:
        return
    font, scale = _state["font"], context.preferences.system.ui_scale
    blf.size(font, 13 * scale)
    blf.color(font, 0.95, 0.95, 0.95, 1.0)
    blf.enable(font, blf.SHADOW)
    blf.shadow(font, 3, 0.0, 0.0, 0.0, 0.8)
    for belt in lookup.belts(context.scene):
        if not belt.qd.show_readout or not belt.visible_get():
            continue
        root = belt.parent or belt
        position = location_3d_to_region_2d(region, view, root.matrix_world @ ANCHOR)
        if position is None:
            continue
        for line_number, line in enumerate(readout_text(as_belt_state(belt.qd.w)).split("\n")):
            blf.position(font, position.x, position.y - line_number * 18 * scale, 0)
            blf.draw(font, line)
    blf.disable(font, blf.SHADOW)


def register():
    _state["font"] = _monospace_font()
    _state["handle"] = bpy.types.SpaceView3D.draw_handler_add(draw, (), "WINDOW", "POST_PIXEL")


def unregister():
    if _state["handle"] is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_state["handle"], "WINDOW")
        _state["handle"] = None
