"""The legend of ``--show-frame`` (figure 8): which arrow is which, in the frame's top left corner.

Three lines, "t  tangent", "b  binormal", "n  normal", each in the colour of its arrows (the
axis it starts as at the fixed end: t0 = k, b0 = i, n0 = j, section 4.2), darkened as the
captions' imaginaries are so that it reads on the backdrop. Each line is a mesh (the font's
outlines, made once), hung from the camera like the captions, so a baked file needs no font.
"""

import bpy

from ..blender import assets, belt_frame, materials
from . import glyphs, viewpoint

NAMES = {"t": "tangent", "b": "binormal", "n": "normal"}
FONT = "fonts/DejaVuSans.ttf"  # subset to the glyph set: printable ASCII in the regular style


def add(scene, camera, x=0.03, top=0.92, height=0.042, spacing=1.3):
    """The legend's lines pinned to the camera's view from (x, top) of the frame down, each
    ``height`` of the frame's height an em and ``spacing`` ems apart; the line objects."""
    font = bpy.data.fonts.load(assets.path(FONT), check_existing=True)
    em = glyphs.units_per_em(font, "regular")  # object units to an em
    lines = []
    texts = glyphs.text_meshes([(font, f"{arrow}  {NAMES[arrow]}") for arrow, _, _ in belt_frame.ARROWS])
    for number, ((arrow, axis, _), mesh) in enumerate(zip(belt_frame.ARROWS, texts)):
        mesh.name = f"QD Frame Legend {arrow}"
        mesh.materials.append(materials.flat(f"QD Text {axis}", glyphs.IMAGINARY_COLOURS[axis]))
        obj = bpy.data.objects.new(f"QD Frame Legend {arrow}", mesh)
        scene.collection.objects.link(obj)
        obj["qd_legend"] = arrow
        obj.visible_shadow = False
        obj.display.show_shadows = False
        viewpoint.pin_to_view(obj, scene, camera, x, top - number * spacing * height, height, em=em)
        lines.append(obj)
    bpy.data.fonts.remove(font)
    return lines
