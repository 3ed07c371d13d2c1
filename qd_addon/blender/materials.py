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


def material(name, colour, roughness=0.45, emission=0.0, specular=0.5):
    """A material by name, created once per file: node colour for renders, diffuse for Solid;
    ``specular`` scales its reflections (0.5 is Blender's default, a plastic's)."""
    existing = bpy.data.materials.get(name)
    if existing is not None:
        return existing
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = colour
    mat.roughness = roughness
    if not getattr(mat, "node_tree", None):
        mat.use_nodes = True
    principled = _principled(mat)
    principled.inputs["Base Color"].default_value = colour
    principled.inputs["Roughness"].default_value = roughness
    principled.inputs["Specular IOR Level"].default_value = specular
    if emission:
        principled.inputs["Emission Color"].default_value = colour
        principled.inputs["Emission Strength"].default_value = emission
    return mat


def flat(name, colour):
    """A material that shows ``colour`` whatever the light: it emits its colour and reflects
    nothing (no diffuse, no highlights), in every engine; for text and labels, whose contrast
    must not depend on where the lights are."""
    mat = material(name, (0.0, 0.0, 0.0, 1.0), roughness=1.0, emission=1.0, specular=0.0)
    mat.diffuse_color = colour  # Workbench shows the diffuse colour
    _principled(mat).inputs["Emission Color"].default_value = colour
    return mat


def see_through(name, colour, roughness):
    """A translucent material (its alpha from ``colour``): alpha blending in EEVEE and Cycles,
    transparency in Workbench."""
    mat = material(name, colour, roughness=roughness)
    _principled(mat).inputs["Alpha"].default_value = colour[3]
    if hasattr(mat, "surface_render_method"):  # EEVEE Next (Blender 4.2 and newer)
        mat.surface_render_method = "BLENDED"
    else:  # pragma: no cover - the older EEVEE
        mat.blend_method = "BLEND"
    return mat


def dark():
    """The one dark material: the belt's edges, the labels, the clamp, markers."""
    return material("QD Dark", (0.06, 0.06, 0.06, 1.0), roughness=0.55)
