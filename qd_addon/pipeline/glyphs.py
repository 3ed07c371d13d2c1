"""Typeset text in the scene, rendered by every engine: one point a glyph, instanced by Geometry Nodes.

A text is a mesh with one vertex a placed glyph (``presentation.typeset.Glyph``: x and y in ems) and
two point attributes, ``glyph`` (the index of its character and style in
``typeset.GLYPH_SET``) and ``scale``; a Geometry Nodes modifier puts an instance of that
glyph's mesh on each vertex. Changing what a text says rewrites its points (the readout,
``readout_glyphs``), not its mesh, so a frame costs next to nothing; a caption is a text of
its own.
The glyph meshes are made once per file from the fonts in ``assets/fonts`` (DejaVu Sans and
DejaVu Sans Bold, subset to the glyph set), so a .blend needs neither the fonts nor the add-on.
"""

import functools

import bpy
import numpy as np
from mathutils import Matrix

from ..blender import assets, materials, meshes
from ..presentation import typeset

GLYPHS = "QD Glyphs"
NODE_GROUP = "QD Glyph Text"
GLYPH_ATTRIBUTE, SCALE_ATTRIBUTE = "glyph", "scale"
TEXT_PROPERTY = "qd_text"  # what a text object shows, as plain text
FONT_ASSETS = {style: f"fonts/{name}" for style, name in typeset.FONTS.items()}
# The bold imaginaries in the hues of their axes (``materials.AXIS_COLOURS``: i red, j green, k
# blue), darkened until each stands at least 4.5:1 against the backdrop (WCAG's ratio for text;
# the axes' own colours reach only 2.3 to 4.3:1 on it): scene linear, flat.
IMAGINARY_COLOURS = {
    "i": (0.4, 0.012, 0.008, 1.0),
    "j": (0.011, 0.14, 0.014, 1.0),
    "k": (0.02, 0.06, 0.5, 1.0),
}


def text_meshes(texts):
    """Blender's tessellation of each ``(font, body)`` of ``texts`` at text size 1, as new meshes
    in order. The texts are evaluated together: each object linked before an evaluation makes
    the depsgraph rebuild its relations, so one evaluation for all costs about what one text
    alone would."""
    holders = []
    for font, body in texts:
        curve = bpy.data.curves.new("QD glyph", type="FONT")
        curve.font, curve.body, curve.size = font, body, 1.0
        holders.append(bpy.data.objects.new("QD glyph", curve))
        bpy.context.scene.collection.objects.link(holders[-1])
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes = [bpy.data.meshes.new_from_object(holder.evaluated_get(depsgraph)) for holder in holders]
    for holder in holders:
        curve = holder.data
        bpy.data.objects.remove(holder)
        bpy.data.curves.remove(curve)
    return meshes


def units_per_em(font, style):
    """Blender units of one em of ``font`` (in ``style``) at text size 1, measured: the advance
    of "k" (the right edge of "kk" less that of "k") over the font's own advance in ems."""
    edges = []
    for mesh in text_meshes([(font, "kk"), (font, "k")]):
        edges.append(max(vertex.co.x for vertex in mesh.vertices))
        bpy.data.meshes.remove(mesh)
    return (edges[0] - edges[1]) / typeset.advance("k", style)


def glyph_material(character, style, material):
    """The material of a glyph: ``material`` (the text's), the bold i, j and k in their axes' hues."""
    if style == "bold" and character in IMAGINARY_COLOURS:
        return materials.flat(f"QD Text {character}", IMAGINARY_COLOURS[character])
    return material


def glyph_collection(material):
    """The collection of glyph objects, one a (character, style) of GLYPH_SET in its order
    (made once per file; the blank first), in ``material`` but for the bold imaginaries
    (``glyph_material``)."""
    existing = bpy.data.collections.get(GLYPHS)
    if existing is not None and len(existing.objects) == len(typeset.GLYPH_SET):
        return existing
    collection = existing or bpy.data.collections.new(GLYPHS)
    fonts = {
        style: bpy.data.fonts.load(assets.path(asset), check_existing=True) for style, asset in FONT_ASSETS.items()
    }
    to_ems = {style: 1.0 / units_per_em(font, style) for style, font in fonts.items()}
    drawn = [(fonts[style], character) for character, style in typeset.GLYPH_SET if character != " "]
    tessellated = iter(text_meshes(drawn))
    for index, (character, style) in enumerate(typeset.GLYPH_SET):
        if character == " ":
            mesh = bpy.data.meshes.new("QD Glyph blank")
        else:
            mesh = next(tessellated)
            mesh.transform(Matrix.Scale(to_ems[style], 4))
            mesh.materials.append(glyph_material(character, style, material))
        mesh.name = f"QD Glyph {index:03d}"
        collection.objects.link(bpy.data.objects.new(f"QD Glyph {index:03d}", mesh))
    for font in fonts.values():
        bpy.data.fonts.remove(font)
    return collection


def character_of(glyph_object_name):
    """The (character, style) a glyph object of ``glyph_collection`` stands for, by its name."""
    return typeset.GLYPH_SET[int(glyph_object_name.rsplit(" ", 1)[1])]


def node_group(collection):
    """Instance glyph[i] on each point, scaled (Geometry Nodes, made once per file)."""
    return meshes.geometry_group(NODE_GROUP, functools.partial(_text_nodes, collection))


def _text_nodes(collection, tree, group_in, group_out):
    nodes, links = tree.nodes, tree.links
    glyphs = nodes.new("GeometryNodeCollectionInfo")
    glyphs.inputs["Collection"].default_value = collection
    glyphs.inputs["Separate Children"].default_value = True
    glyphs.inputs["Reset Children"].default_value = True
    glyphs.transform_space = "ORIGINAL"
    index, scale = nodes.new("GeometryNodeInputNamedAttribute"), nodes.new("GeometryNodeInputNamedAttribute")
    index.data_type, scale.data_type = "INT", "FLOAT"
    index.inputs["Name"].default_value, scale.inputs["Name"].default_value = GLYPH_ATTRIBUTE, SCALE_ATTRIBUTE
    instance = nodes.new("GeometryNodeInstanceOnPoints")
    instance.inputs["Pick Instance"].default_value = True
    links.new(group_in.outputs[0], instance.inputs["Points"])
    links.new(glyphs.outputs["Instances"], instance.inputs["Instance"])
    links.new(index.outputs["Attribute"], instance.inputs["Instance Index"])
    links.new(scale.outputs["Attribute"], instance.inputs["Scale"])
    links.new(instance.outputs["Instances"], group_out.inputs[0])


def make_text(name, glyphs, material):
    """A text object showing ``glyphs`` (placed ``typeset.Glyph``), one em a unit, the first
    baseline at its origin. Scale the object to size its characters."""
    collection = glyph_collection(material)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(glyph.x, glyph.y, 0.0) for glyph in glyphs], [], [])
    mesh.attributes.new(GLYPH_ATTRIBUTE, "INT", "POINT")
    mesh.attributes.new(SCALE_ATTRIBUTE, "FLOAT", "POINT").data.foreach_set(
        "value", np.array([glyph.scale for glyph in glyphs], dtype=np.float32)
    )
    obj = bpy.data.objects.new(name, mesh)
    obj.modifiers.new("QD Glyph Text", "NODES").node_group = node_group(collection)
    write(obj, glyphs)
    return obj


def write(obj, glyphs, text=None):
    """Show ``glyphs`` (as many as the text was made with): their characters, places and
    sizes, written only when the text changed. The shown text (``typeset.text_of(glyphs)``,
    unless the caller has it as ``text``) is kept as ``TEXT_PROPERTY`` (for baking, the web twin and
    tests)."""
    text = typeset.text_of(glyphs) if text is None else text
    if obj.get(TEXT_PROPERTY) == text:
        return
    obj[TEXT_PROPERTY] = text
    mesh = obj.data
    mesh.attributes[GLYPH_ATTRIBUTE].data.foreach_set("value", np.array(typeset.glyph_indices(glyphs), dtype=np.int32))
    places = np.array([(glyph.x, glyph.y, 0.0) for glyph in glyphs], dtype=np.float32)
    mesh.attributes["position"].data.foreach_set("vector", places.ravel())
    mesh.attributes[SCALE_ATTRIBUTE].data.foreach_set("value", np.array([glyph.scale for glyph in glyphs], np.float32))
    mesh.update()


def text_of(obj):
    """What a text shows, as plain text (``typeset.text_of``)."""
    return obj.get(TEXT_PROPERTY, "")
