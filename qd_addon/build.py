"""Building a demonstrator in the scene (figure 1): root, belt, tag and labels, axes, fixed end.

Objects are laid out in the paper's coordinates (section 2.2: i right, j up, k towards the
viewer, the fixed end at the origin and the belt along +k). The root carries the map to
Blender's world, where z is up: a quarter turn about x, so that Blender's front view is the
paper's view. Parts are found again through ``obj.qd.role`` and the parent hierarchy, which
survives duplication.
"""

import math

import bpy
from mathutils import Matrix, Vector

from . import geometry

# The labels on the tag (section 2.2, figure 1), in the tag's frame: (text, right, up, face,
# place): face +1 is the top (+j), -1 the bottom; place -1 is left of the centre, +1 right.
# The top (+j) carries 1 and an upside-down j; the bottom (-j) carries k and an upside-down i.
# Each reads upright, seen from the positive j-k quadrant, in the state it names.
TAG_LABELS = (
    ("1", (1, 0, 0), (0, 0, -1), 1, -1),
    ("j", (-1, 0, 0), (0, 0, 1), 1, 1),
    ("k", (-1, 0, 0), (0, 0, -1), -1, 1),
    ("i", (1, 0, 0), (0, 0, 1), -1, -1),
)
AXIS_COLOURS = {"i": (0.85, 0.12, 0.1, 1.0), "j": (0.1, 0.6, 0.15, 1.0), "k": (0.12, 0.3, 0.9, 1.0)}
BELT_COLOURS = {
    "QD Belt Front": (0.95, 0.62, 0.18, 1.0),
    "QD Belt Back": (0.16, 0.45, 0.85, 1.0),
}


def material(name, colour, roughness=0.45, emission=0.0):
    """A material by name, created once per file: node colour for renders, diffuse for Solid."""
    existing = bpy.data.materials.get(name)
    if existing is not None:
        return existing
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = colour
    mat.roughness = roughness
    if not getattr(mat, "node_tree", None):
        mat.use_nodes = True
    principled = next(node for node in mat.node_tree.nodes if node.type == "BSDF_PRINCIPLED")
    principled.inputs["Base Color"].default_value = colour
    principled.inputs["Roughness"].default_value = roughness
    if emission:
        principled.inputs["Emission Color"].default_value = colour
        principled.inputs["Emission Strength"].default_value = emission
    return mat


def see_through(mat):
    """Alpha blending in EEVEE and Cycles (Principled alpha), transparency in Workbench."""
    principled = next(node for node in mat.node_tree.nodes if node.type == "BSDF_PRINCIPLED")
    principled.inputs["Alpha"].default_value = mat.diffuse_color[3]
    if hasattr(mat, "surface_render_method"):  # Blender 4.2 and newer
        mat.surface_render_method = "BLENDED"
    else:  # pragma: no cover - older EEVEE
        mat.blend_method = "BLEND"


def _link(collection, name, data, parent, role, matrix=None):
    obj = bpy.data.objects.new(name, data)
    collection.objects.link(obj)
    obj.parent = parent
    obj.qd.role = role
    if matrix is not None:
        obj.matrix_basis = matrix
    return obj


def _frame(right, up, location):
    """The matrix whose x, y, z axes are right, up and right x up, at location."""
    right, up = Vector(right), Vector(up)
    matrix = Matrix((right, up, right.cross(up))).transposed().to_4x4()
    matrix.translation = location
    return matrix


def text(collection, name, body, parent, matrix, size, mat, role="PART"):
    """A centred label: a text object in the material ``mat``."""
    curve = bpy.data.curves.new(name, type="FONT")
    curve.body = body
    curve.size = size
    curve.align_x = "CENTER"
    curve.align_y = "CENTER"
    curve.materials.append(mat)
    return _link(collection, name, curve, parent, role, matrix)


def dark():
    """The one dark material: the belt's edges, the labels, the clamp (each material costs
    Blender about a microsecond a frame, so the parts share what they can)."""
    return material("QD Dark", (0.06, 0.06, 0.06, 1.0), roughness=0.55)


def add_demonstrator(context, location=(0.0, 0.0, 0.0)):
    """Create a demonstrator in the 1 state at ``location``; returns its belt object."""
    collection = context.collection
    root = _link(collection, "Quaternion Demonstrator", bpy.data.meshes.new("QD Stand"), None, "ROOT")
    root.location = location
    root.rotation_euler = (math.pi / 2, 0.0, 0.0)

    belt = _link(collection, "QD Belt", bpy.data.meshes.new("QD Belt"), root, "BELT")
    belt.qd.is_belt = True
    for name, colour in BELT_COLOURS.items():
        belt.data.materials.append(material(name, colour))
    belt.data.materials.append(dark())  # the edges
    belt.qd.tag = _link(collection, "QD Tag", bpy.data.meshes.new("QD Tag"), belt, "TAG")
    build_tag(belt)
    build_stand(belt)

    from . import driver

    driver.refresh(belt, rebuild=True)
    return belt


def build_tag(belt):
    """(Re)build the tag's mesh: the labelled plate of figure 1, or a regular solid.

    The plate (or solid) and its labels are one mesh, the tag object itself, so that the
    tag costs one object a frame. Each label's vertices form a vertex group named after it.
    """
    tag = tag_of(belt)
    if tag is None or tag.type != "MESH":
        return
    collection = tag.users_collection[0]
    if belt.qd.tag_shape == "TAG":
        parts, labels = _labelled_plate(collection, tag, belt.qd)
    else:
        parts, labels = _labelled_solid(collection, tag, belt.qd.tag_shape.lower(), radius=2.2 * belt.qd.half_width)
    pieces = _replace_mesh(tag, parts, f"QD Tag {belt.qd.tag_shape.title()}")
    tag.vertex_groups.clear()
    for label, vertices in zip(labels, pieces[-len(labels):]):
        tag.vertex_groups.new(name=label).add(list(vertices), 1.0, "REPLACE")


def build_stand(belt):
    """(Re)build the root's mesh, the stand: the clamp at the fixed end and, if the belt's
    ``show_axes`` is on, the i, j, k axes with their labels in the colours of figure 2.

    One object: every object costs Blender a few microseconds a frame, moving or not.
    """
    root = belt.parent
    if root is None or root.qd.role != "ROOT" or root.type != "MESH":
        return
    collection = root.users_collection[0]
    rho, half = belt.qd.half_width, 0.5 * belt.qd.thickness
    clamp = _link(collection, "QD Fixed End", geometry.box(bpy.data.meshes.new("QD Fixed End"),
                  (-1.5 * rho, -4 * half, -0.08), (1.5 * rho, 4 * half, 0.0)), root, "PART")
    clamp.data.materials.append(dark())
    parts = [clamp]
    if belt.qd.show_axes:
        parts += _axes(collection, root, origin=Vector((-0.75, -0.2, 0.0)), length=0.3)
    _replace_mesh(root, parts, "QD Stand")


def _replace_mesh(obj, parts, name):
    """Give ``obj`` the merged mesh of ``parts`` (see ``merged_mesh``); its old mesh goes if unused."""
    old = obj.data
    obj.data, pieces = merged_mesh(parts, name)
    if old.users == 0:
        bpy.data.meshes.remove(old)
    return pieces


def _labelled_plate(collection, tag, settings):
    """The plate and its four labels as separate objects (to be merged), and the labels' names."""
    rho, half = settings.half_width, 0.5 * settings.thickness
    plate_half_width, plate_length = 1.8 * rho, 3.0 * rho
    plate = _link(collection, "QD Tag Plate", geometry.box(bpy.data.meshes.new("QD Tag Plate"),
                  (-plate_half_width, -half, 0.0), (plate_half_width, half, plate_length)), tag, "PART")
    plate.data.materials.append(material("QD Tag", (0.92, 0.92, 0.88, 1.0)))
    parts = [plate]
    for label, right, up, side, position in TAG_LABELS:
        location_on_tag = (position * 0.55 * plate_half_width, side * (half + 0.0015), 0.5 * plate_length)
        parts.append(text(collection, f"QD Tag {label}", label, tag, _frame(right, up, location_on_tag),
                          size=1.9 * rho, mat=dark()))
    return parts, [label for label, *_ in TAG_LABELS]


SOLID_COLOURS = ((0.93, 0.93, 0.9, 1.0), (0.95, 0.75, 0.3, 1.0), (0.45, 0.7, 0.95, 1.0), (0.85, 0.45, 0.45, 1.0))


def _labelled_solid(collection, tag, name, radius):
    """A regular solid on the tag (section 5.2), its faces numbered, centred one radius beyond
    the belt's end, in the orientation its binary group's generators are given in: the solid
    and its numbers as separate objects (to be merged), and the numbers."""
    from .core.binary_groups import solid

    shape = solid(name)
    centre = Vector((0.0, 0.0, radius))
    mesh = bpy.data.meshes.new(f"QD {name.title()}")
    mesh.from_pydata((shape.vertices * radius).tolist(), [], [list(face) for face in shape.faces])
    for colour in SOLID_COLOURS:
        mesh.materials.append(material("QD Solid " + " ".join(f"{c:.2f}" for c in colour[:3]), colour, roughness=0.5))
    mesh.polygons.foreach_set("material_index", [n % len(SOLID_COLOURS) for n in range(len(shape.faces))])
    mesh.update()
    parts = [_link(collection, f"QD {name.title()}", mesh, tag, "PART", Matrix.Translation(centre))]
    label_size = 1.6 * radius / math.sqrt(len(shape.faces))
    for number, face in enumerate(shape.faces, start=1):
        corners = [Vector(shape.vertices[index]) * radius for index in face]
        middle = sum(corners, Vector()) / len(corners)
        normal = middle.normalized()
        up = (corners[0] - middle) - (corners[0] - middle).project(normal)
        right = up.cross(normal).normalized()
        parts.append(text(collection, f"QD Face {number}", str(number), tag,
                          _frame(right, up.normalized(), centre + middle + 0.002 * normal), size=label_size,
                          mat=dark()))
    return parts, [str(number) for number in range(1, len(shape.faces) + 1)]


def _axes(collection, root, origin, length):
    """The i, j, k arrows and their labels, each label in its arrow's material (to be merged)."""
    directions = {"i": Vector((1, 0, 0)), "j": Vector((0, 1, 0)), "k": Vector((0, 0, 1))}
    parts = []
    for name, direction in directions.items():
        shape = geometry.arrow(bpy.data.meshes.new(f"QD Axis {name}"), length, 0.006, 0.05, 0.016)
        rotation = Vector((0, 0, 1)).rotation_difference(direction).to_matrix().to_4x4()
        rotation.translation = origin
        colour = material(f"QD Axis {name}", AXIS_COLOURS[name])
        arrow_obj = _link(collection, f"QD Axis {name}", shape, root, "PART", rotation)
        arrow_obj.data.materials.append(colour)
        parts.append(arrow_obj)
        parts.append(text(collection, f"QD Axis Label {name}", name, root,
                          _frame((1, 0, 0), (0, 1, 0), origin + direction * (length + 0.05)), size=0.07, mat=colour))
    return parts


def merged_mesh(parts, name):
    """Join ``parts`` (meshes or texts, each placed by its matrix_basis) into a new mesh, and
    remove them. Returns the mesh and each part's vertex indices in it (ranges, in order).
    Materials shared by parts get one slot."""
    import bmesh

    depsgraph = bpy.context.evaluated_depsgraph_get()
    joined, materials, pieces = bmesh.new(), [], []
    for part in parts:
        piece = bpy.data.meshes.new_from_object(part.evaluated_get(depsgraph))
        piece.transform(part.matrix_basis)
        for mat in piece.materials:
            if mat not in materials:
                materials.append(mat)
        slots = [materials.index(mat) for mat in piece.materials] or [0]
        piece.polygons.foreach_set("material_index", [slots[p.material_index] for p in piece.polygons])
        start = len(joined.verts)
        joined.from_mesh(piece)
        pieces.append(range(start, len(joined.verts)))
        bpy.data.meshes.remove(piece)
    mesh = bpy.data.meshes.new(name)
    joined.to_mesh(mesh)
    joined.free()
    for mat in materials:
        mesh.materials.append(mat)
    for part in parts:
        data, kind = part.data, part.type
        bpy.data.objects.remove(part)
        if data is not None and data.users == 0:
            (bpy.data.curves if kind == "FONT" else bpy.data.meshes).remove(data)
    return mesh, pieces


def tag_of(belt):
    """A belt's tag, through its pointer, found again among the belt's children if stale.

    The hierarchy survives duplication; the pointer makes the per-frame look-up cheap.
    """
    tag = belt.qd.tag
    if tag is None or tag.parent != belt:
        tag = next((child for child in belt.children if child.qd.role == "TAG"), None)
        if tag is not None:
            belt.qd.tag = tag
    return tag
