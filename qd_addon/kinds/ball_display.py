"""The rotation ball in the viewport: the tag's rotations as points of the ball of radius pi.

A rotation ball follows one demonstrator (its ``qd.ball_source``) and draws the rotations its tag
takes over the belt's keyed frames in the ball of ``core.rotation_ball``: the rotation by theta
about n is the point theta n, the surface (theta = pi) has its antipodal points identified, and
the path jumps to the antipode each time the tag's q crosses q0 = 0 of S^3, so a loop from 1
shrinks exactly when it jumps an even number of times. The ball is drawn as a see-through sphere
of radius RADIUS (pi) with its i, j and k axes and the i-k great circle, turned as the
demonstrator's stand is (its i, j, k are the stand's).

The path is one mesh, built again only when the belt's keys change (``signature``): a polyline a
piece between jumps (each ends at its exit through the surface, the next begins at the antipode)
and a loose vertex at each exit and entry, every vertex carrying the scene frame at which the
tag reaches it (``REACHED``). A Geometry Nodes modifier (``reveal_group``) keeps the vertices
reached by the scene's frame, draws the polylines as tubes and the jumps as dots, so the path so
far follows the frame in the viewport and in every engine, with no handler, and needs nothing of
the add-on in a baked file. A marker stands at the tag's rotation: ``refresh`` moves it every
frame (a kind of driven object, see ``handlers``).
"""

import hashlib
import math

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..blender import animation, lookup, materials, meshes, objects, roles
from ..core import belt as core_belt
from ..core import quat, rotation_ball

ROLE = roles.ROTATION_BALL
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (
        roles.ROTATION_BALL,
        "Rotation Ball",
        "The tag's rotations in the ball of radius pi, antipodes of its surface one",
        14,
    ),
    (roles.BALL_PATH, "Ball Path", "The path of a rotation ball, revealed up to the current frame", 15),
    (roles.BALL_MARKER, "Ball Marker", "The marker at the tag's rotation in a rotation ball", 16),
)
STAMPED = False
RADIUS = 0.5  # the ball's radius, pi, in the display's own units
PATH_RADIUS = 0.024 * RADIUS  # the path's tube
JUMP_RADIUS = 0.06 * RADIUS  # the dots at each exit and entry
MARKER_RADIUS = 0.09 * RADIUS
LINE_RADIUS = 0.006 * RADIUS  # the axes' and the great circle's
REACHED, JUMP = "qd_reached", "qd_jump"  # the path's point attributes: the frame a vertex is reached at; exit or entry
SIGNATURE = "qd_signature"  # on the path's mesh: the keys it was built from
REVEAL = "QD Rotation Ball Reveal"
PATH_COLOUR = (0.32, 0.015, 0.26, 1.0)  # a deep magenta, apart from the axes' red, green and blue
JUMP_COLOUR = (0.55, 0.1, 0.0, 1.0)  # a dark orange, 3:1 on the backdrop: where the path leaves and comes back
MARKER_COLOUR = (0.02, 0.02, 0.025, 1.0)
OUTLINE_COLOUR = (0.07, 0.08, 0.1, 1.0)  # the inset's and the pages' outline: a dark slate, 5:1 on the backdrop
SHELL_COLOUR = (0.75, 0.8, 0.9, 0.15)
CIRCLE_COLOUR = (0.45, 0.5, 0.6, 1.0)
# The labels: (text, where along the stand's axes, in radii; size in radii).
LABELS = (("i", (1.2, 0.0, 0.0), 0.26), ("j", (0.0, 1.2, 0.0), 0.26), ("k", (0.0, 0.0, 1.22), 0.26))
_paths = {}  # signature: (frames, BallPath), the latest few


def find(scene, belt):
    """The scene's rotation ball following ``belt``, or None."""
    return next((obj for obj in scene.objects if obj.qd.role == ROLE and obj.qd.ball_source == belt), None)


def parts(ball):
    """(path, marker) children of a ball, by role."""
    found = lookup.children_by_role(ball)
    return found.get(roles.BALL_PATH), found.get(roles.BALL_MARKER)


# --- the tag's rotations -------------------------------------------------------------------------


def _keyed(belt):
    """The F-curves the belt's geodesic is read from (``animation.geodesic_at``: its w and its
    q), in a fixed order, and the scene frames they key (the first keyframe's to the last's,
    whole frames), or None unkeyed."""
    curves = [curve for _, curve in sorted(animation.state_fcurves(belt).items())]
    keyed = [curve.keyframe_points for curve in curves if len(curve.keyframe_points)]
    if not keyed:
        return curves, None
    first, last = min(points[0].co[0] for points in keyed), max(points[-1].co[0] for points in keyed)
    return curves, np.arange(math.floor(first), math.ceil(last) + 1)


def signature(belt):
    """A digest of what the belt's tag does: the keys of the F-curves its geodesic is read from
    (or its state, unkeyed)."""
    digest = hashlib.blake2b(digest_size=16)
    curves, frames = _keyed(belt)
    for curve in curves:
        points = curve.keyframe_points
        keys = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get("co", keys)
        digest.update(f"{curve.data_path}[{curve.array_index}] {curve.mute} {len(points)}".encode())
        digest.update(keys.tobytes())
    if frames is None:
        digest.update(np.array(belt.qd.w, dtype=np.float64).tobytes())
    return digest.hexdigest()


def tag_rotations(belt, frames):
    """The tag's quaternions q = e^w (eq. 13's end) at ``frames``, from the belt's keyed geodesic."""
    w = np.array([core_belt.as_belt_state(animation.geodesic_at(belt, frame)) for frame in frames], dtype=float)
    return quat.exp(w)


def ball_path(belt, key=None):
    """(frames, ``core.rotation_ball.BallPath``) of the belt's keyed frames (frames None and one
    point, its state, unkeyed), kept for the latest belts' keys (``key``: its ``signature``, if known)."""
    key = signature(belt) if key is None else key
    if key not in _paths:
        _, frames = _keyed(belt)
        q = quat.exp(core_belt.as_belt_state(belt.qd.w))[None] if frames is None else tag_rotations(belt, frames)
        _paths[key] = frames, rotation_ball.path(q)
        while len(_paths) > 8:
            del _paths[next(iter(_paths))]
    return _paths[key]


def point_at(belt, frame, key=None):
    """The ball's point (axis times angle) of the tag at ``frame``: the path's at a keyed frame,
    its ends' before and after the keys, between frames on the side the path was on (``key``:
    see ``ball_path``)."""
    frames, found = ball_path(belt, key)
    if frames is None:
        return found.points[0]
    if frame <= frames[0] or frame >= frames[-1]:
        return found.points[0 if frame <= frames[0] else -1]
    before = int(math.floor(frame)) - int(frames[0])
    if frame == math.floor(frame):
        return found.points[before]
    step = rotation_ball.path([found.representatives[before], tag_rotations(belt, [frame])[0]])
    return step.points[1]


# --- the path's mesh -----------------------------------------------------------------------------


def path_geometry(frames, found):
    """The path's mesh for a ``BallPath`` of samples at ``frames``: (vertices (v, 3) in the ball's
    units, edges (e, 2), the frame each vertex is reached at (v,), whether it marks a jump (v,)).

    Each piece between jumps is a polyline of its samples (a sample at the point of the one
    before, a hold, left out), ending at its exit and the next beginning at the exit's
    antipode, both reached at the crossing's frame; after the polylines, a loose vertex at each
    exit and each entry marks the jump.
    """
    points, crossings = found.points, found.crossings
    moved = np.ones(len(points), dtype=bool)
    moved[1:] = np.any(points[1:] != points[:-1], axis=1)
    moved[crossings] = True
    bounds = [0, *crossings.tolist(), len(points)]
    vertices, reached, edges = [], [], []
    for n, (start, end) in enumerate(zip(bounds, bounds[1:])):
        indices = start + np.flatnonzero(moved[start:end])
        piece = [points[indices]]
        times = [frames[indices]]
        if n > 0:
            piece.insert(0, -found.exits[n - 1 : n])
            times.insert(0, frames[start : start + 1])
        if n < len(crossings):
            piece.append(found.exits[n : n + 1])
            times.append(frames[end : end + 1])
        piece = np.concatenate(piece)
        first = sum(map(len, vertices))
        edges.append(np.stack([np.arange(first, first + len(piece) - 1), np.arange(first + 1, first + len(piece))], 1))
        vertices.append(piece)
        reached.append(np.concatenate(times))
    jumps = np.concatenate([found.exits, -found.exits])
    vertices.append(jumps)
    reached.append(np.tile(frames[crossings], 2))
    jump = np.concatenate([np.zeros(sum(map(len, vertices[:-1])), dtype=bool), np.ones(len(jumps), dtype=bool)])
    scale = RADIUS / math.pi
    return scale * np.concatenate(vertices), np.concatenate(edges).astype(np.int32), np.concatenate(reached), jump


EVER = -(2.0**20)  # before every frame Blender has (MINAFRAME is -1048574): an unkeyed state's point


def _write_path(mesh, frames, found):
    vertices, edges, reached, jump = path_geometry(np.array([EVER]) if frames is None else frames, found)
    mesh.clear_geometry()
    mesh.from_pydata(vertices.tolist(), edges.tolist(), [])
    for name, kind, values in ((REACHED, "FLOAT", reached.astype(np.float32)), (JUMP, "BOOLEAN", jump)):
        attribute = mesh.attributes.get(name) or mesh.attributes.new(name, kind, "POINT")
        attribute.data.foreach_set("value", values)
    mesh.update()


def reveal_group():
    """The Geometry Nodes group of a ball's path (made once per file): the vertices reached by
    the scene's frame (REACHED <= frame), their edges as tubes of PATH_RADIUS, the jumps' as
    dots of JUMP_RADIUS, each in its material."""
    return meshes.geometry_group(REVEAL, _reveal_nodes)


def _reveal_nodes(tree, group_in, group_out):
    nodes, links = tree.nodes, tree.links
    reached = nodes.new("GeometryNodeInputNamedAttribute")
    reached.data_type, reached.inputs["Name"].default_value = "FLOAT", REACHED
    later = nodes.new("ShaderNodeMath")
    later.operation = "GREATER_THAN"
    links.new(reached.outputs["Attribute"], later.inputs[0])
    links.new(nodes.new("GeometryNodeInputSceneTime").outputs["Frame"], later.inputs[1])
    delete = nodes.new("GeometryNodeDeleteGeometry")
    delete.domain = "POINT"
    links.new(group_in.outputs[0], delete.inputs["Geometry"])
    links.new(later.outputs["Value"], delete.inputs["Selection"])
    to_curve, to_mesh = nodes.new("GeometryNodeMeshToCurve"), nodes.new("GeometryNodeCurveToMesh")
    profile = nodes.new("GeometryNodeCurvePrimitiveCircle")
    profile.inputs["Resolution"].default_value, profile.inputs["Radius"].default_value = 8, PATH_RADIUS
    links.new(delete.outputs["Geometry"], to_curve.inputs["Mesh"])
    links.new(to_curve.outputs["Curve"], to_mesh.inputs["Curve"])
    links.new(profile.outputs["Curve"], to_mesh.inputs["Profile Curve"])
    jump = nodes.new("GeometryNodeInputNamedAttribute")
    jump.data_type, jump.inputs["Name"].default_value = "BOOLEAN", JUMP
    dot = nodes.new("GeometryNodeMeshUVSphere")
    dot.inputs["Segments"].default_value, dot.inputs["Rings"].default_value = 16, 8
    dot.inputs["Radius"].default_value = JUMP_RADIUS
    dots = nodes.new("GeometryNodeInstanceOnPoints")
    links.new(delete.outputs["Geometry"], dots.inputs["Points"])
    links.new(jump.outputs["Attribute"], dots.inputs["Selection"])
    links.new(dot.outputs["Mesh"], dots.inputs["Instance"])
    realize = nodes.new("GeometryNodeRealizeInstances")
    links.new(dots.outputs["Instances"], realize.inputs["Geometry"])
    join = nodes.new("GeometryNodeJoinGeometry")
    for source, colour, name in ((to_mesh, PATH_COLOUR, "Path"), (realize, JUMP_COLOUR, "Jump")):
        painted = nodes.new("GeometryNodeSetMaterial")
        painted.inputs["Material"].default_value = materials.flat(f"QD Ball {name}", colour)
        links.new(source.outputs[0], painted.inputs["Geometry"])
        links.new(painted.outputs["Geometry"], join.inputs["Geometry"])
    links.new(join.outputs["Geometry"], group_out.inputs[0])


# --- the kind ------------------------------------------------------------------------------------


def refresh(ball, frame=None):
    """Build the path again if the source's keys changed, and move the marker to the tag's
    rotation at ``frame`` (None: the scene's current frame); the marker's point (axis times angle)."""
    source = ball.qd.ball_source
    path, marker = parts(ball)
    if source is None or path is None:
        return None
    key = signature(source)
    if path.data.get(SIGNATURE) != key:
        _write_path(path.data, *ball_path(source, key))
        path.data[SIGNATURE] = key
    point = point_at(source, bpy.context.scene.frame_current if frame is None else frame, key)
    if marker is not None:
        marker.matrix_basis = Matrix.Translation(Vector(point * (RADIUS / math.pi)))
    return tuple(float(c) for c in point)


def shape_state(ball, frame=None):
    """None: the path's mesh changes with the keys, not the frame (its modifier reveals it)."""
    return None


def mesh_shapes(ball, state):
    """None of a ball's meshes changes shape from frame to frame."""
    return {}


def bake_targets(ball):
    """What baking keeps of a ball: the marker, which moves (the path reveals itself)."""
    _, marker = parts(ball)
    return [], [marker] if marker is not None else []


def written(ball):
    """The objects whose mesh ``refresh`` writes (when the source's keys changed): the path."""
    path, _ = parts(ball)
    return [path] if path is not None else []


def _line(collection, root, name, points, mat, closed=False):
    """A thin tube along ``points`` (the ball's units): an axis, the great circle."""
    mesh = meshes.tube(bpy.data.meshes.new(name), points, LINE_RADIUS, segments=6, closed=closed)
    mesh.materials.append(mat)
    return objects.link(collection, name, mesh, root, roles.PART)


def add_ball(context, belt, location, labels=True):
    """A rotation ball following ``belt`` at ``location`` (world), turned as its stand is, with
    the stand-facing plated labels i, j, k unless ``labels`` is False; its root."""
    collection = context.collection
    root = objects.link(collection, "Rotation Ball", None, None, ROLE)
    stand = (belt.parent or belt).matrix_world
    root.matrix_world = Matrix.LocRotScale(Vector(location), stand.to_quaternion(), None)
    root.empty_display_size = 0.1
    root.qd.ball_source = belt
    objects.shell_sphere(collection, "Ball Shell", root, RADIUS, SHELL_COLOUR, 0.3, roles.PART)
    angles = np.linspace(0.0, 2.0 * np.pi, 96, endpoint=False)
    circle = RADIUS * np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    _line(collection, root, "Ball i-k Circle", circle, materials.material("QD Ball Circle", CIRCLE_COLOUR), closed=True)
    for axis, direction in zip("ijk", np.eye(3)):
        mat = materials.material(f"QD Axis {axis}", materials.AXIS_COLOURS[axis])
        _line(collection, root, f"Ball {axis} Axis", RADIUS * np.linspace(-direction, direction, 2), mat)
    path = objects.link(collection, "Ball Path", bpy.data.meshes.new("Ball Path"), root, roles.BALL_PATH)
    path.modifiers.new("QD Reveal", "NODES").node_group = reveal_group()
    marker_mesh = meshes.uv_sphere(bpy.data.meshes.new("Ball Marker"), MARKER_RADIUS, rings=8, segments=16)
    marker_mesh.materials.append(materials.flat("QD Ball Marker", MARKER_COLOUR))
    objects.link(collection, "Ball Marker", marker_mesh, root, roles.BALL_MARKER)
    if labels:
        objects.plated_labels(
            collection,
            root,
            "Ball",
            [(body, [RADIUS * c for c in place], RADIUS * size) for body, place, size in LABELS],
        )
    refresh(root)
    return root


def remove(ball):
    """Remove a ball and its parts, with their data that nothing else uses."""
    for obj in [*ball.children_recursive, ball]:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            (bpy.data.meshes if isinstance(data, bpy.types.Mesh) else bpy.data.curves).remove(data)
