"""The quaternion demonstrator in the scene (figure 1): stand, belt and tag, and its per-frame refresh.

Objects are laid out in the paper's coordinates (section 2.2: i right, j up, k towards the
viewer, the fixed end at the origin and the belt along +k). The root, the stand, carries the
map to Blender's world, where z is up: a quarter turn about x, so that Blender's front view
is the paper's view. The belt carries the state (``obj.qd.w`` and ``obj.qd.q``).

A kind of driven object (see ``handlers``): ``refresh(belt, frame)`` rebuilds the belt's
vertices from the state at the frame and moves the tag to the belt's free end. The result
is a pure function of the frame, so calling it twice (a still render does) changes nothing.
"""

import math

import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from ..blender import animation, assets, belt_frame, lookup, materials, meshes, objects, roles, validation
from ..core import belt as core_belt
from ..core import binary_groups, quat
from ..presentation import topology
from ..presentation.tag import HALF_WIDTH as PLATE_HALF_WIDTH
from ..presentation.tag import LENGTH as PLATE_LENGTH

ROLE = roles.BELT
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (
        roles.ROOT,
        "Root",
        "The demonstrator's root, its stand (the fixed end and the axes): move, rotate or scale it to place the demonstrator",
        1,
    ),
    (roles.BELT, "Belt", "The belt; it carries the demonstrator's state", 2),
    (roles.TAG, "Tag", "The tag at the free end of the belt", 3),
)
STAMPED = True  # its state, the belt's w, is read out in renders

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
LABEL_SIZE = 2.6  # a label's em in belt half-widths
LABEL_FONT = "fonts/DejaVuSansMono.woff2"
UNDERLINE_POSITION, UNDERLINE_HEIGHT = -0.2, 0.12  # in ems, from the baseline
LABEL_RAISE = 0.16  # ems from a centred text's middle up to the middle of it and its bar (in LABEL_FONT)
BELT_COLOURS = {  # scene linear: amber (sRGB 0.97, 0.68, 0.16) and blue (sRGB 0.14, 0.42, 0.87)
    "QD Belt Front": (0.93, 0.42, 0.02, 1.0),
    "QD Belt Back": (0.016, 0.15, 0.73, 1.0),
}
TAG_COLOUR = (0.035, 0.012, 0.075, 1.0)  # deep violet (sRGB 0.21, 0.11, 0.31): apart from the clamp, belt and axes
LABEL_COLOUR = (0.92, 0.92, 0.88, 1.0)  # the labels, light on the dark plate
SOLID_LABEL_SIZE = 2.0  # a face number's size, in solid radii over the square root of the face count
PAPER_TO_WORLD = (math.pi / 2, 0.0, 0.0)  # the root's turn: the paper's j up (Blender's z), k towards -y
AXIS_LABEL_SIZE = 0.17  # an axis label's em, scene units: 18 px of ink at 1280x720 in the widest preset
SOLID_COLOURS = ((0.9, 0.9, 0.86, 1.0), (0.95, 0.6, 0.12, 1.0), (0.25, 0.55, 0.95, 1.0), (0.9, 0.3, 0.3, 1.0))


def add_demonstrator(context, location=(0.0, 0.0, 0.0)):
    """Create a demonstrator in the 1 state at ``location``; returns its belt object."""
    collection = context.collection
    root = objects.link(collection, "Quaternion Demonstrator", bpy.data.meshes.new("QD Stand"), None, roles.ROOT)
    root.location = location
    root.rotation_euler = PAPER_TO_WORLD

    belt = objects.link(collection, "QD Belt", bpy.data.meshes.new("QD Belt"), root, ROLE)
    for name, colour in BELT_COLOURS.items():
        belt.data.materials.append(materials.material(name, colour))
    belt.data.materials.append(materials.dark())  # the edges
    belt.qd.tag = objects.link(collection, "QD Tag", bpy.data.meshes.new("QD Tag"), belt, roles.TAG)
    build_tag(belt)
    build_stand(belt)
    objects.require_interface_lock(context.scene)
    rebuild(belt)
    return belt


def build_tag(belt):
    """(Re)build the tag's mesh: the labelled plate of figure 1, or a regular solid.

    The plate (or solid) and its labels are one mesh, the tag object itself, so that the
    tag costs one object a frame. Each label's vertices form a vertex group named after it.
    """
    tag = lookup.tag_of(belt)
    if tag is None or tag.type != "MESH":
        return
    collection = tag.users_collection[0]
    if belt.qd.tag_shape == "TAG":
        parts, labels = _labelled_plate(collection, tag, belt.qd)
    else:
        parts, labels = _labelled_solid(collection, tag, belt.qd.tag_shape.lower(), radius=2.2 * belt.qd.half_width)
    pieces = meshes.replace_mesh(tag, parts, f"QD Tag {belt.qd.tag_shape.title()}")
    tag.vertex_groups.clear()
    for label, vertices in zip(labels, pieces[-len(labels) :]):
        tag.vertex_groups.new(name=label).add(list(vertices), 1.0, "REPLACE")


def build_stand(belt):
    """(Re)build the root's mesh, the stand: the clamp at the fixed end and, if the belt's
    ``show_axes`` is on, the i, j, k axes with their labels in the colours of figure 2.

    One object: every object costs Blender time each frame, moving or not. Each axis label's
    vertices form a vertex group named after it ("QD Axis Label i", ...).
    """
    root = belt.parent
    if root is None or root.qd.role != roles.ROOT or root.type != "MESH":
        return
    collection = root.users_collection[0]
    rho, half = belt.qd.half_width, 0.5 * belt.qd.thickness
    clamp = objects.link(
        collection,
        "QD Fixed End",
        meshes.box(bpy.data.meshes.new("QD Fixed End"), (-1.5 * rho, -4 * half, -0.08), (1.5 * rho, 4 * half, 0.0)),
        root,
        roles.PART,
    )
    clamp.data.materials.append(materials.dark())
    parts = [clamp]
    if belt.qd.show_axes:
        # beside the belt's sweep, to the right of and below the fixed end: small, off the centre
        parts += axes(collection, root, origin=Vector((0.75, -0.45, 0.0)), length=0.2)
    replace_with_labelled(root, parts, "QD Stand")


def replace_with_labelled(obj, parts, name):
    """Give ``obj`` the merged mesh of ``parts``, each axis label's vertices a vertex group
    named after it ("QD Axis Label i", ...)."""
    names = [part.name for part in parts]  # the parts go once merged
    pieces = meshes.replace_mesh(obj, parts, name)
    obj.vertex_groups.clear()
    for part_name, vertices in zip(names, pieces):
        if part_name.startswith("QD Axis Label"):
            obj.vertex_groups.new(name=part_name).add(list(vertices), 1.0, "REPLACE")


def _labelled_plate(collection, tag, settings):
    """The plate and its four labels as separate objects (to be merged), and the labels' names."""
    rho, half = settings.half_width, 0.5 * settings.thickness
    plate_half_width, plate_length = PLATE_HALF_WIDTH * rho, PLATE_LENGTH * rho
    plate = objects.link(
        collection,
        "QD Tag Plate",
        meshes.box(
            bpy.data.meshes.new("QD Tag Plate"), (-plate_half_width, -half, 0.0), (plate_half_width, half, plate_length)
        ),
        tag,
        roles.PART,
    )
    plate.data.materials.append(materials.material("QD Tag", TAG_COLOUR, roughness=0.7, specular=0.1))
    parts = [plate]
    for label, right, up, side, position in TAG_LABELS:
        middle = Vector((position * 0.5 * plate_half_width, side * (half + 0.0015), 0.5 * plate_length))
        location_on_tag = middle + Vector(up) * LABEL_RAISE * LABEL_SIZE * rho  # the label and its bar centred
        text = objects.text(
            collection,
            f"QD Tag {label}",
            label,
            tag,
            objects.frame(right, up, location_on_tag),
            size=LABEL_SIZE * rho,
            mat=materials.flat("QD Tag Label", LABEL_COLOUR),
        )
        _underline(text.data)
        text.data.font = bpy.data.fonts.load(assets.path(LABEL_FONT), check_existing=True)
        parts.append(text)
    return parts, [label for label, *_ in TAG_LABELS]


def _underline(curve):
    """A bar under the label, so that which way is up reads at a glance: an upside-down i or j
    would otherwise look like the other, or like a "!"."""
    for character in curve.body_format:
        character.use_underline = True
    curve.underline_position, curve.underline_height = UNDERLINE_POSITION, UNDERLINE_HEIGHT


def _labelled_solid(collection, tag, name, radius):
    """A regular solid on the tag (section 5.2), its faces numbered, centred one radius beyond
    the belt's end, in the orientation its binary group's generators are given in: the solid
    and its numbers as separate objects (to be merged), and the numbers."""
    shape = binary_groups.solid(name)
    centre = Vector((0.0, 0.0, radius))
    mesh = bpy.data.meshes.new(f"QD {name.title()}")
    mesh.from_pydata((shape.vertices * radius).tolist(), [], [list(face) for face in shape.faces])
    for colour in SOLID_COLOURS:
        mesh.materials.append(
            materials.material("QD Solid " + " ".join(f"{c:.2f}" for c in colour[:3]), colour, roughness=0.5)
        )
    mesh.polygons.foreach_set("material_index", [n % len(SOLID_COLOURS) for n in range(len(shape.faces))])
    mesh.update()
    parts = [objects.link(collection, f"QD {name.title()}", mesh, tag, roles.PART, Matrix.Translation(centre))]
    label_size = SOLID_LABEL_SIZE * radius / math.sqrt(len(shape.faces))
    font = bpy.data.fonts.load(assets.path(LABEL_FONT), check_existing=True)
    for number, face in enumerate(shape.faces, start=1):
        corners = [Vector(shape.vertices[index]) * radius for index in face]
        middle = sum(corners, Vector()) / len(corners)
        normal = middle.normalized()
        up = (corners[0] - middle) - (corners[0] - middle).project(normal)
        right = up.cross(normal).normalized()
        label = objects.text(
            collection,
            f"QD Face {number}",
            str(number),
            tag,
            objects.frame(right, up.normalized(), centre + middle + 0.002 * normal),
            size=label_size,
            mat=materials.dark(),
        )
        label.data.font = font  # its 1 has a flag and a foot: Blender's own font's reads as "/" here
        _underline(label.data)  # which way is up, and 6 apart from 9
        parts.append(label)
    return parts, [str(number) for number in range(1, len(shape.faces) + 1)]


def axes(collection, root, origin, length, label_up=(0, 1, 0), label_size=AXIS_LABEL_SIZE):
    """The i, j, k arrows and their labels (``label_size`` units high), each label in its arrow's
    material (to be merged); the labels read with i to their right and ``label_up`` up."""
    directions = {"i": Vector((1, 0, 0)), "j": Vector((0, 1, 0)), "k": Vector((0, 0, 1))}
    parts = []
    for name, direction in directions.items():
        shape = meshes.arrow(bpy.data.meshes.new(f"QD Axis {name}"), length, 0.006, 0.05, 0.016)
        rotation = Vector((0, 0, 1)).rotation_difference(direction).to_matrix().to_4x4()
        rotation.translation = origin
        colour = materials.material(f"QD Axis {name}", materials.AXIS_COLOURS[name])
        arrow_obj = objects.link(collection, f"QD Axis {name}", shape, root, roles.PART, rotation)
        arrow_obj.data.materials.append(colour)
        parts.append(arrow_obj)
        parts.append(
            objects.text(
                collection,
                f"QD Axis Label {name}",
                name,
                root,
                objects.frame((1, 0, 0), label_up, origin + direction * (length + 0.45 * label_size)),
                size=label_size,
                mat=colour,
            )
        )
    return parts


SHAPE = ("samples", "half_width", "thickness", "length")
LONGEST_GEODESIC = 2 * math.pi  # an edited w longer than two full turns of twist is no belt anyone made
_ribbons = {}  # (samples, half_width, thickness, length, method): (core Ribbon, its vertices' buffer)
_last_states = {}  # belt.session_uid: the last state drawn, kept when an edit is refused


def ribbon_of(settings):
    """The core Ribbon for a belt's shape settings, checked once per distinct shape (ValueError
    naming a setting out of its range)."""
    return _ribbon_and_buffer(settings)[0]


def _ribbon_and_buffer(settings):
    """The core Ribbon for the settings and a vertex buffer for it that each draw reuses (its
    vertices are copied into the mesh at once): no fresh array a frame."""
    key = (settings.samples, settings.half_width, settings.thickness, settings.length, settings.spine_method)
    found = _ribbons.get(key)
    if found is None:
        validation.check(settings, SHAPE)
        if len(_ribbons) >= 64:
            _ribbons.clear()
        ribbon = core_belt.Ribbon(*key)
        found = _ribbons[key] = ribbon, np.empty((4 * ribbon.samples, 3), dtype=np.float32)
    return found


def write_belt_topology(mesh, samples):
    """Give the belt's mesh the ribbon's faces for ``samples`` samples: its two faces smooth
    in their own materials, the long edges sharp."""
    faces, slots = topology.ribbon_faces(samples)
    meshes.write_topology(mesh, 4 * samples, faces, slots, smooth=slots != topology.EDGE)
    meshes.mark_sharp(mesh, topology.long_edges(meshes.edge_vertices(mesh)))


def refresh(belt, frame=None):
    """Bring a belt and its tag to the state at ``frame`` (default: the properties); the state."""
    return draw(belt, shape_state(belt, frame))


def rebuild(belt):
    """``refresh`` with the belt's topology written again (its shape settings changed); the state."""
    return draw(belt, shape_state(belt), rebuild=True)


def shape_state(belt, frame=None):
    """The belt state w at ``frame`` (default: the properties), a tuple."""
    return core_belt.as_belt_state(belt.qd.w if frame is None else animation.geodesic_at(belt, frame))


def mesh_shapes(belt, w):
    """The vertices ``draw(belt, w)`` writes, by object: the belt's, and its frame's arrows' if shown."""
    settings = belt.qd
    ribbon = ribbon_of(settings)
    return _shapes(belt, settings, ribbon, ribbon.vertices(w))


def _shapes(belt, settings, ribbon, vertices):
    """{object: vertices} of the belt's ``vertices`` and its frame's arrows if shown."""
    shapes = {belt: vertices}
    shown = belt_frame.find(belt) if settings.show_frame else None
    if shown is not None:
        shapes[shown] = belt_frame.arrow_vertices(vertices, ribbon.samples, settings.length)
    return shapes


def draw(belt, w, rebuild=False):
    """Write the belt's vertices for the belt state w and move the tag to its free end; w."""
    settings = belt.qd
    mesh = belt.data
    ribbon, buffer = _ribbon_and_buffer(settings)
    if rebuild or len(mesh.vertices) != 4 * ribbon.samples:
        write_belt_topology(mesh, ribbon.samples)
    shapes = _shapes(belt, settings, ribbon, ribbon.vertices(w, out=buffer))
    for obj, shape in shapes.items():
        meshes.write_positions(obj.data, shape)
    vertices = shapes[belt]
    tag = lookup.tag_of(belt)
    if tag is not None:  # at the spine's end x(1), the centre of the last corners
        free_end = [0.5 * (a + b) for a, b in zip(vertices[-4].tolist(), vertices[-1].tolist())]
        tag.matrix_basis = Matrix.LocRotScale(free_end, Quaternion(quat.exp_of_floats(w)), None)
    _last_states[belt.session_uid] = w
    return w


def bake_targets(belt):
    """What baking keeps of a belt: the objects whose shape changes (the belt, its frame's arrows
    if shown), and those that only move (the tag)."""
    shown = belt_frame.find(belt) if belt.qd.show_frame else None
    return [belt] + ([shown] if shown is not None else []), [tag for tag in (lookup.tag_of(belt),) if tag is not None]


def written(belt):
    """The objects whose mesh ``refresh`` writes: the belt, and its frame's arrows if shown."""
    return bake_targets(belt)[0]


_editing = False


def state_edited(belt, changed):
    """An edit of w or q: keep q = e^w, the belt the shortest for an edited q. A value that is
    not finite is refused, named in one line, and the state stays as it was."""
    global _editing
    if _editing or belt.qd.role != ROLE:
        return
    _editing = True
    settings = belt.qd
    try:
        w = _edited_state(settings, changed)
    except ValueError as error:
        print(f"qd: refused: {error}")
        w = _last_states.get(belt.session_uid, (0.0, 0.0, 0.0))
    try:
        settings.w = w
        settings.q = quat.exp(w)
    finally:
        _editing = False
    refresh(belt)


def _edited_state(settings, changed):
    """The belt state an edit of ``changed`` ("w" or "q") asks for; ValueError if it is not finite."""
    if changed == "w":
        return core_belt.as_belt_state(validation.finite_vector(settings, "w", LONGEST_GEODESIC))
    q = validation.finite_vector(settings, "q")
    q = quat.normalize(q) if any(q) else quat.ONE
    return quat.log(q, axis_at_minus_one=settings.w if any(settings.w) else (0, 0, 1))
