"""The camera: where it stands (a preset's ``Look``), its slow orbit while a state is held, and
texts pinned to its view.

The camera stands in the positive j-k quadrant of the paper's coordinates (section 2.2),
above and in front of the belt, so the belt's two faces and the tag's labels read clearly;
readouts and captions are turned to face it.
"""

import math
from dataclasses import dataclass, replace

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Matrix, Vector

from ..presentation import eyepoint

# A little above the paper's eyepoint (``eyepoint.ELEVATION``): the belt along k, at q = 1 and
# at every turn, stands taller in the frame, and its two faces still read.
MOVIE_ELEVATION = 0.62


@dataclass(frozen=True)
class Look:
    """Where the camera looks, in the paper's coordinates of the first demonstrator's root. The
    default frames the tour (every kind of move) clear of its captions, readout and inset."""

    target: tuple = (0.38, -0.223, 0.557)
    distance: float = 3.431
    elevation: float = MOVIE_ELEVATION  # radians above the i-k plane, towards +j
    azimuth: float = eyepoint.AZIMUTH  # radians from +k towards +i
    lens: float = 42.0
    inset: float = 0.22  # the tag inset's height in the frame's (0: none; see ``inset``)


def paper_to_world(point):
    """The paper's (i, j, k) to Blender's world for a root at the origin (``eyepoint.paper_to_world``)."""
    return Vector(eyepoint.paper_to_world(point))


def camera_matrix(look, turn=0.0):
    """The camera's world matrix for ``look``, turned ``turn`` radians further about the paper's
    j axis through the target (positive from +k towards +i)."""
    target, azimuth = Vector(look.target), look.azimuth + turn
    direction = Vector(eyepoint.direction(look.elevation, azimuth))
    location = paper_to_world(target + look.distance * direction)
    rotation = (paper_to_world(target) - location).to_track_quat("-Z", "Y")
    return Matrix.LocRotScale(location, rotation, None)


def add_camera(scene, look):
    camera = bpy.data.objects.new("QD Camera", bpy.data.cameras.new("QD Camera"))
    scene.collection.objects.link(camera)
    camera.data.lens = look.lens
    camera.matrix_world = camera_matrix(look)
    scene.camera = camera
    return camera


ORBIT_SWING = 0.15  # radians either side of the look's azimuth
ORBIT_PULL_BACK = 1.2  # the orbiting camera's distance from the target, in the look's distances


ORBIT_PERIOD = 10.0  # seconds of holding for one swing there and back


def hold_frames(schedule, last):
    """The scene frame ranges [a, b) in which a schedule (``presentation.pacing.Schedule``, frame 0 at the
    scene's frame 1) dwells on a state, the end held up to the scene's ``last`` frame, adjacent
    ranges joined; none without a schedule (the Dirac belts move throughout)."""
    if schedule is None:
        return []
    ranges = [(1 + s.still, 1 + s.end) for s in schedule.segments if s.end > s.still] + [
        (1 + schedule.frames, last + 1)
    ]
    joined = []
    for a, b in sorted(ranges):
        if joined and a <= joined[-1][1]:
            joined[-1] = (joined[-1][0], max(b, joined[-1][1]))
        elif b > a:
            joined.append((a, b))
    return joined


def orbit_turns(holds, fps, swing=ORBIT_SWING, period=ORBIT_PERIOD):
    """{frame: turn} for the frames of the holds: a slow swing about the look, swing * sin(2 pi
    tau / period), where tau, the time held so far, advances only within the holds and eases in
    and out of each (its rate 2 sin^2 of the way through the hold), so the camera never jerks
    and stands still while the demonstrator moves."""
    turns, held = {}, 0.0
    for a, b in holds:
        for frame in range(a, b):
            held += 2 * math.sin(math.pi * (frame - a + 0.5) / (b - a)) ** 2 / fps
            turns[frame] = swing * math.sin(2 * math.pi * held / period)
    return turns


def orbit(camera, look, holds, fps):
    """Key the camera's slow swing about ``look`` within ``holds`` (see ``orbit_turns``), a little
    farther than the look (ORBIT_PULL_BACK); between holds it stays where the last hold left it."""
    camera.rotation_mode = "QUATERNION"
    previous = camera.matrix_world.to_quaternion()
    farther = replace(look, distance=ORBIT_PULL_BACK * look.distance)  # the swing's sweep stays in the frame
    for frame, turn in orbit_turns(holds, fps).items():
        location, rotation, _ = camera_matrix(farther, turn).decompose()
        rotation.make_compatible(previous)  # no flip of sign between keys
        camera.location, camera.rotation_quaternion = location, rotation
        previous = camera.rotation_quaternion.copy()
        camera.keyframe_insert("location", frame=frame)
        camera.keyframe_insert("rotation_quaternion", frame=frame)


def view_half_height(scene, camera, distance):
    """Half the height of the camera's view ``distance`` in front of it, in scene units (the
    sensor fitted to the frame's width)."""
    render = scene.render
    return distance * 0.5 * camera.data.sensor_width / camera.data.lens * render.resolution_y / render.resolution_x


def pin_to_view(obj, scene, camera, x, y, height, em=1.0, shift=0.0, distance=2.0):
    """Place a text in the camera's view at (x, y) of the frame (0..1 from the bottom left),
    facing the camera, its characters (``em`` object units high) scaled to ``height`` of the
    frame's height and moved ``shift`` ems to the right. It hangs from the camera, so it stays
    in place when the camera moves."""
    render = scene.render
    half_height = view_half_height(scene, camera, distance)
    half_width = half_height * render.resolution_x / render.resolution_y
    scale = height * 2 * half_height / em
    point = Vector(((2 * x - 1) * half_width + shift * em * scale, (2 * y - 1) * half_height, -distance))
    obj.parent = camera
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = Matrix.Translation(point) @ Matrix.Scale(scale, 4)


def frame_position(scene, camera, world_point):
    """(x, y) of a world point in the camera's frame, 0..1 from the bottom left."""
    x, y, _ = world_to_camera_view(scene, camera, world_point)
    return x, y


AXIS_DIRECTIONS = {"i": (1.0, 0.0, 0.0), "j": (0.0, 1.0, 0.0), "k": (0.0, 0.0, 1.0)}
LABEL_GAP = 0.2  # between an arrow's tip and its label, in the label's heights


def face_axis_labels(scene, camera, gap=LABEL_GAP):
    """Turn each i, j, k axis label (a vertex group "QD Axis Label i"... of a stand's or a Dirac
    rig's axes, built facing the mesh's +z with its up along +y: ``demonstrator_rig.axes``) to
    face the camera, upright in its view, and move it beyond its arrow's tip along the arrow as the
    camera sees it, ``gap`` label heights clear of the tip: from any preset's view every label
    reads whole and none runs into an arrow. The labels keep their size and their shapes."""
    for obj in scene.objects:
        labels = {group.index: group.name[-1] for group in obj.vertex_groups if group.name.startswith("QD Axis Label ")}
        if obj.type != "MESH" or not labels:
            continue
        mesh = obj.data
        positions = np.array([vertex.co for vertex in mesh.vertices])
        view = (obj.matrix_world.inverted() @ camera.matrix_world).to_3x3()
        right, up, back = (np.array(view.col[n]) / np.linalg.norm(view.col[n]) for n in range(3))
        members = {name: [] for name in labels.values()}
        for vertex in mesh.vertices:
            for element in vertex.groups:
                if element.group in labels:
                    members[labels[element.group]].append(vertex.index)
        for name, indices in members.items():
            arrow = _arrow_vertices(obj, name, set(indices))
            if not indices or not len(arrow):
                continue
            direction = np.array(AXIS_DIRECTIONS[name])
            tip = positions[arrow][np.argmax(positions[arrow] @ direction)]
            seen = direction - (direction @ back) * back  # the arrow's direction in the camera's view
            seen = seen / np.linalg.norm(seen) if np.linalg.norm(seen) > 0.2 else up
            label = positions[indices]
            low, high = label.min(axis=0), label.max(axis=0)
            centre, half = 0.5 * (low + high), 0.5 * (high - low)  # in the label's own frame: x right, y up
            reach = abs(seen @ right) * half[0] + abs(seen @ up) * half[1]
            placed = tip + seen * (reach + gap * 2 * half[1])
            offsets = label - centre
            positions[indices] = placed + np.outer(offsets[:, 0], right) + np.outer(offsets[:, 1], up)
        mesh.vertices.foreach_set("co", positions.astype(np.float32).ravel())
        mesh.update()


def _arrow_vertices(obj, name, label):
    """The vertices of the arrow of axis ``name`` in ``obj``'s mesh: those of its faces in the
    axis's material, its label's left out."""
    slots = [
        n for n, slot in enumerate(obj.material_slots) if slot.material and slot.material.name == f"QD Axis {name}"
    ]
    faces = [polygon for polygon in obj.data.polygons if polygon.material_index in slots]
    return np.array(sorted({index for polygon in faces for index in polygon.vertices} - label), dtype=int)
