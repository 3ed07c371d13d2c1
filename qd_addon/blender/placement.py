"""Where new rigs go and how the viewport first sees them: clear of the scene's other rigs, and
framed from the paper's eyepoint (``presentation.eyepoint``)."""

from mathutils import Vector

from ..presentation import eyepoint

RIG_ROLES = ("ROOT", "DIRAC_RIG", "PATHS", "ROTATION_BALL")  # the top object of each kind of rig
GAP = 0.2  # between two rigs' bounding boxes, in scene units


def world_points(root):
    """Points of a rig in world space: every vertex of its meshes, the bounding box corners of
    its curves and texts (the root and every descendant)."""
    points = []
    for obj in (root, *root.children_recursive):
        if obj.type == "MESH":
            points += [obj.matrix_world @ vertex.co for vertex in obj.data.vertices]
        elif obj.type in {"CURVE", "FONT", "SURFACE"}:
            points += [obj.matrix_world @ Vector(corner) for corner in obj.bound_box]
    return points


def world_box(root):
    """(low, high) corners of the world-space bounding box of a rig; None for one with no geometry."""
    corners = world_points(root)
    if not corners:
        return None
    return (
        Vector(tuple(min(c[n] for c in corners) for n in range(3))),
        Vector(tuple(max(c[n] for c in corners) for n in range(3))),
    )


def overlaps(a, b, gap=GAP):
    """Whether the boxes (low, high) come within ``gap`` of each other on every axis."""
    return all(a[0][n] < b[1][n] + gap and b[0][n] < a[1][n] + gap for n in range(3))


def clear_shift(box, others, gap=GAP):
    """How far along +x ``box`` moves to stand clear of every box in ``others`` (0 if it is
    already): past each one it meets, in at most one step per other box."""
    shift = 0.0
    for _ in range(len(others) + 1):
        moved = (box[0] + Vector((shift, 0, 0)), box[1] + Vector((shift, 0, 0)))
        met = [other for other in others if overlaps(moved, other, gap)]
        if not met:
            return shift
        shift = max(other[1][0] for other in met) + gap - box[0][0]
    return shift


def move_clear_of_others(root, scene):
    """Move a newly added rig along +x until it stands clear of the scene's other rigs."""
    box = world_box(root)
    if box is None:
        return
    others = [world_box(obj) for obj in scene.objects if obj.qd.role in RIG_ROLES and obj != root]
    shift = clear_shift(box, [other for other in others if other is not None])
    if shift:
        root.location.x += shift


def view_from_eyepoint(view, root, lens=50.0, size=(16, 9), clear=None, margin=1.1):
    """Point a 3D view (its ``region_3d``) at a rig from the paper's eyepoint, the eye in the
    root's positive j-k quadrant, just far enough that every point of the rig (``world_points``)
    lies inside the view's ``clear`` part (x0, y0, x1, y1 in pixels of a view of ``size``, the
    part no sidebar or header covers; default all of it), ``margin`` to spare, and its middle in
    the middle of that part. ``lens`` in mm on a 36 mm sensor fitted to the view's longer side,
    as Blender's viewport has it."""
    width, height = size
    x0, y0, x1, y1 = clear or (0, 0, width, height)
    per_pixel = 18.0 / lens / (max(width, height) / 2)  # the tangent of the angle a pixel spans
    across, up = per_pixel * (x1 - x0) / 2, per_pixel * (y1 - y0) / 2
    low, high = world_box(root)
    centre = (low + high) / 2
    towards_eye = root.matrix_world.to_quaternion() @ Vector(eyepoint.direction())  # the root's frame is the paper's
    rotation = (-towards_eye).to_track_quat("-Z", "Y")
    to_view = rotation.inverted()
    distance = 0.0
    for point in world_points(root):
        x, y, z = to_view @ (point - centre)  # z: towards the eye
        distance = max(distance, z + abs(x) / across, z + abs(y) / up)
    distance *= margin
    shift = Vector((per_pixel * ((x0 + x1 - width) / 2), per_pixel * ((y0 + y1 - height) / 2), 0.0))
    view.view_perspective = "PERSP"
    view.view_rotation = rotation
    view.view_location = centre - rotation @ (distance * shift)  # the middle seen at the clear part's middle
    view.view_distance = distance
