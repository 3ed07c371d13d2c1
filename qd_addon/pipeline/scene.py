"""Assembling a render scene: a preset's demonstrators, keyed, with camera, lights, readout and caption.

``build_scene`` takes the parsed command-line options (``scripts/render_movie.py``) and leaves a
fresh scene ready to render; writing it out is ``output``'s job.
"""

from dataclasses import dataclass

import bpy

from .. import handlers, properties
from ..blender import materials
from ..presentation import program, typeset
from . import ball_inset, caption_texts, engines, frame_legend, inset, presets, readout_glyphs, viewpoint

# quality: (resolution scale, samples for each engine; for Workbench the anti-aliasing samples,
# where 2 is FXAA, the cheapest that keeps the text's edges clean)
QUALITIES = {
    "preview": (0.5, {"cycles": 16, "eevee": 16, "workbench": 2}),
    "final": (1.0, {"cycles": 64, "eevee": 64, "workbench": 2}),
}


@dataclass(frozen=True)
class SceneOptions:
    """What a render scene is made of (the command line's choices)."""

    program: str = "default"  # a preset's name or a program (``preset_for``)
    engine: str = "workbench"
    resolution: tuple = (1280, 720)
    fps: int = 30
    quality: str = "final"
    samples: int | None = None
    axes: bool = True
    show_frame: bool = False  # the belts' frames along their spines (figure 8)
    readout_angles: str = "radians"  # or "degrees": how the readout writes its exponent (typeset.readout)
    burnt_captions: bool = True  # the captions in the picture (False: a movie's subtitle track carries them)
    verbose: bool = False  # Blender's own log lines (the GPU's search, OpenGL's warnings) shown
    even_size: bool = False  # H.264 needs even sizes
    multiply_seconds: float | None = None  # the pace (None: the preset's, else presentation.pacing's default)
    hold_seconds: float | None = None
    trick_seconds: float | None = None
    pause_seconds: float | None = None
    reset_seconds: float | None = None
    max_frames: int | None = None  # the longest animation (None: presentation.pacing's default)
    narration: tuple = ()  # ((start, end) milliseconds) a step: a teacher's cues (pacing.Pace.narration)
    at_least_seconds: float = 0.0  # the shortest movie (a recording's length)
    camera: str = "fixed"  # or "orbit": a slow turn about the look's target during the holds
    rotation_ball: bool = False  # the lead demonstrator's rotation ball beside it (a preset may ask for it too)
    preset: presets.Preset | None = None  # ``preset_for(program)``, found already by the command line


def ensure_registered():
    """What the scenes need of the layers below, registered unless the add-on (this copy, or an
    installed extension) has it: the settings (``obj.qd``, ``obj.qd_dirac``) and the handlers that
    drive the kinds every frame. Where the add-on is not enabled (``blender -b -P``, Render Lesson's
    background child, the bpy module) the scenes need neither its operators nor its interface."""
    if not hasattr(bpy.types.Object, "qd"):
        properties.register()
        handlers.register()


def render_size(options):
    """The pixel size the quality and resolution ask for (even where H.264 needs it)."""
    scale, _ = QUALITIES[options.quality]
    size = [max(16, round(side * scale)) for side in options.resolution]
    return tuple(side - side % 2 if options.even_size else side for side in size)


def preset_for(text):
    """The preset named ``text``, or a one-demonstrator preset running the program ``text``,
    parsed here; ValueError if neither."""
    if text in presets.PRESETS:
        return presets.PRESETS[text]
    if not text.strip(program.WHITE_SPACE):
        raise ValueError("--program is empty: give a preset name or tokens such as 'i j -k'")
    try:
        moves = program.parse(text)
    except ValueError as error:
        raise ValueError(
            f"--program {program.shown(text)} is neither a preset ({', '.join(presets.PRESETS)}) nor a program: {error}"
        ) from None
    return presets.program_preset(text, moves)


def preset_and_pace(options):
    """The preset the options name (or run) and its pace; ValueError naming a program that is
    neither a preset nor valid tokens, or a pace out of range. Builds nothing."""
    preset = options.preset or preset_for(options.program)
    pace = presets.pace_for(
        preset,
        options.fps,
        multiply_seconds=options.multiply_seconds,
        hold_seconds=options.hold_seconds,
        trick_seconds=options.trick_seconds,
        pause_seconds=options.pause_seconds,
        reset_seconds=options.reset_seconds,
        max_frames=options.max_frames,
        narration=options.narration or None,
    )
    return preset, pace


def build_scene(options):
    """A fresh scene with the preset's demonstrators, keyed at its pace, with camera, lights,
    readout and captions (and the rotation ball if asked); returns (scene, preset, animated:
    ``presets.Animated``).

    ValueError (naming it) for a program that is neither a preset nor valid tokens, a pace out of
    range, or a rotation ball asked of a preset without a demonstrator.
    """
    preset, pace = preset_and_pace(options)
    ensure_registered()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    _, samples = QUALITIES[options.quality]
    engines.configure_engine(
        scene,
        options.engine,
        options.samples or samples[options.engine],
        render_size(options),
        options.fps,
        verbose=options.verbose,
    )
    animated = presets.animate(scene, preset, pace, options.at_least_seconds)
    ball = options.rotation_ball or preset.rotation_ball
    look = preset.look
    if ball and not preset.rotation_ball:
        look = ball_inset.beside(preset.look, *(preset.ball_room or ()))
    camera = viewpoint.add_camera(scene, look)
    engines.add_lights_and_world(scene)
    bpy.context.view_layer.update()
    scene.render.use_stamp = False  # the movies show the readout in the scene instead
    if not options.axes:
        for belt in animated.belts:
            belt.qd.show_axes = False
    for belt in animated.belts:
        belt.qd.show_frame = belt.qd.show_frame or options.show_frame
        belt.qd.readout_angles = options.readout_angles
    viewpoint.face_axis_labels(scene, camera)
    text_material = materials.flat("QD Readout", (0.004, 0.004, 0.006, 1.0))
    _add_readouts(scene, camera, animated.belts, text_material)
    if options.burnt_captions:
        caption_texts.add(scene, camera, animated.cues, text_material)
    caption_texts.add_values(scene, camera, animated.values, text_material, READOUT_HEIGHT, *READOUT_AT)
    inset.add_all(scene, camera, animated.belts, look.inset)
    if ball:
        ball_inset.check_one_demonstrator(preset.name, animated.belts)
        ball_inset.add(scene, camera, animated.belts[0], text_material)
    if any(belt.qd.show_frame for belt in animated.belts):
        frame_legend.add(scene, camera)
    if options.camera == "orbit":  # the texts and insets hang from the camera: they follow it
        viewpoint.orbit(camera, look, viewpoint.hold_frames(animated.schedule, scene.frame_end), options.fps)
    scene.frame_set(1)
    return scene, preset, animated


def lesson(options):
    """The lesson ``build_scene`` would animate, keyed alone in a fresh file (no camera, texts
    or lights): ``presets.Animated``, for what depends on its steps' words and lengths (a voice).
    ValueError as ``build_scene``."""
    preset, pace = preset_and_pace(options)
    ensure_registered()
    bpy.ops.wm.read_homefile(use_empty=True)
    return presets.animate(bpy.context.scene, preset, pace, options.at_least_seconds)


# A readout's em as a share of the frame's height: a digit's ink (0.73 em) at least 18 px
# tall at 1280x720, the single readout's raised exponent (0.7 of its size) too.
READOUT_HEIGHT, READOUTS_HEIGHT = 0.054, 0.038
# Where the single readout's first baseline sits (x, y of the frame from the bottom left): as
# low as its second line's descenders allow inside the frame's margin, so that the tag turning
# down towards it stays clear.
READOUT_AT = (0.04, 0.125)


def _add_readouts(scene, camera, belts, text_material, margin=0.03):
    """The quaternion readout: both lines at the bottom left for one demonstrator; for several,
    q alone under each (within the frame), each of the first three a row lower than the one to
    its left, so that no two run together (from the fourth on, rows are shared, the readouts
    small enough that those sharing one do not touch)."""
    if len(belts) <= 1:
        for belt in belts:
            display = readout_glyphs.attach(belt, scene, text_material)
            viewpoint.pin_to_view(display, scene, camera, *READOUT_AT, READOUT_HEIGHT)
        return
    aspect = scene.render.resolution_y / scene.render.resolution_x
    width = typeset.width(readout_glyphs.lines_of((0.0, 0.0, 0.0), 1))  # ems
    placed = sorted(
        (viewpoint.frame_position(scene, camera, belt.parent.matrix_world.translation)[0], belt) for belt in belts
    )
    xs = [x for x, _ in placed]
    rows = min(len(belts), 3)
    height = min([READOUTS_HEIGHT] + [0.8 * (b - a) / (width * aspect) for a, b in zip(xs, xs[rows:])])
    half = 0.5 * width * height * aspect  # of the frame's width
    for n, (x, belt) in enumerate(placed):
        display = readout_glyphs.attach(belt, scene, text_material, lines=1)
        y = 0.17 - (n % rows) * typeset.LINE_SPACING * height
        x = min(max(x, margin + half), 1 - margin - half)
        viewpoint.pin_to_view(display, scene, camera, x, y, height, shift=-0.5 * width)
