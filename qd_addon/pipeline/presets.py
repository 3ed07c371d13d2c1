"""Presets that reproduce the paper's figures, and the default movie: the tour, a lesson.

A preset adds its demonstrators to the scene and keys their animation with the add-on's own
functions (``qd_addon.timeline``) at a pace (``presentation.pacing``: eased turns, holds at each state,
a belt trick at its own pace), and says how the camera should look. Its captions come from the
lead demonstrator's schedule (``presentation.captions``: every step named) or, for the Dirac belts,
from its phases. A program such as "i j -k" is a preset of its own: one demonstrator running it.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import bpy

from .. import timeline
from ..blender import materials
from ..core import binary_groups, lift, quat
from ..kinds import demonstrator_rig, dirac_rig, follower, paths_display
from ..presentation import captions, pacing, program
from ..presentation.typeset import MINUS
from .viewpoint import Look, paper_to_world

END_HOLD_SECONDS = 1.0  # the last state stays a little longer than the holds between moves


@dataclass(frozen=True)
class Animated:
    """What a preset put in the scene: its belts, the lead demonstrator's schedule (frame 0 at
    the scene's frame 1; None for the Dirac belts) and the captions' cues (milliseconds)."""

    belts: list
    schedule: pacing.Schedule | None
    cues: list
    motion: tuple  # (first, last) scene frame of the motion
    values: list = field(default_factory=list)  # a deformation's parameters as it runs, as cues (Dirac belts)


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    build: Callable  # build(scene, pace) -> (belts, schedule or None, cues or None)
    look: Look = field(default_factory=Look)
    best: float = 0.5  # where in its motion (0 to 1) a still shows the preset best
    pace: dict = field(default_factory=dict)  # the preset's own durations (the command line's win)
    title: str = ""  # the caption of a preset without a schedule
    rotation_ball: bool = False  # the lead demonstrator's rotation ball beside it (``ball_inset``)
    ball_room: tuple | None = None  # with --rotation-ball: (shift, pull back) of ``ball_inset.beside``, None its own
    values: Callable | None = None  # values(scene, fps) -> cues of its parameters' values (the Dirac belts)
    moves: tuple = ()  # a program's preset: the moves of the program it runs (``program_preset``)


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


def key(scene, belt, moves, pace, group=None, cues_of=None):
    """Key ``moves`` (``presentation.program`` moves) on a belt from frame 1 at ``pace``, each caption
    (``cues_of(schedule)``, default ``captions.cues``) on screen long enough to read
    (``captions.readable``); the schedule. ``group``: see ``timeline.demonstrator_at``."""
    scene.frame_set(1)
    return timeline.animate_schedule(
        belt, scene, moves, group=group, pace=pace, retime=lambda schedule: captions.readable(schedule, cues_of)
    )


def _program(text):
    """A demonstrator running the program ``text``, written here and parsed once, as the module loads."""
    return _running(program.parse(text))


def _running(moves):
    def build_program(scene, pace):
        belt = add(scene)
        return [belt], key(scene, belt, moves, pace), None

    return build_program


def _fig1(scene, pace):
    belts = [add(scene, (-0.35, 0.0, 0.0)), add(scene, (0.75, 0.0, 0.0), turned_over=True, axes=False)]
    still = program.parse('"the 1 state: the top (left) and the bottom (right)" pause:2')
    schedule = [key(scene, belt, still, pace) for belt in belts][0]
    return belts, schedule, None


FIGURE_2_COLOURS = {
    "i": ((0.85, 0.15, 0.12, 1), (0.35, 0.1, 0.1, 1)),
    "j": ((0.2, 0.7, 0.2, 1), (0.1, 0.3, 0.1, 1)),
    "k": ((0.15, 0.35, 0.9, 1), (0.1, 0.12, 0.35, 1)),
}


FIGURE_2_SPACING = 1.25  # belt lengths between the roots: the j belt's half loop, sideways, clear of the next


def _fig2(scene, pace):
    belts, schedules = [], []
    for n, (axis, colours) in enumerate(FIGURE_2_COLOURS.items()):
        belt = add(scene, ((n - 1) * FIGURE_2_SPACING, 0.0, 0.0), colours=colours, axes=n == 0)
        moves = program.parse(f'"\u00d7 i (red), \u00d7 j (green), \u00d7 k (blue)" {axis}')
        schedules.append(key(scene, belt, moves, pace))
        belts.append(belt)
    return belts, schedules[0], None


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
            program.MultiplyBy(generator, turn, caption=f"{name}: turn {turn} of {2 * n}", name=generator, q=q)
            for turn in range(1, 2 * n + 1)
        ]
        moves[n - 1] = replace(
            moves[n - 1], reached=f"{name}: back after {n} turns, q = \u22121: the belt has a full twist"
        )
        moves[-1] = replace(moves[-1], reached=f"{2 * n} turns: the belt is back too, q = 1")

        def named(schedule):
            return _with_tricks_named(schedule, captions.cues(schedule), name)

        schedule = key(scene, belt, moves, pace, group=binary_groups.binary_group(name), cues_of=named)
        return [belt], schedule, named(schedule)

    return build_solid


SHORTEST_CUE = 500  # milliseconds: a sliver of a caption left before or after a trick joins it


def _with_tricks_named(schedule, cues, name):
    """The cues, each split where the schedule's belt tricks run, the trick named while it does (a
    solid's turn that passes -1 runs one within it, section 3)."""
    trick = f"{name}: a belt trick at {MINUS}1, the tag stays still"
    fps = schedule.pace.fps
    spans = [
        (round(a * 1000 / fps), round(min(b, segment.still) * 1000 / fps))
        for segment in schedule.segments
        for a, b in segment.tricks
    ]
    named = []
    for cue in cues:
        inside = [edge for span in spans for edge in span if cue.start + SHORTEST_CUE < edge < cue.end - SHORTEST_CUE]
        edges = sorted({cue.start, cue.end, *inside})  # no sliver of a cue before or after a trick
        for start, end in zip(edges, edges[1:]):
            during = any(a < end and start < b for a, b in spans)
            named.append(captions.Cue(start, end, trick if during else cue.text))
    return named


# The 3- and 5-fold turns are about an axis u tilted from the belt's k: each pose is a helix
# about u, as long along u as every other (the sweep is a cone about u). Seen from about the
# plane of u and the vertical j, u stands up in the frame and every pose is nearly as tall as the
# whole sweep: the solid turns at the top about an upright axis, the fixed end below.
FIVE_FOLD = Look(target=(-0.22, 0.25, 0.47), distance=4.2, elevation=1.4, azimuth=3.45)
SOLID_LOOKS = {  # fitted to each solid's sweep, clear of its captions and readout
    "tetrahedron": Look(target=(0.12, 0.315, -0.177), distance=3.4, elevation=0.86, azimuth=-2.191),
    "cube": Look(target=(0.306, -0.13, 0.508), distance=2.765),
    "octahedron": Look(target=(0.302, -0.131, 0.51), distance=2.649),
    "dodecahedron": FIVE_FOLD,
    "icosahedron": FIVE_FOLD,
}


# Fitted room for --rotation-ball where ``ball_inset.beside``'s own leaves a turn under the ball.
SOLID_BALL_ROOMS = {"tetrahedron": (0.2, 1.2), "octahedron": (0.09, 1.2)}


def _solid_preset(name):
    n = max(binary_groups.solid(name).generator_orders.values())
    return Preset(
        name,
        f"the {name}'s {n}-fold turn {2 * n} times: the solid is back after {n}, the belt after {2 * n} (section 5.2)",
        _solid(name),
        look=SOLID_LOOKS[name],
        ball_room=SOLID_BALL_ROOMS.get(name),
    )


def _dirac(action, count, inner, lead, tricks=1.0):
    """A Dirac belts rig (section 3) keyed with ``action`` (a ``qd_addon.kinds.dirac_rig`` function)
    after the lead-in, each phase ``tricks`` times the pace's belt trick long (at least 5 s at a
    class's pace), captioned ``lead`` during the lead-in and then phase by phase (``_dirac_words``),
    each caption on screen long enough to read (``captions.reading_frames``)."""
    phases = DIRAC_PHASES[action.__name__]

    def build_dirac(scene, pace):
        with bpy.context.temp_override(scene=scene, collection=scene.collection):
            rig = dirac_rig.add_rig(bpy.context, count=count, inner_shape=inner)
        first = 1 + max(pace.frames(pace.lead_in_seconds), captions.reading_frames(lead, pace.fps))
        scene.frame_set(first)
        reading = max(captions.reading_frames(text, pace.fps) for text in phases)
        action(rig, scene, frames=max(pace.frames(tricks * pace.trick_seconds), reading))
        return [], None, _dirac_cues(rig, scene, first, lead, pace.fps)

    return build_dirac


DIRAC_STEP = 0.1  # the values shown: t in tenths, s (from -1 to 1) in fifths
SUB_T, SUB_S, SUB_0, SUB_1 = "\u209c", "\u209b", "\u2080", "\u2081"  # B\u209c is the paper's B_t
DIRAC_PHASES = {  # each action's captions, phase by phase
    "belt_trick": (f"the belt trick B{SUB_T} (eq. 10): the twist turns over",),
    "unfurl": (
        f"unfurling B{SUB_S},{SUB_0} (eq. 11): the ball turns 720\u00b0",
        f"unfurling B{SUB_1},{SUB_T} (eq. 11): the twist undone",
    ),
    "spin": ("spinning 720\u00b0, the belts never tangle",),
}


def _stepped(value, step=DIRAC_STEP, signed=False):
    """``value`` down to a multiple of ``step`` ("0.4"; signed: "+0.4", "\u22120.6", "+0.0")."""
    steps = math.floor(value / step + 1e-6)
    sign = MINUS if steps < 0 else "+" if signed else ""
    return f"{sign}{abs(steps) * step:.1f}"


def _dirac_words(mode, s, t):
    """The caption of a Dirac deformation in ``mode`` at (s, t), one line (clear of the ball): the
    step (eq. 10 or 11) and what it does."""
    if mode == "trick":
        return DIRAC_PHASES["belt_trick"][0]
    if mode == "unfurl":
        return DIRAC_PHASES["unfurl"][0 if t < 1e-9 else 1]
    return DIRAC_PHASES["spin"][0]


def _dirac_value(mode, s, t):
    """What a Dirac deformation's running parameter reads at (s, t): t in tenths ("t = 0.4"), or
    while the unfurling turns the ball (t = 0) s in fifths ("s = +0.2")."""
    if mode == "unfurl" and t < 1e-9:
        return f"s = {_stepped(s, 2 * DIRAC_STEP, signed=True)}"
    return f"t = {_stepped(t)}"


def _runs_of(texts, fps):
    """A cue for each run of frames (from the scene's frame 1) whose ``texts`` read the same."""
    cues, start = [], 0
    for n in range(1, len(texts) + 1):
        if n == len(texts) or texts[n] != texts[start]:
            cues.append(captions.Cue(round(start * 1000 / fps), round(n * 1000 / fps), texts[start]))
            start = n
    return cues


def _dirac_cues(rig, scene, first, lead, fps):
    """The cues of a Dirac rig keyed from frame ``first``: ``lead`` until then, then
    ``_dirac_words`` of each frame's (mode, s, t), a cue for each run of frames that reads the same."""
    return _runs_of(
        [
            lead if frame < first else _dirac_words(*dirac_rig.parameters_at(rig, frame))
            for frame in range(1, scene.frame_end + 1)
        ],
        fps,
    )


def _dirac_values(scene, fps):
    """The values of the scene's Dirac rig at every frame (``_dirac_value``), a cue a run."""
    rig = next(obj for obj in scene.objects if obj.qd.role == dirac_rig.ROLE)
    frames = range(1, scene.frame_end + 1)
    return _runs_of([_dirac_value(*dirac_rig.parameters_at(rig, frame)) for frame in frames], fps)


TOUR = (
    '"this is 1: the label 1 faces you" pause:1.5 i reset j reset k reset i j reset '
    'k k ="k k = \u22121: the labels carry no sign; the belt\'s twist tells \u22121 from 1" hold:k:360'
)
BALL = Look(target=(-0.026, 0.11, -0.046), distance=4.93, elevation=0.45, azimuth=0.5, lens=40.0)
WIDE = Look(target=(0.0, -0.3, 0.75), distance=4.1, elevation=0.75, azimuth=0.0, lens=40.0, inset=0.18)
PRESETS = {
    preset.name: preset
    for preset in (
        Preset(
            "fig1",
            "the 1 state, top and bottom views (figure 1)",
            _fig1,
            look=Look(target=(0.2, -0.158, 0.599), distance=2.62, elevation=0.56, azimuth=0.0, inset=0.0),
        ),
        Preset("fig2", "multiplication by i (red), j (green) and k (blue) (figure 2)", _fig2, look=WIDE, best=1.0),
        Preset(
            "fig3",
            "the belt trick equation k^2 = (-k)^2 (figure 3)",
            _program("k k trick"),
            look=Look(target=(0.3, -0.121, 0.503), distance=2.695),
            best=0.79,  # the trick under way: the belt twisting back, its caption shown
        ),
        Preset(
            "ijk",
            "i then j gives k, then -k returns to 1 (section 2.2)",
            _program("i j -k"),
            look=Look(target=(0.505, -0.219, 0.518), distance=3.45),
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
            look=Look(target=(0.126, -0.013, 0.929), distance=2.4, elevation=0.477, azimuth=0.029),
            best=0.75,  # the waiter's position, -j: the hand under the arm and out again (section 3)
            ball_room=(0.12, 1.2),  # the tag swings out to the right under the arm
        ),
        Preset(
            "default",
            "the tour, a lesson: 1, i, j and k one at a time, i j = k, k k = -1 (the twist, not the "
            "labels, tells -1 from 1), then holding k: the belt trick and back to 1 after 720 degrees",
            _program(TOUR),
            best=0.84,
        ),
        *(_solid_preset(name) for name in ("tetrahedron", "cube", "octahedron", "dodecahedron", "icosahedron")),
        Preset(
            "belt-trick",
            "the belt trick in the hollow ball: B_t, t from 0 to 1 (figure 3, global form)",
            _dirac(dirac_rig.belt_trick, 1, "SPHERE", "the belt trick B\u209c: one belt in the hollow ball"),
            look=BALL,
            values=_dirac_values,
        ),
        Preset(
            "unfurl",
            "the unfurling: a 720-degree twist removed without moving either end (figure 5)",
            _dirac(dirac_rig.unfurl, 1, "SPHERE", "the unfurling: a 720\u00b0 twist removed"),
            look=BALL,
            values=_dirac_values,
            best=0.75,
        ),
        Preset(
            "entanglement",
            "a cube on 8 belts spun through 720 degrees; the belts never tangle",
            _dirac(dirac_rig.spin, 8, "CUBE", "orientation entanglement: a cube on 8 belts", tricks=2.0),
            look=BALL,
            values=_dirac_values,
            best=0.35,
        ),
    )
}


def _beside_its_path(text, belt_at=(-0.6, 0.15, 0.0), path_at=(0.65, 0.1, 0.45), scale=0.75):
    """A demonstrator running ``text`` beside a paths display of its geodesic (figure 7): the
    path from 1 to q on the j = 0 slice, its marker at the tag's q every frame."""
    moves = program.parse(text)

    def build_beside_its_path(scene, pace):
        belt = add(scene, belt_at)
        with bpy.context.temp_override(scene=scene, collection=scene.collection):
            display = paths_display.add_display(bpy.context, belt, paper_to_world(path_at))
        display.scale = (scale, scale, scale)
        return [belt], key(scene, belt, moves, pace), None

    return build_beside_its_path


def _with_frame(text):
    """A demonstrator running ``text`` with its frame drawn along the spine (figure 8)."""
    moves = program.parse(text)

    def build_with_frame(scene, pace):
        belt = add(scene)
        belt.qd.show_frame = True
        return [belt], key(scene, belt, moves, pace), None

    return build_with_frame


FOLLOW_AXIS = (0.35, -0.2, 1.0)  # the turn's axis in the world: off the belt's, so the belt bends as it twists
FOLLOW_TURN_SECONDS, FOLLOW_HOLD_SECONDS = 2.6, 1.6
FOLLOW_COLOUR = (0.3, 0.55, 0.35, 1.0)  # scene linear: a sage green, apart from the belt's amber and blue
FOLLOW_SEGMENTS = (  # (a turn or a hold, its caption), one between each two keys
    ("turn", "the next key is \u2212r, the same rotation as r, but q \u00b7 (\u2212r) < 0"),
    ("hold", "the long way round: 300\u00b0 of twist for a 60\u00b0 change"),
    ("turn", "and back the long way"),
    ("hold", "Make Quaternions Continuous: \u2212r negated to r, the same rotation"),
    ("turn", "now the short way round: 60\u00b0"),
    ("hold", "and the belt shows 60\u00b0 of twist"),
    ("turn", "back to the start: every key kept its rotation"),
)


def follow_timing(pace):
    """The follow preset's story at ``pace``: [(kind, caption, first frame, frame keyed)], the lead-in
    ("", its caption, 1, its end) and then each turn and hold of FOLLOW_SEGMENTS, each long enough
    to read its caption (``captions.reading_frames``): a hold lasts longer, a turn keeps its speed
    and is keyed still until its last FOLLOW_TURN_SECONDS."""
    lead = "an object keyed with quaternions, and its belt"
    frame = 1 + max(pace.frames(pace.lead_in_seconds), captions.reading_frames(lead, pace.fps))
    story = [("", lead, 1, frame)]
    for kind, caption in FOLLOW_SEGMENTS:
        length = pace.frames(FOLLOW_TURN_SECONDS if kind == "turn" else FOLLOW_HOLD_SECONDS)
        start, frame = frame, frame + max(length, captions.reading_frames(caption, pace.fps))
        story.append((kind, caption, start, frame))
    return story


def _follow(scene, pace):
    """An object keyed with a quaternion flip and a follower's belt beside it: the flip turns it
    the long way (the belt twists 300 degrees), then the same keys made continuous
    (``core.lift.continuous``, as qd.make_quaternion_continuous does) turn it the short way, timed
    by ``follow_timing``."""
    with bpy.context.temp_override(scene=scene, collection=scene.collection):
        bpy.ops.mesh.primitive_monkey_add(size=0.5)
        bpy.ops.object.shade_smooth()
        source = bpy.context.active_object
    source.name = "Keyed Object"
    source.data.materials.append(materials.material("QD Keyed Object", FOLLOW_COLOUR))
    source.rotation_mode = "QUATERNION"
    turned = quat.from_axis_angle(FOLLOW_AXIS, math.radians(60.0))
    flipped = [quat.ONE, -turned, -turned, quat.ONE]  # as keyed: the second and third on the far side
    keys = [*flipped, *lift.continuous(flipped)]
    to_ms = lambda f: round((f - 1) * 1000 / pace.fps)  # noqa: E731
    cues = []
    for q, (kind, caption, start, frame) in zip(keys, follow_timing(pace)):
        turn = pace.frames(FOLLOW_TURN_SECONDS)
        if kind == "turn" and frame - start > turn:  # still until the turn, which keeps its speed
            source.keyframe_insert("rotation_quaternion", frame=frame - turn)
        cues.append(captions.Cue(to_ms(start), to_ms(frame), caption))
        source.rotation_quaternion = tuple(q)
        source.keyframe_insert("rotation_quaternion", frame=frame)
    scene.frame_end = frame
    with bpy.context.temp_override(scene=scene, collection=scene.collection):
        belt = follower.attach(bpy.context, source)
    return [belt], None, cues


# The rotation ball (``ball_inset``): a turn of 360 degrees about k jumps once (q = -1: that loop of
# rotations cannot shrink), two turns jump twice (q = 1: the loop shrinks, and the belt untwists).
BALL_LESSON = (
    '"the ball of rotations: each one a point, its axis times its angle" pause:4 '
    'k k ="360°: one jump to the opposite point; odd: this loop cannot shrink (q = −1)" '
    'k k ="720°: two jumps, even: this loop shrinks, and the belt untwists (q = 1)"'
)

# i j -k stays on the slice: i e^(theta j) = i cos(theta) + k sin(theta), so its path is drawn true.
PRESETS.update(
    (preset.name, preset)
    for preset in (
        Preset(
            "fig7",
            "the belt beside its geodesic from 1 to q on the j = 0 slice, in sync: i, j, -k (figure 7)",
            _beside_its_path("i j -k"),
            look=Look(target=(0.26, -0.091, 0.515), distance=3.4, azimuth=0.15),
            best=0.42,
        ),
        Preset(
            "ball",
            "the rotation ball beside the belt: k k, a loop of rotations with one jump that cannot "
            "shrink (q = -1), then k k again, two jumps, a loop that can (q = 1)",
            _program(BALL_LESSON),
            look=Look(target=(0.6, -0.1, 0.551), distance=3.431),
            best=0.41,  # q = -1 held: one jump, its caption
            pace={"hold_seconds": 5.0},
            rotation_ball=True,
        ),
        Preset(
            "follow",
            "a belt on an animator's object: a quaternion flip turns it the long way, the belt shows it, "
            "then the keys made continuous turn it the short way",
            _follow,
            look=Look(target=(0.62, 0.05, 0.35), distance=2.9, azimuth=0.1),
            best=0.22,
        ),
        Preset(
            "fig8",
            "the belt's frame along its spine: tangent (blue), binormal (red), normal (green) (figure 8)",
            _with_frame("i j -k"),
            look=Look(target=(0.512, -0.21, 0.509), distance=3.6),
            best=0.42,
        ),
    )
)


def program_preset(text, moves):
    """A one-demonstrator preset running ``moves``, the program ``text`` parsed."""
    return Preset("program", f"the program {text}", _running(moves), moves=tuple(moves))


def pace_for(preset, fps, **chosen):
    """The pace of a preset's movie at ``fps``: the preset's own durations, then those chosen
    (not None) on the command line (``max_frames`` too). ValueError for a duration out of range."""
    return pacing.Pace(fps=fps, **{**preset.pace, **{k: v for k, v in chosen.items() if v is not None}})


def animate(scene, preset, pace, at_least_seconds=0.0):
    """Build the preset in ``scene`` from frame 1 at ``pace``, the end held (the movie lasting at
    least ``at_least_seconds``); what it animated. ValueError for a narrated preset with no steps."""
    scene.frame_start = scene.frame_end = 1
    belts, schedule, cues = preset.build(scene, pace)
    if pace.narration and schedule is None:
        raise ValueError(f"the {preset.name} preset has no program steps to narrate")
    last = scene.frame_end
    scene.frame_end = max(last + pace.frames(END_HOLD_SECONDS), pace.frames(at_least_seconds))
    length_ms = round((scene.frame_end - scene.frame_start + 1) * 1000 / pace.fps)
    if cues is None:
        cues = captions.cues(schedule) if schedule is not None else [captions.Cue(0, length_ms, preset.title)]
    cues = [*cues[:-1], replace(cues[-1], end=length_ms)]  # the last caption stays to the end
    values = preset.values(scene, pace.fps) if preset.values is not None else []
    if schedule is not None:
        first = schedule.segments[0].end
    else:  # the motion starts where the lead-in's caption ends
        first = 1 + (round(cues[0].end * pace.fps / 1000) if len(cues) > 1 else pace.frames(pace.lead_in_seconds))
    return Animated(belts, schedule, cues, (min(first, last), last), values)


def cues_between(animated, start, end, fps, cues=None):
    """The animated captions (or ``cues``, such as a narration's) of the scene frames ``start`` to
    ``end`` (a movie of just those frames): shifted to begin at 0, cut to its length, the empty
    ones left out."""
    offset, length = round((start - 1) * 1000 / fps), round((end - start + 1) * 1000 / fps)
    cut = [
        captions.Cue(max(0, cue.start - offset), min(length, cue.end - offset), cue.text)
        for cue in (animated.cues if cues is None else cues)
    ]
    return [cue for cue in cut if cue.end > cue.start]


def chapters(animated, start, end, fps):
    """Chapter marks [(seconds, title)] of the scene frames ``start`` to ``end``: one a step of the
    schedule (None without one), from the movie's start."""
    if animated.schedule is None:
        return None
    marks = [(seconds - (start - 1) / fps, title) for seconds, title in captions.chapters(animated.schedule)]
    inside = [(max(0.0, seconds), title) for seconds, title in marks if seconds < (end - start + 1) / fps]
    return [mark for n, mark in enumerate(inside) if n + 1 == len(inside) or inside[n + 1][0] > 0.0] or None


def key_frames(scene, animated, preset):
    """Frames of an animated preset's start, its motion's middle, its end, its best still and,
    where its schedule has one, the middle of its first belt trick ("trick")."""
    first, last = animated.motion
    frames = {
        "start": 1,
        "middle": (first + last) // 2,
        "end": scene.frame_end,
        "best": max(1, round(first + preset.best * (last - first))),
    }
    tricks = [trick for segment in animated.schedule.segments for trick in segment.tricks] if animated.schedule else []
    if tricks:
        frames["trick"] = 1 + sum(tricks[0]) // 2  # the schedule's frame 0 is the scene's frame 1
    return frames
