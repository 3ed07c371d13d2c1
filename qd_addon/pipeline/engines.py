"""The engines and the light: Workbench, Cycles and EEVEE set up for the same picture, the lights
and the world's plain backdrop.
"""

import bpy
from mathutils import Vector

from .cli import quiet

ENGINES = ("cycles", "eevee", "workbench")


BACKGROUND = (0.8, 0.82, 0.86)  # the backdrop (scene linear): sRGB 0.91 to 0.93 under the Standard view


SKY, SKY_STRENGTH = (1.0, 1.0, 1.0), 0.45  # the world's light on the objects


def engine_id(engine):
    """Blender's identifier for an engine name (EEVEE was 'BLENDER_EEVEE_NEXT' in 4.2 to 4.5)."""
    if engine == "eevee":
        engines = bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items.keys()
        return "BLENDER_EEVEE" if "BLENDER_EEVEE" in engines else "BLENDER_EEVEE_NEXT"
    return {"cycles": "CYCLES", "workbench": "BLENDER_WORKBENCH"}[engine]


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
    _light(scene, "QD Key", "AREA", 150.0, (2.2, -2.8, 3.2), centre, size=2.5)
    _light(scene, "QD Fill", "AREA", 15.0, (-2.8, -1.8, 1.2), centre, size=3.0)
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


WORKBENCH_STUDIO_LIGHT = "paint.sl"  # one of the studio lights Blender ships


DENOISE_FROM = 8  # fewer samples are a quick look, and denoising so few smears the text


GPU_BACKENDS = ("OPTIX", "CUDA", "HIP", "ONEAPI", "METAL")  # Cycles' GPU back ends, the preferred first


def gpu_backend(devices):
    """The Cycles back end to render with, given the devices found as (type, name) pairs: the
    first of GPU_BACKENDS that has a device (OptiX before CUDA on the same NVIDIA card), or None
    for the CPU."""
    found = {kind for kind, _ in devices}
    return next((backend for backend in GPU_BACKENDS if backend in found), None)


def use_gpu_if_present(scene, verbose=False):
    """Render Cycles on the GPU when the machine has one (its back end by ``gpu_backend``, its
    devices switched on), else on the CPU; the back end used, or None for the CPU. Cycles' lines
    about the GPU libraries it did not find ("CUEW initialization failed" on a machine without
    CUDA) only if ``verbose``: nothing a user can do about them."""
    addon = bpy.context.preferences.addons.get("cycles")
    preferences = addon.preferences if addon is not None else None
    backend = None
    if preferences is not None and hasattr(preferences, "refresh_devices"):
        with quiet(verbose):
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


def _configure_cycles(scene, samples, verbose=False):
    """Samples, adaptive sampling, the device, denoising and light paths for the scene: matte
    and opaque surfaces, so two diffuse bounces and no caustics. OpenImageDenoise runs on a GPU
    (or one line says it is missing); on the CPU it costs about as much again as the samples
    themselves (docs/rendering.md), more than the noise it takes away is worth on the plain
    backdrop. The seed is fixed, not animated: a pixel rendered again carries the same noise,
    which region rendering (``regions``) relies on."""
    cycles = scene.cycles
    cycles.samples = samples
    cycles.use_adaptive_sampling = True
    cycles.adaptive_threshold = 0.02
    cycles.seed, cycles.use_animated_seed = 0, False
    on_gpu = use_gpu_if_present(scene, verbose) is not None
    cycles.use_denoising = samples >= DENOISE_FROM and on_gpu and has_denoiser()
    if cycles.use_denoising:
        cycles.denoiser = "OPENIMAGEDENOISE"
        cycles.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    elif samples >= DENOISE_FROM and on_gpu:
        print(f"Cycles: denoising is unavailable (this Blender has no OpenImageDenoise); {samples} samples without it")
    cycles.max_bounces, cycles.diffuse_bounces, cycles.glossy_bounces = 6, 2, 2
    cycles.transmission_bounces, cycles.transparent_max_bounces = 4, 8
    cycles.caustics_reflective = cycles.caustics_refractive = False
    cycles.sample_clamp_indirect = 4.0


def standard_view(scene):
    """The Standard view, no look, exposure 0 and gamma 1: a colour is shown as it is (a new
    scene's default AgX greys the backdrop and pales the belt's faces)."""
    view = scene.view_settings
    view.view_transform, view.look = "Standard", "None"
    view.exposure, view.gamma = 0.0, 1.0


def configure_engine(scene, engine, samples, resolution, fps, verbose=False):
    """The engine and its samples, the size and rate, and the colour management: the Standard
    view (``standard_view``: what a material's colour says is what the frame shows); Blender's
    own lines while it looks for a GPU only if ``verbose``."""
    render = scene.render
    render.engine = engine_id(engine)
    render.resolution_x, render.resolution_y = resolution
    render.resolution_percentage = 100
    render.fps = fps
    render.film_transparent = False
    standard_view(scene)
    if engine == "cycles":
        _configure_cycles(scene, samples, verbose)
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
        shading.shadow_intensity = 0.5
        shading.show_cavity = True
        shading.cavity_type = "WORLD"
        shading.background_type = "WORLD"
        scene.display.light_direction = (0.45, -0.5, 0.75)
