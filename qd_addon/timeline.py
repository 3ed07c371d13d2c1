"""What the operators do, as plain functions: animate demonstrator states into keyframes.

Each action starts from the state keyed at the current frame, runs the core demonstrator,
keys the states one step per frame (scaled by the belt's steps-per-frame setting) and moves
the playhead to the end. Bad input, settings out of range included, raises ValueError before
anything is keyed: the keys and the frame stay exactly as they were.
"""

import math

import numpy as np

from . import animation, demonstrator_rig, validation
from .core import Demonstrator, binary_groups, parse_program, quat
from .core import belt as core_belt


LAST_FRAME = 1_048_574  # Blender's MAXFRAME


def demonstrator_at(belt, frame, group=None):
    """A core Demonstrator in the belt's state at ``frame``, with the belt's settings.

    Keys hold single precision. With ``group`` (unit quaternions, (n, 4)), a state within
    1e-5 of an element starts from the element itself, so that products of generators stay
    exact (to 1e-12) however many are chained.
    """
    settings = belt.qd
    w = np.array(animation.geodesic_at(belt, frame), dtype=float)
    if group is not None:
        try:
            element = group[binary_groups.element_index(group, quat.exp(core_belt.as_belt_state(w)), tol=1e-5)]
            w = quat.log(element, axis_at_minus_one=w if np.any(w) else (0, 0, 1))
        except ValueError:  # between elements: start where the keys are
            pass
    epsilon, s_max = validation.check(settings, ("epsilon", "s_max"))
    return Demonstrator.from_geodesic(w, epsilon=epsilon, s_max=s_max, belt_trick=settings.belt_trick)


def animate(belt, scene, run, group=None):
    """Key the states ``run(demonstrator)`` returns from the current frame on; the end frame.

    The start state is keyed at the current frame too, so that the motion starts from it.
    ``group``: see ``demonstrator_at``.
    """
    start_frame = scene.frame_current
    (steps_per_frame,) = validation.check(belt.qd, ("steps_per_frame",))
    demonstrator = demonstrator_at(belt, start_frame, group)
    start = demonstrator.state
    states = run(demonstrator)
    if not states:
        raise ValueError("nothing to animate: the program is empty")
    frames = start_frame + np.arange(len(states) + 1) / steps_per_frame
    if frames[-1] > LAST_FRAME:
        raise ValueError(f"the animation would end at frame {math.ceil(frames[-1])}, past Blender's last frame "
                         f"{LAST_FRAME}: shorten it or raise the steps per frame")
    animation.keyframe_states(belt, frames, [start, *states])
    end_frame = math.ceil(frames[-1] - 1e-9)
    scene.frame_end = max(scene.frame_end, end_frame)
    scene.frame_set(end_frame)
    return end_frame


def multiply(belt, scene, axis):
    return animate(belt, scene, lambda demonstrator: demonstrator.multiply(axis))


def reset(belt, scene):
    return animate(belt, scene, lambda demonstrator: [demonstrator.reset()])


def run_program(belt, scene, program):
    parse_program(program)  # raises before anything is keyed
    return animate(belt, scene, lambda demonstrator: demonstrator.run(program))


def belt_trick(belt, scene):
    return animate(belt, scene, lambda demonstrator: demonstrator.belt_trick())


def group_name(belt):
    """The binary group of what the belt carries: "tag" (eq. 20) or a solid's name (section 5.2)."""
    return "tag" if belt.qd.tag_shape == "TAG" else belt.qd.tag_shape.lower()


def multiply_generator(belt, scene, generator):
    """Multiply by a generator of the belt's binary group, animated like ``multiply``."""
    gens = binary_groups.generators(group_name(belt))
    if generator not in gens:
        raise ValueError(f"unknown generator {generator!r} for the {group_name(belt)}: expected one of "
                         f"{', '.join(gens)}")
    return animate(belt, scene, lambda demonstrator: demonstrator.multiply_by(gens[generator]),
                   group=binary_groups.binary_group(group_name(belt)))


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
    if record:
        frames = list(range(scene.frame_current + 1, scene.frame_current + 1 + len(states)))
        animation.keyframe_states(belt, frames, states)
        scene.frame_end = max(scene.frame_end, frames[-1])
        scene.frame_set(frames[-1])
    else:
        belt.qd["w"], belt.qd["q"] = states[-1].w.tolist(), states[-1].q.tolist()
        demonstrator_rig.refresh(belt)
    return states[-1]
