"""The movies' quaternion readout: text in the scene that changes every frame, cheaply.

A Blender text object re-evaluates its whole curve when its body changes, which is slow to do
every frame (``benchmarks/bench_frame_set.py``). Here the readout is a mesh of fixed character slots, one vertex a
slot, whose integer attribute ``glyph`` picks a character; a Geometry Nodes modifier puts
an instance of that character's mesh on each vertex. A frame writes the attribute only.
The glyphs are meshes made once per file from the monospace font in ``assets/``, so the readout
renders in every engine, and a .blend keeps no reference to the font file. Each readout
names its belt (custom property ``qd_belt``); a frame-change handler keeps it current.
"""

import bpy
import numpy as np

from qd_addon import animation, assets
from qd_addon.core.belt import as_belt_state
from qd_addon.core.readout import readout_text

CHARACTERS = " 0123456789.+-=/^(){}\u00b0eijkq"
COLUMNS, LINES = 48, 2
LINE_SPACING = 1.2  # in ems (Blender's text size units)
GLYPHS = "QD Glyphs"
NODE_GROUP = "QD Readout"
GLYPH_ATTRIBUTE = "glyph"


def glyph_indices(text):
    """The glyph index of every slot (COLUMNS x LINES) for ``text``; unknown characters are blank."""
    indices = np.zeros(COLUMNS * LINES, dtype=np.int32)
    for line, row in enumerate(text.split("\n")[:LINES]):
        for column, character in enumerate(row[:COLUMNS]):
            indices[line * COLUMNS + column] = max(CHARACTERS.find(character), 0)
    return indices


def _font():
    return bpy.data.fonts.load(assets.path(assets.MONOSPACE_FONT), check_existing=True)


def _glyph_mesh(font, character, material):
    curve = bpy.data.curves.new("QD glyph", type="FONT")
    curve.font, curve.body, curve.size = font, character, 1.0
    holder = bpy.data.objects.new("QD glyph", curve)
    bpy.context.scene.collection.objects.link(holder)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = bpy.data.meshes.new_from_object(holder.evaluated_get(depsgraph))
    mesh.name = f"QD Glyph {character}"
    mesh.materials.append(material)
    bpy.data.objects.remove(holder)
    bpy.data.curves.remove(curve)
    return mesh


def glyph_collection(material):
    """The collection of glyph objects, one a character in CHARACTERS' order (made once)."""
    existing = bpy.data.collections.get(GLYPHS)
    if existing is not None and len(existing.objects) == len(CHARACTERS):
        return existing
    collection = existing or bpy.data.collections.new(GLYPHS)
    font = _font()
    for index, character in enumerate(CHARACTERS):
        mesh = bpy.data.meshes.new("QD Glyph space") if character == " " else _glyph_mesh(font, character, material)
        collection.objects.link(bpy.data.objects.new(f"QD Glyph {index:03d}", mesh))
    collection["qd_advance"] = _advance(font)
    bpy.data.fonts.remove(font)
    return collection


def _advance(font):
    """The monospace font's advance in Blender's text size units, measured: right("MM") - right("M")."""
    right = []
    for body in ("M", "MM"):
        curve = bpy.data.curves.new("QD advance", type="FONT")
        curve.font, curve.body, curve.size = font, body, 1.0
        holder = bpy.data.objects.new("QD advance", curve)
        bpy.context.scene.collection.objects.link(holder)
        bpy.context.view_layer.update()
        right.append(max(corner[0] for corner in holder.bound_box))
        bpy.data.objects.remove(holder)
        bpy.data.curves.remove(curve)
    return right[1] - right[0]


def node_group(collection):
    """Instance glyph[i] on each slot's vertex (Geometry Nodes, made once per file)."""
    existing = bpy.data.node_groups.get(NODE_GROUP)
    if existing is not None:
        return existing
    tree = bpy.data.node_groups.new(NODE_GROUP, "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    glyphs = nodes.new("GeometryNodeCollectionInfo")
    glyphs.inputs["Collection"].default_value = collection
    glyphs.inputs["Separate Children"].default_value = True
    glyphs.inputs["Reset Children"].default_value = True
    glyphs.transform_space = "ORIGINAL"
    index = nodes.new("GeometryNodeInputNamedAttribute")
    index.data_type = "INT"
    index.inputs["Name"].default_value = GLYPH_ATTRIBUTE
    instance = nodes.new("GeometryNodeInstanceOnPoints")
    instance.inputs["Pick Instance"].default_value = True
    links.new(group_in.outputs[0], instance.inputs["Points"])
    links.new(glyphs.outputs["Instances"], instance.inputs["Instance"])
    links.new(index.outputs["Attribute"], instance.inputs["Instance Index"])
    links.new(instance.outputs["Instances"], group_out.inputs[0])
    return tree


def make_readout(name, material):
    """A readout object: COLUMNS x LINES character slots, one em a unit, top left at its origin.

    Scale the object to size its characters."""
    collection = glyph_collection(material)
    mesh = bpy.data.meshes.new(name)
    columns, lines = np.meshgrid(np.arange(COLUMNS), np.arange(LINES))
    points = np.stack([columns.ravel() * advance(), -lines.ravel() * LINE_SPACING - 1.0,
                       np.zeros(COLUMNS * LINES)], axis=1)
    mesh.from_pydata(points.tolist(), [], [])
    mesh.attributes.new(GLYPH_ATTRIBUTE, "INT", "POINT")
    obj = bpy.data.objects.new(name, mesh)
    modifier = obj.modifiers.new("QD Readout", "NODES")
    modifier.node_group = node_group(collection)
    return obj


def advance():
    """The readout's character advance, in ems (measured once per file with the glyphs)."""
    return bpy.data.collections[GLYPHS]["qd_advance"]


def write(obj, text):
    """Show ``text`` (at most LINES lines of COLUMNS characters); writes only when it changed."""
    if obj.get("qd_text") == text:
        return
    obj["qd_text"] = text
    obj.data.attributes[GLYPH_ATTRIBUTE].data.foreach_set("value", glyph_indices(text))
    obj.data.update()


def text_of(obj):
    """The text a readout shows (kept beside its glyph slots)."""
    return obj.get("qd_text", "")


def attach(belt, scene, material, lines=LINES):
    """A readout in ``scene`` that shows ``belt``'s quaternion every frame (its first ``lines``
    lines: q, then its exponential form)."""
    obj = make_readout(f"{belt.name} Readout", material)
    scene.collection.objects.link(obj)
    obj["qd_belt"] = belt
    obj["qd_lines"] = lines
    if update not in bpy.app.handlers.frame_change_pre:
        bpy.app.handlers.frame_change_pre.append(update)
    update(scene)
    return obj


def readouts(scene):
    """(readout, belt) pairs of the scene's live readouts."""
    return [(obj, obj["qd_belt"]) for obj in scene.objects
            if obj.get("qd_belt") is not None and obj["qd_belt"].qd.role == "BELT"]


def update(scene, depsgraph=None):
    frame = scene.frame_current + scene.frame_subframe
    for obj, belt in readouts(scene):
        text = readout_text(as_belt_state(animation.geodesic_at(belt, frame)))
        write(obj, "\n".join(text.split("\n")[:obj["qd_lines"]]))
