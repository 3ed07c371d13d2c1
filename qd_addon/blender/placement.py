"""Where new rigs go and how the viewport first sees them: clear of everything else in the scene,
and framed from the paper's eyepoint (``presentation.eyepoint``).

A demonstrator takes the room of every place its belt and tag can reach (``core.belt.reach``),
whatever its state: placed clear of the other objects and framed that way, it stays clear of
them and inside the view through any program, the tag reaching -i as much as 1.
"""

import types

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..core import belt as core_belt
from ..presentation import eyepoint
from . import lookup, roles

RIG_ROLES = (roles.ROOT, roles.DIRAC_RIG, roles.PATHS, roles.ROTATION_BALL)  # the top object of each kind of rig
BELT_ROLES = (roles.BELT, roles.FOLLOWER)  # a demonstrator's belt, and one that follows an object
GAP = 0.2  # between two bounding boxes, in scene units
GEOMETRY = {"MESH", "CURVE", "SURFACE", "META", "FONT", "VOLUME", "POINTCLOUD", "CURVES", "GPENCIL", "GREASEPENCIL"}
MARKER_HALF_SIZE = 0.25  # the room a camera or a light takes, in scene units
AZIMUTHS = 24  # points on each ring of a demonstrator's reach
# Blender draws a perspective viewport with twice a camera's view plane (its
# CAMERA_PARAM_ZOOM_INIT_PERSP): its lens sees as a camera's does on a sensor twice the default
# 36 mm, across the region's longer side.
VIEWPORT_SENSOR = 72.0


def _transformed(matrix, points):
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    matrix = np.array(matrix, dtype=float)
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def mesh_points(obj):
    """The world positions of a mesh object's vertices (n, 3)."""
    vertices = obj.data.vertices
    local = np.empty(3 * len(vertices))
    vertices.foreach_get("co", local)
    return _transformed(obj.matrix_world, local)


def world_points(root):
    """Points of a rig in world space (n, 3): every vertex of its meshes, the bounding box corners
    of its curves and texts (the root and every descendant)."""
    points = [np.empty((0, 3))]
    for obj in (root, *root.children_recursive):
        if obj.type == "MESH":
            points.append(mesh_points(obj))
        elif obj.type in {"CURVE", "FONT", "SURFACE"}:
            points.append(box_corners(obj))
    return np.concatenate(points)


def tag_extent(belt):
    """How far the tag (its mesh: the plate and labels, or a solid) reaches from the belt's free
    end, in the belt's units; at least the belt's half width."""
    tag = lookup.tag_of(belt)
    extent = belt.qd.half_width
    if tag is not None and tag.type == "MESH" and len(tag.data.vertices):
        local = np.empty(3 * len(tag.data.vertices))
        tag.data.vertices.foreach_get("co", local)
        extent = max(extent, float(np.linalg.norm(local.reshape(-1, 3), axis=1).max()))
    return extent


def reach_points(belt):
    """Every place the belt and its tag can reach, whatever the state, as points in world space
    (n, 3) whose convex hull holds them: rings about the belt's k axis (``core.belt.reach``, at the
    belt's length), widened by the tag's extent (``tag_extent``)."""
    edges, radii = core_belt.reach()
    length, margin = belt.qd.length, tag_extent(belt)
    angles = np.linspace(0.0, 2.0 * np.pi, AZIMUTHS, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1) / np.cos(np.pi / AZIMUTHS)  # around the circle
    rings = []
    for n, radius in enumerate(radii):
        for k in (
            edges[n] * length - (margin if n == 0 else 0.0),
            edges[n + 1] * length + (margin if n == len(radii) - 1 else 0.0),
        ):
            flat = ring * (radius * length + margin)
            rings.append(np.column_stack([flat, np.full(AZIMUTHS, k)]))
    return _transformed(belt.matrix_world, np.concatenate(rings))


def extent_points(root):
    """Every place a rig can occupy (n, 3), in world space: for a demonstrator its stand and every
    place its belt and tag reach (``reach_points``); for another rig its points as they are."""
    belt = next((child for child in root.children if child.qd.role in BELT_ROLES), None)
    if belt is None:
        return world_points(root)
    parts = [mesh_points(root)] if root.type == "MESH" else []
    return np.concatenate(parts + [reach_points(belt)])


def _box(points):
    points = np.asarray(points)
    return (Vector(points.min(axis=0)), Vector(points.max(axis=0))) if len(points) else None


def world_box(root):
    """(low, high) corners of the world-space box of everything a rig can occupy (``extent_points``);
    None for one with no geometry."""
    return _box(extent_points(root))


def box_corners(obj):
    """The eight corners of an object's bounding box, in world space (8, 3)."""
    return _transformed(obj.matrix_world, [tuple(corner) for corner in obj.bound_box])


def _object_box(obj):
    """The world-space box an object other than a rig takes: its bounding box, or a small one
    around a camera or a light."""
    if obj.type in GEOMETRY:
        return _box(box_corners(obj))
    centre = obj.matrix_world.translation
    return centre - Vector((MARKER_HALF_SIZE,) * 3), centre + Vector((MARKER_HALF_SIZE,) * 3)


def occupied(scene, root):
    """The boxes of what else is in the scene (visible): each other rig's ``world_box``, and the
    bounding box of each object that belongs to no rig (the startup Cube, a camera, a light)."""
    mine = {root, *root.children_recursive}
    boxes = []
    for obj in scene.objects:
        if obj in mine or not obj.visible_get():
            continue
        if obj.qd.role in RIG_ROLES:
            box = world_box(obj)
        elif obj.qd.role == roles.NONE and (obj.type in GEOMETRY or obj.type in {"CAMERA", "LIGHT"}):
            box = _object_box(obj)
        else:
            continue  # a part of a rig, counted with its rig
        if box is not None:
            boxes.append(box)
    return boxes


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
    """Move a newly added rig along +x until everything it can occupy stands clear of everything
    else in the scene (``occupied``)."""
    bpy.context.view_layer.update()  # the world matrices of what was just added
    box = world_box(root)
    if box is None:
        return
    shift = clear_shift(box, occupied(scene, root))
    if shift:
        root.location.x += shift


def view_from_eyepoint(
    view, root, lens=50.0, size=(16, 9), clear=None, margin=1.1, points=None, sensor=VIEWPORT_SENSOR
):
    """Point a 3D view (its ``region_3d``) at a rig from the paper's eyepoint, the eye in the
    root's positive j-k quadrant, just far enough that ``points`` (default: everything the rig
    can occupy, ``extent_points``) lie inside the view's ``clear`` part (x0, y0, x1, y1 in pixels
    of a view of ``size``, the part no sidebar or header covers; default all of it), ``margin``
    to spare, and their middle in the middle of that part. ``lens`` in mm on a ``sensor`` mm wide
    sensor fitted to the view's longer side (default: as Blender's viewport sees, VIEWPORT_SENSOR)."""
    width, height = size
    x0, y0, x1, y1 = clear or (0, 0, width, height)
    per_pixel = 0.5 * sensor / lens / (max(width, height) / 2)  # the tangent of the angle a pixel spans
    across, up = per_pixel * (x1 - x0) / 2, per_pixel * (y1 - y0) / 2
    points = extent_points(root) if points is None else np.asarray(points, dtype=float)
    low, high = points.min(axis=0), points.max(axis=0)
    centre = Vector((low + high) / 2)
    towards_eye = root.matrix_world.to_quaternion() @ Vector(eyepoint.direction())  # the root's frame is the paper's
    rotation = (-towards_eye).to_track_quat("-Z", "Y")
    to_view = np.array(rotation.inverted().to_matrix(), dtype=float)
    x, y, z = ((points - np.array(centre)) @ to_view.T).T  # z: towards the eye
    distance = float(max(np.max(z + np.abs(x) / across), np.max(z + np.abs(y) / up))) * margin
    shift = Vector((per_pixel * ((x0 + x1 - width) / 2), per_pixel * ((y0 + y1 - height) / 2), 0.0))
    view.view_perspective = "PERSP"
    view.view_rotation = rotation
    view.view_location = centre - rotation @ (distance * shift)  # the middle seen at the clear part's middle
    view.view_distance = distance


def rigs(scene):
    """The scene's rigs (the top object of each: demonstrators' stands, Dirac rigs, paths), visible."""
    return [obj for obj in scene.objects if obj.qd.role in RIG_ROLES and obj.visible_get()]


def frame_camera(camera, roots, size, margin=1.1):
    """Point a camera object at ``roots`` from the paper's eyepoint (the first one's), every place
    they can occupy framed as ``view_from_eyepoint`` frames a view of ``size`` (width, height),
    through a 50 mm lens on a 36 mm sensor fitted to the longer side."""
    data = camera.data
    data.lens, data.sensor_width, data.sensor_fit = 50.0, 36.0, "AUTO"
    view = types.SimpleNamespace()
    points = np.concatenate([extent_points(root) for root in roots])
    view_from_eyepoint(view, roots[0], data.lens, size, margin=margin, points=points, sensor=data.sensor_width)
    eye = view.view_location + view.view_rotation @ Vector((0.0, 0.0, view.view_distance))
    camera.matrix_world = Matrix.Translation(eye) @ view.view_rotation.to_matrix().to_4x4()
    data.clip_end = max(data.clip_end, 4.0 * view.view_distance)
