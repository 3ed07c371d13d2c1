"""Presets that reproduce the paper's figures, and the default movie: the tour, a lesson.

A preset adds its demonstrators to the scene and keys their animation with the add-on's own
functions (``qd_addon.timeline``) at a pace (``presentation.pacing``: eased turns, holds at each state,
a belt trick at its own pace), and says how the camera should look. Its captions come from the
lead demonstrator's timeline (``presentation.captions``: every step named) or, for the Dirac belts,
from its phases. A program such as "i j -k" is a preset of its own: one demonstrator running it.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import bpy

from qd_addon import timeline
from qd_addon.blender import materials
from qd_addon.core import binary_groups
from qd_addon.kinds import demonstrator_rig, dirac_rig, paths_display
from qd_addon.presentation import captions, pacing, program

from .viewpoint import Look, paper_to_world

END_HOLD_SECONDS = 1.0  # the last state stays a little longer than the holds between moves


@dataclass(frozen=True)
class Animated:
    """What a preset put in the scene: its belts, the lead demonstrator's timeline (frame 0 at
    the scene's frame 1; None for the Dirac belts) and the captions' cues (milliseconds)."""

    belts: list
    lesson: pacing.Timeline | None
    cues: list
    motion: tuple  # (first, last) scene frame of the motion


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    build: Callable  # build(scene, pace) -> (belts, lesson timeline or None, cues or None)
    look: Look = field(default_factory=Look)
    best: float = 0.5  # where in its motion (0 to 1) a still shows the preset best
    pace: dict = field(default_factory=dict)  # the preset's own durations (the command line's win)
    title: str = ""  # the caption of a preset without a lesson timeline


def add(scene, offset=(0.0, 0.0, 0.0), colours=None, turned_over=False, axes=True):
    """A demonstrator whose root sits at ``offset`` (paper coordinates), optionally recoloured,
    turned over (to show the tag's bottom) or without its axes (beside another's)."""
    with bpy.context.temp_override(scene=scene, collection=scene.collection):
        belt = demonstrator_rig.add_demonstrator(bpy.context, location=paper_to_world(offset))
    if not axes:
        belt.qd.show_axes = False
    if colours is not None:
        front, back = colours
        belt.data.materials[0] = materials.material(f"QD Belt Front {front}", front)
        belt.data.materials[1] = materials.material(f"QD Belt Back {back}", back)
    if turned_over:  # the bottom view of figure 1: turned 180 degrees about the belt (k)
        belt.parent.rotation_euler = (math.pi / 2, math.pi, 0.0)
    return belt


def key(scene, belt, moves, pace):
    """Key ``moves`` (program text or moves) on a belt from frame 1 at ``pace``; the timeline."""
    scene.frame_set(1)
    return timeline.animate_timeline(belt, scene, moves, pace=pace)


def _program(text):
    def build_program(scene, pace):
        belt = add(scene)
        return [belt], key(scene, belt, text, pace), None

    return build_program


def _fig1(scene, pace):
    belts = [add(scene, (-0.35, 0.0, 0.0)), add(scene, (0.75, 0.0, 0.0), turned_over=True, axes=False)]
    still = '"the 1 state: the top (left) and the bottom (right)" pause:2'
    lesson = [key(scene, belt, still, pace) for belt in belts][0]
    return belts, lesson, None


FIGURE_2_COLOURS = {
    "i": ((0.85, 0.15, 0.12, 1), (0.35, 0.1, 0.1, 1)),
    "j": ((0.2, 0.7, 0.2, 1), (0.1, 0.3, 0.1, 1)),
    "k": ((0.15, 0.35, 0.9, 1), (0.1, 0.12, 0.35, 1)),
}


def _fig2(scene, pace):
    belts, lessons = [], []
    for n, (axis, colours) in enumerate(FIGURE_2_COLOURS.items()):
        belt = add(scene, ((n - 1) * 1.3, 0.0, 0.0), colours=colours, axes=n == 0)
        lessons.append(key(scene, belt, f'"\u00d7 i (red), \u00d7 j (green), \u00d7 k (blue)" {axis}', pace))
        belts.append(belt)
    return belts, lessons[0], None


def _solid(name):
    """The solid's highest-order generator applied 2n times: the solid is back after n turns
    (q = -1, the belt twisted a full turn), the belt only after 2n (section 5.2)."""

    def build_solid(scene, pace):
        belt = add(scene)
        belt.qd.tag_shape = name.upper()
        orders = binary_groups.solid(name).generator_orders
        generator = max(orders, key=orders.get)
        n, q = orders[generator], tuple(binary_groups.generators(name)[generator])
        moves = [
            program.MultiplyBy(generator, turn, caption=_solid_caption(name, turn, n), name=generator, q=q)
            for turn in range(1, 2 * n + 1)
        ]
        scene.frame_set(1)
        lesson = timeline.animate_timeline(belt, scene, moves, group=binary_groups.binary_group(name), pace=pace)
        return [belt], lesson, None

    return build_solid


def _solid_caption(name, turn, n):
    if turn == n:
        return f"{name}: back after {n} turns, q = \u22121: the belt has a full twist"
    if turn == 2 * n:
        return f"{2 * n} turns: the belt is back too, q = 1"
    return f"{name}: turn {turn} of {2 * n}"


SOLID_LOOKS = {  # fitted to each solid's sweep, clear of its captions and readout
    "tetrahedron": Look(target=(0.5, 0.102, 0.457), distance=5.084, elevation=0.4, azimuth=0.0),
    "cube": Look(target=(0.306, -0.13, 0.508), distance=2.765),
    "octahedron": Look(target=(0.299, -0.115, 0.499), distance=2.649),
    "dodecahedron": Look(target=(0.275, 0.022, 0.293), distance=3.886, azimuth=0.6),
    "icosahedron": Look(target=(0.28, 0.03, 0.282), distance=3.873, azimuth=0.6),
}


def _solid_preset(name):
    n = max(binary_groups.solid(name).generator_orders.values())
    return Preset(
        name,
        f"the {name}'s {n}-fold turn {2 * n} times: the solid is back after {n}, the belt after {2 * n} (section 5.2)",
        _solid(name),
        look=SOLID_LOOKS[name],
    )


def _dirac(action, count, inner, **keywords):
    """A Dirac belts rig (section 3) keyed with ``action`` (a ``qd_addon.kinds.dirac_rig`` function)
    after the lead-in."""

    def build_dirac(scene, pace):
        with bpy.context.temp_override(scene=scene, collection=scene.collection):
            rig = dirac_rig.add_rig(bpy.context, count=count, inner_shape=inner)
        scene.frame_set(1 + pace.frames(pace.lead_in_seconds))
        action(rig, scene, **keywords)
        return [], None, None

    return build_dirac


TOUR = '"this is 1: the label 1 faces you" pause:1.5 i reset j reset k reset i j reset k k hold:k:360'
BALL = Look(target=(-0.026, 0.11, -0.046), distance=4.93, elevation=0.45, azimuth=0.5, lens=40.0)
WIDE = Look(target=(0.0, -0.616, 0.837), distance=5.582, elevation=0.5, azimuth=0.0, lens=40.0, inset=0.18)
PRESETS = {
    preset.name: preset
    for preset in (
        Preset(
            "fig1",
            "the 1 state, top and bottom views (figure 1)",
            _fig1,
            look=Look(target=(0.2, -0.158, 0.599), distance=2.62, elevation=0.56, azimuth=0.0, inset=0.0),
            best=0.0,
        ),
        Preset("fig2", "multiplication by i (red), j (green) and k (blue) (figure 2)", _fig2, look=WIDE, best=1.0),
        Preset(
            "fig3",
            "the belt trick equation k^2 = (-k)^2 (figure 3)",
            _program("k k trick"),
            look=Look(target=(0.3, -0.121, 0.503), distance=2.695),
            best=0.85,
        ),
        Preset(
            "ijk",
            "i then j gives k, then -k returns to 1 (section 2.2)",
            _program("i j -k"),
            look=Look(target=(0.503, -0.207, 0.51), distance=3.26),
            best=0.6,
        ),
        Preset(
            "hold-k",
            "holding k: the belt trick at the midway point, untwisted after 720 degrees (section 5.1)",
            _program("hold:k:720"),
            look=Look(target=(0.3, -0.121, 0.503), distance=2.695),
        ),
        Preset(
            "plate",
            "the plate trick j^4 = 1 (section 3)",
            _program("j j j j"),
            look=Look(target=(0.162, -0.054, 0.523), distance=2.653, elevation=0.4, azimuth=0.0),
        ),
        Preset(
            "default",
            "the tour, a lesson: 1, i, j and k one at a time, i j = k, k k = -1, then holding k: "
            "the belt trick and back to 1 after 720 degrees",
            _program(TOUR),
            best=0.84,
            pace={"multiply_seconds": 0.9, "hold_seconds": 1.0, "reset_seconds": 0.6},
        ),
        *(_solid_preset(name) for name in ("tetrahedron", "cube", "octahedron", "dodecahedron", "icosahedron")),
        Preset(
            "belt-trick",
            "the belt trick in the hollow ball: B_t, t from 0 to 1 (figure 3, global form)",
            _dirac(dirac_rig.belt_trick, 1, "SPHERE", frames=120),
            title="the belt trick, B_t",
            look=BALL,
        ),
        Preset(
            "unfurl",
            "the unfurling: a 720-degree twist removed without moving either end (figure 5)",
            _dirac(dirac_rig.unfurl, 1, "SPHERE", frames=120),
            title="the unfurling",
            look=BALL,
            best=0.75,
        ),
        Preset(
            "entanglement",
            "a cube on 8 belts spun through 720 degrees; the belts never tangle",
            _dirac(dirac_rig.spin, 8, "CUBE", frames=240),
            title="orientation entanglement: 720\u00b0",
            look=BALL,
            best=0.35,
        ),
    )
}


def _beside_its_path(text, belt_at=(-0.6, 0.15, 0.0), path_at=(0.65, 0.1, 0.45), scale=0.75):
    """A demonstrator running ``text`` beside a paths display of its geodesic (figure 7): the
    path from 1 to q on the j = 0 slice, its marker at the tag's q every frame."""

    def build_beside_its_path(scene, pace):
        belt = add(scene, belt_at)
        with bpy.context.temp_override(scene=scene, collection=scene.collection):
            display = paths_display.add_display(bpy.context, belt, paper_to_world(path_at))
        display.scale = (scale, scale, scale)
        return [belt], key(scene, belt, text, pace), None

    return build_beside_its_path


def _with_frame(text):
    """A demonstrator running ``text`` with its frame drawn along the spine (figure 8)."""

    def build_with_frame(scene, pace):
        belt = add(scene)
        belt.qd.show_frame = True
        return [belt], key(scene, belt, text, pace), None

    return build_with_frame


# i j -k stays on the slice: i e^(theta j) = i cos(theta) + k sin(theta), so its path is drawn true.
PRESETS.update(
    (preset.name, preset)
    for preset in (
        Preset(
            "fig7",
            "the belt beside its geodesic from 1 to q on the j = 0 slice, in sync: i, j, -k (figure 7)",
            _beside_its_path("i j -k"),
            look=Look(target=(0.258, -0.075, 0.504), distance=3.4, azimuth=0.15),
            best=0.42,
        ),
        Preset(
            "fig8",
            "the belt's frame along its spine: tangent (blue), binormal (red), normal (green) (figure 8)",
            _with_frame("i j -k"),
            look=Look(target=(0.509, -0.194, 0.498), distance=3.368),
            best=0.42,
        ),
    )
)


def preset_for(text):
    """The preset named ``text``, or a one-demonstrator preset running it; ValueError if neither."""
    if text in PRESETS:
        return PRESETS[text]
    if not text.split():
        raise ValueError("--program is empty: give a preset name or tokens such as 'i j -k'")
    try:
        program.parse(text)
    except ValueError as error:
        raise ValueError(
            f"--program {text!r} is neither a preset ({', '.join(PRESETS)}) nor a program: {error}"
        ) from None
    return Preset("program", f"the program {text}", _program(text))


def pace_for(preset, fps, **chosen):
    """The pace of a preset's movie at ``fps``: the preset's own durations, then those chosen
    (not None) on the command line (``max_frames`` too). ValueError for a duration out of range."""
    return pacing.Pace(fps=fps, **{**preset.pace, **{k: v for k, v in chosen.items() if v is not None}})


def animate(scene, preset, pace):
    """Build the preset in ``scene`` from frame 1 at ``pace``, the end held; what it animated."""
    scene.frame_start = scene.frame_end = 1
    belts, lesson, cues = preset.build(scene, pace)
    last = scene.frame_end
    scene.frame_end = last + pace.frames(END_HOLD_SECONDS)
    length_ms = round((scene.frame_end - scene.frame_start + 1) * 1000 / pace.fps)
    if cues is None:
        cues = captions.cues(lesson) if lesson is not None else [captions.Cue(0, length_ms, preset.title)]
    cues = [*cues[:-1], replace(cues[-1], end=length_ms)]  # the last caption stays to the end
    first = 1 + (lesson.segments[0].end - 1 if lesson is not None else pace.frames(pace.lead_in_seconds))
    return Animated(belts, lesson, cues, (min(first, last), last))


def cues_between(animated, start, end, fps):
    """The animated captions of the scene frames ``start`` to ``end`` (a movie of just those
    frames): shifted to begin at 0, cut to its length, the empty ones left out."""
    offset, length = round((start - 1) * 1000 / fps), round((end - start + 1) * 1000 / fps)
    cut = [captions.Cue(max(0, cue.start - offset), min(length, cue.end - offset), cue.text) for cue in animated.cues]
    return [cue for cue in cut if cue.end > cue.start]


def chapters(animated, start, end, fps):
    """Chapter marks [(seconds, title)] of the scene frames ``start`` to ``end``: one a step of the
    lesson (None without one), from the movie's start."""
    if animated.lesson is None:
        return None
    marks = [(seconds - (start - 1) / fps, title) for seconds, title in captions.chapters(animated.lesson)]
    inside = [(max(0.0, seconds), title) for seconds, title in marks if seconds < (end - start + 1) / fps]
    return [mark for n, mark in enumerate(inside) if n + 1 == len(inside) or inside[n + 1][0] > 0.0] or None


def key_frames(scene, animated, preset):
    """Frames of a animated preset's start, its motion's middle, its end and its best still."""
    first, last = animated.motion
    return {
        "start": 1,
        "middle": (first + last) // 2,
        "end": scene.frame_end,
        "best": max(1, round(first + preset.best * (last - first))),
    }
