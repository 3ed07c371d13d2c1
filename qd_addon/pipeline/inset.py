"""The tag inset: a second view of each labelled tag from its reading side, in a corner of the frame.

The state is the label on the side of the tag facing up (section 2.2: "i as can be read on the
tag end of the belt"); from the main camera that side can face away, be seen edge-on or lie
under the belt's loop (the i state). The inset shows the tag from straight above its
demonstrator, the picture's up pointing away from the viewer (-k), so the label that names the
state reads upright and its partner on the same side upside down.

The inset is the tag's own mesh on an object that hangs from the camera: a holder pinned in
the camera's view (``viewpoint.pin_to_view``) turns the paper's frame into that view from above,
and a pivot copies the tag's rotation in its demonstrator (a Copy Rotation constraint, local
to local). Blender evaluates it every frame by itself, in every engine and in a baked file
without the add-on, and it follows the camera when the camera moves. A grey square edge frames
it; inside, the tag is seen against the world's plain backdrop.
"""

import math

import bpy
from mathutils import Matrix, Vector

from ..blender import lookup, materials
from ..presentation.tag import HALF_WIDTH as TAG_HALF_WIDTH
from ..presentation.tag import LENGTH as TAG_LENGTH
from . import viewpoint

DISTANCE = 0.5  # from the camera, in front of everything in the scene
# The inset's edge: a grey square ring, far behind the tag (some 30 tag sizes) and still in
# front of the scene. Inside it the tag is seen against the world's plain backdrop, flat in every
# engine: a filled square was grainy in Workbench (its cavity's sampled occlusion, even far from
# the tag) and caught the turning tag's shadow, a grey wedge.
BACKDROP_DISTANCE = 1.5
SPAN = 1.07 * math.hypot(2 * TAG_HALF_WIDTH, TAG_LENGTH)  # the inset's side, belt half-widths: the turning tag fits
# The view from above in the paper's coordinates: the picture's right is i, its up -k, towards the camera j.
BACKDROP = (0.3, 0.32, 0.36, 1.0)  # the edge's grey, flat (lit by nothing): the same in every engine
BORDER = 0.05  # the edge's width, of the inset's side
FROM_ABOVE = Matrix(((1, 0, 0), (0, 0, -1), (0, 1, 0))).transposed()


def add(scene, camera, belt, x, y, height):
    """An inset of ``belt``'s tag centred at (x, y) of the frame (0..1 from the bottom left),
    ``height`` of the frame's height square; its holder."""
    tag = lookup.tag_of(belt)
    rho = belt.qd.half_width
    holder = _empty(scene, f"QD Inset {belt.name}")
    viewpoint.pin_to_view(holder, scene, camera, x, y, height, em=SPAN * rho, distance=DISTANCE)
    place, _, size = holder.matrix_basis.decompose()
    turn = _empty(scene, f"QD Inset Turn {belt.name}", holder, FROM_ABOVE.inverted().to_4x4())
    pivot = _empty(scene, f"QD Inset Pivot {belt.name}", turn)
    copy = pivot.constraints.new("COPY_ROTATION")
    copy.target, copy.owner_space, copy.target_space = tag, "LOCAL", "LOCAL"
    view = _object(scene, f"QD Inset Tag {belt.name}", tag.data, pivot, Matrix.Translation(-_centre(tag)))
    farther = BACKDROP_DISTANCE / DISTANCE - 1  # behind the turning tag, along the ray: centred in view
    backdrop = _object(
        scene,
        f"QD Inset Backdrop {belt.name}",
        _frame(SPAN * rho, BORDER * SPAN * rho),
        holder,
        Matrix.Translation(place * farther / size.z) @ Matrix.Scale(1 + farther, 4),
    )
    backdrop.data.materials.append(materials.flat("QD Inset", BACKDROP))
    for obj in (view, backdrop):
        obj["qd_inset"] = belt.name
        obj.visible_shadow = False  # Cycles and EEVEE: no shadow of the tag on its backdrop
        obj.display.show_shadows = False  # Workbench's: the wedge that grew behind a turning tag
    return holder


def _centre(tag):
    """The middle of the tag's bounding box, in its own coordinates."""
    corners = [Vector(corner) for corner in tag.bound_box]
    return sum(corners, Vector()) / len(corners)


def _empty(scene, name, parent=None, matrix=None):
    return _object(scene, name, None, parent, matrix)


def _object(scene, name, data, parent, matrix):
    obj = bpy.data.objects.new(name, data)
    scene.collection.objects.link(obj)
    obj.parent = parent
    if matrix is not None:
        obj.matrix_basis = matrix
    return obj


def _frame(side, border):
    """A square ring ``side`` wide, its band ``border`` wide: the inset's edge, open in the middle."""
    mesh = bpy.data.meshes.new("QD Inset Backdrop")
    outer, inner = 0.5 * side, 0.5 * side - border
    corners = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    vertices = [(outer * x, outer * y, 0) for x, y in corners] + [(inner * x, inner * y, 0) for x, y in corners]
    mesh.from_pydata(vertices, [], [(n, (n + 1) % 4, 4 + (n + 1) % 4, 4 + n) for n in range(4)])
    return mesh


def add_all(scene, camera, belts, height, margin=0.03, above=0.24):
    """Insets ``height`` of the frame's height for the belts with a labelled tag (none for a
    height of 0): one demonstrator's in the bottom right corner, several in a row, each under
    its demonstrator and ``above`` the frame's bottom (clear of their readouts); the holders."""
    labelled = [belt for belt in belts if belt.qd.tag_shape == "TAG"]
    if not height or not labelled:
        return []
    render = scene.render
    half_width = 0.5 * height * render.resolution_y / render.resolution_x
    if len(belts) == 1:
        return [add(scene, camera, labelled[0], 1 - margin - half_width, margin + 0.5 * height, height)]
    return [
        add(
            scene,
            camera,
            belt,
            viewpoint.frame_position(scene, camera, belt.parent.matrix_world.translation)[0],
            above + 0.5 * height,
            height,
        )
        for belt in labelled
    ]
