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
without the add-on, and it follows the camera when the camera moves.
"""

import bpy
from mathutils import Matrix, Vector

from qd_addon.blender import lookup, materials

from . import viewpoint

DISTANCE = 0.5  # from the camera, in front of everything in the scene
SPAN = 5.0  # the inset's side in belt half-widths: the tag (3.6 by 3) turning about its centre fits
# The view from above in the paper's coordinates: the picture's right is i, its up -k, towards the camera j.
BACKDROP = (0.45, 0.47, 0.52, 1.0)  # flat (lit by nothing): one grey in every engine, the dark tag clear on it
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
    farther = 0.6 * SPAN * rho * size.z / DISTANCE  # behind the turning tag, along the ray: centred in view
    backdrop = _object(
        scene,
        f"QD Inset Backdrop {belt.name}",
        _square(SPAN * rho),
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


def _square(side):
    mesh = bpy.data.meshes.new("QD Inset Backdrop")
    half = 0.5 * side
    mesh.from_pydata([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)], [], [(0, 1, 2, 3)])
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
