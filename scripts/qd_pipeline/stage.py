"""Staging a demonstrator scene for rendering: camera, lights, world, floor and engine.

The camera stands in the positive j-k quadrant of the paper's coordinates (section 2.2),
above and in front of the belt, so the belt's two faces and the tag's labels read clearly;
readouts and captions are turned to face it.
"""

import math
from dataclasses import dataclass

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Matrix, Vector

from qd_addon.materials import material

ENGINES = ("cycles", "eevee", "workbench")
BACKGROUND = (0.8, 0.82, 0.86)


def engine_id(engine):
    """Blender's identifier for an engine name (EEVEE was 'BLENDER_EEVEE_NEXT' in 4.2 to 4.5)."""
    if engine == "eevee":
        engines = bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items.keys()
        return "BLENDER_EEVEE" if "BLENDER_EEVEE" in engines else "BLENDER_EEVEE_NEXT"
    return {"cycles": "CYCLES", "workbench": "BLENDER_WORKBENCH"}[engine]


@dataclass(frozen=True)
class Look:
    """Where the camera looks, in the paper's coordinates of the first demonstrator's root. The
    default frames the tour (every kind of move) clear of its captions, readout and inset."""

    target: tuple = (0.354, -0.179, 0.44)
    distance: float = 4.327
    elevation: float = 0.48  # radians above the i-k plane, towards +j
    azimuth: float = 0.28  # radians from +k towards +i
    lens: float = 42.0
    inset: float = 0.22  # the tag inset's height in the frame's (0: none; see ``inset``)


def paper_to_world(point):
    """The paper's (i, j, k) to Blender's world for a root at the origin: i -> x, j -> z, k -> -y."""
    x, y, z = point
    return Vector((x, -z, y))


def camera_matrix(look, turn=0.0):
    """The camera's world matrix for ``look``, turned ``turn`` radians further about the paper's
    j axis through the target (positive from +k towards +i)."""
    target, azimuth = Vector(look.target), look.azimuth + turn
    direction = Vector((math.cos(look.elevation) * math.sin(azimuth), math.sin(look.elevation),
                        math.cos(look.elevation) * math.cos(azimuth)))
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


ORBIT_SWING = 0.2  # radians either side of the look's azimuth
ORBIT_PERIOD = 10.0  # seconds of holding for one swing there and back


def hold_frames(lesson, last):
    """The scene frame ranges [a, b) in which a lesson (``core.pacing.Timeline``, frame 0 at the
    scene's frame 1) dwells on a state, the end held up to the scene's ``last`` frame, adjacent
    ranges joined; none without a lesson (the Dirac belts move throughout)."""
    if lesson is None:
        return []
    ranges = [(1 + s.still, 1 + s.end) for s in lesson.segments if s.end > s.still] + [(1 + lesson.frames, last + 1)]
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
    """Key the camera's slow swing about ``look`` within ``holds`` (see ``orbit_turns``); between
    holds it stays where the last hold left it."""
    camera.rotation_mode = "QUATERNION"
    previous = camera.matrix_world.to_quaternion()
    for frame, turn in orbit_turns(holds, fps).items():
        location, rotation, _ = camera_matrix(look, turn).decompose()
        rotation.make_compatible(previous)  # no flip of sign between keys
        camera.location, camera.rotation_quaternion = location, rotation
        previous = camera.rotation_quaternion.copy()
        camera.keyframe_insert("location", frame=frame)
        camera.keyframe_insert("rotation_quaternion", frame=frame)


def _light(scene, name, kind, energy, location, target, size=1.0):
    light = bpy.data.lights.new(name, kind)
    light.energy = energy
    if kind == "AREA":
        light.size = size
    obj = bpy.data.objects.new(name, light)
    scene.collection.objects.link(obj)
    obj.location = location
    obj.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    return obj


def add_lights_and_world(scene, floor_height=-1.0, floor=True):
    """A key, a fill and a rim light, a soft grey world and (optionally) a floor that catches
    shadows. Workbench lights from the view, which leaves a floor dim: leave it out there."""
    centre = (0.0, -0.5, 0.0)
    _light(scene, "QD Key", "AREA", 150.0, (2.2, -2.8, 3.2), centre, size=2.5)
    _light(scene, "QD Fill", "AREA", 45.0, (-2.8, -1.8, 1.2), centre, size=3.0)
    _light(scene, "QD Rim", "AREA", 70.0, (0.5, 2.5, 2.0), centre, size=2.0)
    world = bpy.data.worlds.new("QD World")
    world.color = BACKGROUND
    if getattr(world, "node_tree", None) is None:
        world.use_nodes = True
    background = next(node for node in world.node_tree.nodes if node.type == "BACKGROUND")
    background.inputs["Color"].default_value = (*BACKGROUND, 1.0)
    background.inputs["Strength"].default_value = 0.35
    scene.world = world
    if not floor:
        return
    floor_mesh = bpy.data.meshes.new("QD Floor")
    floor_mesh.from_pydata([(-8, -8, 0), (8, -8, 0), (8, 8, 0), (-8, 8, 0)], [], [(0, 1, 2, 3)])
    floor = bpy.data.objects.new("QD Floor", floor_mesh)
    floor.location.z = floor_height
    scene.collection.objects.link(floor)
    floor_mesh.materials.append(material("QD Floor", (1.0, 1.0, 1.0, 1.0), roughness=0.9))


def pin_to_view(obj, scene, camera, x, y, height, em=1.0, shift=0.0, distance=2.0):
    """Place a text in the camera's view at (x, y) of the frame (0..1 from the bottom left),
    facing the camera, its characters (``em`` object units high) scaled to ``height`` of the
    frame's height and moved ``shift`` ems to the right. It hangs from the camera, so it stays
    in place when the camera moves."""
    render = scene.render
    half_width = distance * 0.5 * camera.data.sensor_width / camera.data.lens
    half_height = half_width * render.resolution_y / render.resolution_x
    scale = height * 2 * half_height / em
    point = Vector(((2 * x - 1) * half_width + shift * em * scale, (2 * y - 1) * half_height, -distance))
    obj.parent = camera
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = Matrix.Translation(point) @ Matrix.Scale(scale, 4)


def frame_position(scene, camera, world_point):
    """(x, y) of a world point in the camera's frame, 0..1 from the bottom left."""
    x, y, _ = world_to_camera_view(scene, camera, world_point)
    return x, y


def caption(scene, camera, body, size=0.055):
    """A title such as 'k^2 = (-k)^2' across the top of the frame."""
    curve = bpy.data.curves.new("QD Caption", type="FONT")
    curve.body = body
    curve.size = 0.1
    curve.align_x = "CENTER"
    curve.align_y = "TOP"
    curve.materials.append(material("QD Caption", (0.05, 0.05, 0.08, 1.0), roughness=0.7))
    obj = bpy.data.objects.new("QD Caption", curve)
    scene.collection.objects.link(obj)
    pin_to_view(obj, scene, camera, 0.5, 0.95, size, em=curve.size)
    return obj


def configure_engine(scene, engine, samples, resolution, fps):
    render = scene.render
    render.engine = engine_id(engine)
    render.resolution_x, render.resolution_y = resolution
    render.resolution_percentage = 100
    render.fps = fps
    render.film_transparent = False
    scene.view_settings.view_transform = "Standard" if engine == "workbench" else "AgX"
    if engine == "cycles":
        scene.cycles.samples = samples
        scene.cycles.use_denoising = samples >= 16
        scene.cycles.device = "CPU"
        scene.cycles.max_bounces = 4
    elif engine == "eevee":
        scene.eevee.taa_render_samples = samples
    else:
        aa = {1: "OFF", 2: "FXAA", 5: "5", 8: "8", 11: "11", 16: "16", 32: "32"}
        scene.display.render_aa = aa[max(level for level in aa if level <= max(samples, 1))]
        shading = scene.display.shading
        shading.light = "STUDIO"
        shading.color_type = "MATERIAL"
        shading.show_shadows = True
        shading.shadow_intensity = 0.35
        shading.show_cavity = True
        shading.cavity_type = "WORLD"
        shading.background_type = "WORLD"
        scene.display.light_direction = (0.45, -0.5, 0.75)
