"""What the operators do, as plain functions: animate demonstrator states into keyframes.

Each action starts from the state keyed at the current frame, runs the core demonstrator
through its schedule (``presentation.pacing``: each turn eased in and out, the state reached held,
a belt trick at its own slower pace), keys the state at every frame and moves the playhead to
the end. The pace comes from the belt's settings and the scene's frame rate. Bad input,
settings out of range included, raises ValueError before anything is keyed: the keys and the
frame stay exactly as they were.
"""

import numpy as np

from .blender import animation, exact_states, validation
from .core import Demonstrator, binary_groups, quat
from .core import belt as core_belt
from .kinds import demonstrator_rig
from .presentation import pacing, program, typeset

PACE_SETTINGS = ("multiply_seconds", "hold_seconds", "trick_seconds", "reset_seconds")
LAST_FRAME = 1_048_574  # Blender's MAXFRAME


def demonstrator_at(belt, frame, group=None):
    """A core Demonstrator in the belt's state at ``frame``, with the belt's settings.

    Keys hold single precision: the state qd keyed there is recalled exactly
    (``blender.exact_states``, which says why nothing may be decided from a rounded state).
    Keys that qd did not key (edited by hand, or saved by a qd that kept no exact states) are
    the state as they are, except that a state within 1e-5 of an element of ``group`` (unit
    quaternions, (n, 4); default the tag's group of eq. 20, +-1, +-i, +-j, +-k, where every
    multiplication by an imaginary comes to rest) starts from the element itself, its
    rounding undone.
    """
    settings = belt.qd
    epsilon, s_max = validation.check(settings, ("epsilon", "s_max"))
    w = np.array(animation.geodesic_at(belt, frame), dtype=float)
    exact = exact_states.recall(belt, w)
    if exact is not None:
        return Demonstrator.from_state(exact, epsilon=epsilon, s_max=s_max, belt_trick=settings.belt_trick)
    group = binary_groups.binary_group("tag") if group is None else group
    try:
        element = group[binary_groups.element_index(group, quat.exp(core_belt.as_belt_state(w)), tol=1e-5)]
        w = quat.log(element, axis_at_minus_one=w if np.any(w) else (0, 0, 1))
    except ValueError:  # between elements: start where the keys are
        pass
    return Demonstrator.from_geodesic(w, epsilon=epsilon, s_max=s_max, belt_trick=settings.belt_trick)


def pace_of(belt, scene):
    """The pace the belt's settings ask for at the scene's frame rate, with no lead-in (an
    operator's motion starts at the current frame)."""
    durations = dict(zip(PACE_SETTINGS, validation.check(belt.qd, PACE_SETTINGS)))
    return pacing.Pace(fps=scene.render.fps / scene.render.fps_base, lead_in_seconds=0.0, **durations)


def animate_schedule(belt, scene, moves, group=None, pace=None, retime=None):
    """Key the schedule of ``moves`` (``presentation.program`` moves) from the
    current frame on (its frame 0, the start state, at the current frame); the schedule.

    ``group``: see ``demonstrator_at``; ``pace``: default ``pace_of(belt, scene)``; ``retime``: a
    function of the schedule that gives the one keyed (``presentation.captions.readable``: the
    holds made long enough to read the captions).
    """
    start_frame = scene.frame_current
    pace = pace_of(belt, scene) if pace is None else pace
    schedule = pacing.schedule(moves, pace, demonstrator_at(belt, start_frame, group))
    if retime is not None:
        schedule = retime(schedule)
    if schedule.frames < 2:
        raise ValueError("nothing to animate: the program is empty")
    end_frame = start_frame + schedule.frames - 1
    if end_frame > LAST_FRAME:
        raise ValueError(
            f"the animation would end at frame {end_frame}, past Blender's last frame {LAST_FRAME}: "
            f"shorten it or speed it up"
        )
    animation.keyframe_states(belt, np.arange(start_frame, end_frame + 1), schedule.w, schedule.q)
    exact_states.remember(belt, schedule.w, schedule.q)
    scene.frame_end = max(scene.frame_end, end_frame)
    scene.frame_set(end_frame)
    return schedule


def animate(belt, scene, moves, group=None):
    """``animate_schedule``'s keys; the last frame keyed (where the playhead is left)."""
    animate_schedule(belt, scene, moves, group)
    return scene.frame_current


def multiply(belt, scene, axis):
    return animate(belt, scene, [program.Multiply(axis, 1, axis=axis)])


def reset(belt, scene):
    return animate(belt, scene, [program.Reset("reset", 1)])


def run_program(belt, scene, moves):
    """Key a program's ``moves`` (``presentation.program.parse``); ValueError, before any key, for
    a caption that does not fit in two lines of a frame at the scene's render size
    (``presentation.typeset.fit_caption``)."""
    check_captions_fit(moves, (scene.render.resolution_x, scene.render.resolution_y))
    return animate(belt, scene, moves)


def check_captions_fit(moves, resolution):
    """ValueError naming the first written caption of ``moves`` that cannot wrap to two lines
    in a frame of ``resolution`` (how many characters fit)."""
    for text in program.written_captions(moves):
        typeset.fit_caption(text, resolution)


def belt_trick(belt, scene):
    return animate(belt, scene, [program.BeltTrick("trick", 1)])


def group_name(belt):
    """The binary group of what the belt carries: "tag" (eq. 20) or a solid's name (section 5.2)."""
    return "tag" if belt.qd.tag_shape == "TAG" else belt.qd.tag_shape.lower()


def multiply_generator(belt, scene, generator):
    """Multiply by a generator of the belt's binary group, animated like ``multiply``."""
    gens = binary_groups.generators(group_name(belt))
    if generator not in gens:
        raise ValueError(
            f"unknown generator {program.shown(generator)} for the {group_name(belt)}: expected one of {', '.join(gens)}"
        )
    move = program.MultiplyBy(generator, 1, name=generator, q=tuple(gens[generator]))
    return animate(belt, scene, [move], group=binary_groups.binary_group(group_name(belt)))


def group_element(belt, tolerance=1e-5):
    """(index, shortest word, q) of the belt's state in its binary group, or None between elements.

    The state is stored in single precision, hence the tolerance.
    """
    name = group_name(belt)
    group = binary_groups.binary_group(name)
    try:
        index = binary_groups.element_index(group, quat.exp(core_belt.as_belt_state(belt.qd.w)), tol=tolerance)
    except ValueError:
        return None
    return index, binary_groups.shortest_word(name, group[index]), group[index]


def interactive_tick(belt, scene, demonstrator, axis, record, steps=1):
    """One tick of interactive mode: ``steps`` steps by ``axis`` (or a reset, axis None), then
    key them a step a frame and show the last frame, or just show the last state."""
    states = [demonstrator.reset()] if axis is None else [demonstrator.step(axis) for _ in range(steps)]
    w, q = [s.w for s in states], [s.q for s in states]
    if record:
        frames = list(range(scene.frame_current + 1, scene.frame_current + 1 + len(states)))
        animation.keyframe_states(belt, frames, w, q)
        scene.frame_end = max(scene.frame_end, frames[-1])
        scene.frame_set(frames[-1])
    else:
        belt.qd["w"], belt.qd["q"] = w[-1].tolist(), q[-1].tolist()
        demonstrator_rig.refresh(belt)
    exact_states.remember(belt, w[-1:], q[-1:])
    return states[-1]
