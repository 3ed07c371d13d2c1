"""Materials shared by the demonstrator, the Dirac belts and the paths display, made once per file.

Every material costs Blender time each frame (``benchmarks/bench_frame_set.py``), so the parts
share what they can: one dark material serves the belt's edges, the labels and the clamp.
"""

import bpy

AXIS_COLOURS = {
    "i": (0.8, 0.03, 0.02, 1.0),
    "j": (0.03, 0.45, 0.05, 1.0),
    "k": (0.03, 0.12, 0.85, 1.0),
}  # saturated: still red, green, blue when lit


def _principled(mat):
    return next(node for node in mat.node_tree.nodes if node.type == "BSDF_PRINCIPLED")


def _ensure(name, look, paint):
    """The material ``name``, painted by ``paint`` unless it already wears ``look``.

    One material per name and file; its look is stamped on it (``qd_look``), so a file saved
    with an older look (another colour) is repainted when qd asks for it, while a user's own
    edits of a material that already has the current look are kept."""
    stamp = repr(look)
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    if mat.get("qd_look") != stamp:
        if not getattr(mat, "node_tree", None):
            mat.use_nodes = True
        paint(mat)
        mat["qd_look"] = stamp
    return mat


def _paint(mat, colour, roughness, emission, specular):
    mat.diffuse_color = colour
    mat.roughness = roughness
    principled = _principled(mat)
    principled.inputs["Base Color"].default_value = colour
    principled.inputs["Roughness"].default_value = roughness
    principled.inputs["Specular IOR Level"].default_value = specular
    principled.inputs["Emission Color"].default_value = colour if emission else (0.0, 0.0, 0.0, 1.0)
    principled.inputs["Emission Strength"].default_value = emission


def material(name, colour, roughness=0.45, emission=0.0, specular=0.5):
    """A material by name, one per file: node colour for renders, diffuse for Solid;
    ``specular`` scales its reflections (0.5 is Blender's default, a plastic's)."""
    look = ("material", tuple(colour), roughness, emission, specular)
    return _ensure(name, look, lambda mat: _paint(mat, colour, roughness, emission, specular))


def flat(name, colour):
    """A material that shows ``colour`` whatever the light: it emits its colour and reflects
    nothing (no diffuse, no highlights), in every engine; for text and labels, whose contrast
    must not depend on where the lights are."""

    def paint(mat):
        _paint(mat, (0.0, 0.0, 0.0, 1.0), roughness=1.0, emission=1.0, specular=0.0)
        mat.diffuse_color = colour  # Workbench shows the diffuse colour
        _principled(mat).inputs["Emission Color"].default_value = colour

    return _ensure(name, ("flat", tuple(colour)), paint)


def see_through(name, colour, roughness):
    """A translucent material (its alpha from ``colour``): alpha blending in EEVEE and Cycles,
    transparency in Workbench."""

    def paint(mat):
        _paint(mat, colour, roughness, emission=0.0, specular=0.5)
        _principled(mat).inputs["Alpha"].default_value = colour[3]
        if hasattr(mat, "surface_render_method"):  # EEVEE Next (Blender 4.2 and newer)
            mat.surface_render_method = "BLENDED"
        else:  # pragma: no cover - the older EEVEE
            mat.blend_method = "BLEND"

    return _ensure(name, ("see_through", tuple(colour), roughness), paint)


def dark():
    """The one dark material: the belt's edges, the labels, the clamp, markers."""
    return material("QD Dark", (0.06, 0.06, 0.06, 1.0), roughness=0.55)
