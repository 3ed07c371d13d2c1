"""Staging a demonstrator scene for rendering: camera, lights, backdrop and engine.

The camera stands in the positive j-k quadrant of the paper's coordinates (section 2.2),
above and in front of the belt, so the belt's two faces and the tag's labels read clearly;
readouts and captions are turned to face it.
"""

import math
from dataclasses import dataclass

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Matrix, Vector


ENGINES = ("cycles", "eevee", "workbench")
BACKGROUND = (0.8, 0.82, 0.86)  # the backdrop (scene linear): sRGB 0.91 to 0.93 under the Standard view
SKY, SKY_STRENGTH = (1.0, 1.0, 1.0), 0.45  # the world's light on the objects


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


def add_lights_and_world(scene):
    """A key, a fill and a rim light, and a world that the camera sees as the plain backdrop
    BACKGROUND (the colour Workbench shows too) while it lights the scene as a dimmer, neutral sky.

    No floor: a floor's horizon crosses the frame and a pale tag vanishes against it; the plain
    backdrop keeps everything against one known colour, so contrast can be chosen (and tested).
    """
    centre = (0.0, -0.5, 0.0)
    _light(scene, "QD Key", "AREA", 110.0, (2.2, -2.8, 3.2), centre, size=2.5)
    _light(scene, "QD Fill", "AREA", 35.0, (-2.8, -1.8, 1.2), centre, size=3.0)
    _light(scene, "QD Rim", "AREA", 50.0, (0.5, 2.5, 2.0), centre, size=2.0)
    world = bpy.data.worlds.new("QD World")
    world.color = BACKGROUND
    if getattr(world, "node_tree", None) is None:
        world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    sky = next(node for node in nodes if node.type == "BACKGROUND")
    sky.inputs["Color"].default_value = (*SKY, 1.0)
    sky.inputs["Strength"].default_value = SKY_STRENGTH
    backdrop = nodes.new("ShaderNodeBackground")
    backdrop.inputs["Color"].default_value = (*BACKGROUND, 1.0)
    backdrop.inputs["Strength"].default_value = 1.0
    mix = nodes.new("ShaderNodeMixShader")
    links.new(nodes.new("ShaderNodeLightPath").outputs["Is Camera Ray"], mix.inputs["Fac"])
    links.new(sky.outputs["Background"], mix.inputs[1])
    links.new(backdrop.outputs["Background"], mix.inputs[2])
    output = next(node for node in nodes if node.type == "OUTPUT_WORLD")
    links.new(mix.outputs["Shader"], output.inputs["Surface"])
    scene.world = world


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


WORKBENCH_STUDIO_LIGHT = "paint.sl"  # one of the studio lights Blender ships
DENOISE_FROM = 8  # fewer samples are a quick look, and denoising so few smears the text
GPU_BACKENDS = ("OPTIX", "CUDA", "HIP", "ONEAPI", "METAL")  # Cycles' GPU back ends, the preferred first


def gpu_backend(devices):
    """The Cycles back end to render with, given the devices found as (type, name) pairs: the
    first of GPU_BACKENDS that has a device (OptiX before CUDA on the same NVIDIA card), or None
    for the CPU."""
    found = {kind for kind, _ in devices}
    return next((backend for backend in GPU_BACKENDS if backend in found), None)


def use_gpu_if_present(scene):
    """Render Cycles on the GPU when the machine has one (its back end by ``gpu_backend``, its
    devices switched on), else on the CPU; the back end used, or None for the CPU."""
    addon = bpy.context.preferences.addons.get("cycles")
    preferences = addon.preferences if addon is not None else None
    backend = None
    if preferences is not None and hasattr(preferences, "refresh_devices"):
        preferences.refresh_devices()
        backend = gpu_backend((device.type, device.name) for device in preferences.devices)
    if backend is None:
        scene.cycles.device = "CPU"
        return None
    preferences.compute_device_type = backend
    for device in preferences.devices:
        device.use = device.type == backend
    scene.cycles.device = "GPU"
    return backend


def has_denoiser():
    """Whether this Cycles was built with OpenImageDenoise (Debian's Blender is not)."""
    import _cycles  # Cycles' own module, there whenever Cycles is

    return bool(getattr(_cycles, "with_openimagedenoise", False))


def _configure_cycles(scene, samples):
    """Samples, adaptive sampling, OpenImageDenoise (or one line saying it is missing) and light
    paths for the scene: matte and opaque surfaces, so two diffuse bounces and no caustics."""
    cycles = scene.cycles
    cycles.samples = samples
    cycles.use_adaptive_sampling = True
    cycles.adaptive_threshold = 0.02
    cycles.use_denoising = samples >= DENOISE_FROM and has_denoiser()
    if cycles.use_denoising:
        cycles.denoiser = "OPENIMAGEDENOISE"
        cycles.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    elif samples >= DENOISE_FROM:
        print(f"Cycles: denoising is unavailable (this Blender has no OpenImageDenoise); {samples} samples "
              f"without it")
    cycles.max_bounces, cycles.diffuse_bounces, cycles.glossy_bounces = 6, 2, 2
    cycles.transmission_bounces, cycles.transparent_max_bounces = 4, 8
    cycles.caustics_reflective = cycles.caustics_refractive = False
    cycles.sample_clamp_indirect = 4.0
    use_gpu_if_present(scene)


def configure_engine(scene, engine, samples, resolution, fps):
    """The engine and its samples, the size and rate, and the colour management: the Standard
    view (what a material's colour says is what the frame shows; AgX greys the backdrop and pales
    the belt's faces)."""
    render = scene.render
    render.engine = engine_id(engine)
    render.resolution_x, render.resolution_y = resolution
    render.resolution_percentage = 100
    render.fps = fps
    render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    if engine == "cycles":
        _configure_cycles(scene, samples)
    elif engine == "eevee":
        scene.eevee.taa_render_samples = samples
        render.filter_size = 1.0  # EEVEE's default 1.5 pixels blurs the small readouts' strokes to grey
    else:
        aa = {1: "OFF", 2: "FXAA", 5: "5", 8: "8", 11: "11", 16: "16", 32: "32"}
        scene.display.render_aa = aa[max(level for level in aa if level <= max(samples, 1))]
        shading = scene.display.shading
        shading.light = "STUDIO"
        if WORKBENCH_STUDIO_LIGHT in bpy.context.preferences.studio_lights:
            shading.studio_light = WORKBENCH_STUDIO_LIGHT  # brighter than the default: the belt's colours stay clear
        shading.color_type = "MATERIAL"
        shading.show_specular_highlight = False  # the studio light's highlights grey the black text
        shading.show_shadows = True
        shading.shadow_intensity = 0.35
        shading.show_cavity = True
        shading.cavity_type = "WORLD"
        shading.background_type = "WORLD"
        scene.display.light_direction = (0.45, -0.5, 0.75)
