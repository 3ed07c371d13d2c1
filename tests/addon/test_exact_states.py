"""The state through every path: the panel's buttons, Run Program, Interactive Mode and the redo
panel reach the core's state for the same moves, frame for frame, whatever the sequence."""

import copy
import math

import bpy
import numpy as np
import pytest

from qd_addon import timeline
from qd_addon.blender import animation, exact_states
from qd_addon.core import Demonstrator, State
from qd_addon.presentation import pacing
from qd_addon.presentation.program import parse

AXES = ("i", "j", "k", "-i", "-j", "-k")
BUTTONS = AXES + ("reset", "trick")


def keys(belt):
    """The state's keys: frames (n,) and values (n, 7), w then q, as Blender holds them."""
    curves = animation.state_fcurves(belt)
    if not curves:
        return np.empty(0), np.empty((0, 7))
    channels = [curves[path, index] for path, size in (("qd.w", 3), ("qd.q", 4)) for index in range(size)]
    frames = np.array([point.co[0] for point in channels[0].keyframe_points])
    values = np.array([[point.co[1] for point in curve.keyframe_points] for curve in channels]).T
    return frames, values


def pace(belt):
    """The pace of the belt's settings at the scene's frame rate, no lead-in: what the operators
    key (the add-on's Pace is built the same way in timeline.pace_of)."""
    render, settings = bpy.context.scene.render, belt.qd
    return pacing.Pace(
        fps=render.fps / render.fps_base,
        multiply_seconds=settings.multiply_seconds,
        hold_seconds=settings.hold_seconds,
        trick_seconds=settings.trick_seconds,
        reset_seconds=settings.reset_seconds,
        lead_in_seconds=0.0,
    )


def core_demonstrator(belt):
    return Demonstrator(epsilon=belt.qd.epsilon, s_max=belt.qd.s_max, belt_trick=belt.qd.belt_trick)


def the_belt():
    return next(obj for obj in bpy.context.scene.objects if obj.qd.role == "BELT")


def press(token, program=False):
    """A button of the panel (or Run Program), as the interface calls it: with an undo step."""
    if program:
        return bpy.ops.qd.run_program("EXEC_DEFAULT", True, program=token)
    if token in AXES:
        return bpy.ops.qd.multiply("EXEC_DEFAULT", True, axis=token)
    return {"reset": bpy.ops.qd.reset, "trick": bpy.ops.qd.belt_trick}[token]("EXEC_DEFAULT", True)


def test_i_j_k_one_at_a_time_key_what_the_program_i_j_k_keys(belt):
    """The issue's case: k after i and j turns the tag to -1 in one multiplication's frames, the
    belt twisted a full turn about k (no belt trick), and the keys are those of Run Program."""
    scene = bpy.context.scene
    frames = []
    for axis in "ijk":
        start = scene.frame_current
        bpy.ops.qd.multiply(axis=axis)
        frames.append(scene.frame_current - start)
    reference = pacing.schedule(parse("i j k"), pace(belt), core_demonstrator(belt))
    assert frames == [segment.end - segment.start for segment in reference.segments[1:]]
    assert frames[2] == frames[0]  # a half turn each, 96 frames at 24 fps
    np.testing.assert_allclose(belt.qd.w, [0, 0, math.pi], atol=1e-6)
    by_buttons = keys(belt)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.qd.add_demonstrator()
    bpy.ops.qd.run_program(program="i j k")
    by_program = keys(the_belt())
    np.testing.assert_array_equal(by_buttons[0], by_program[0])
    np.testing.assert_array_equal(by_buttons[1], by_program[1])


def test_keys_that_qd_did_not_key_are_taken_as_they_are_rounding_undone(belt):
    """Keys with no exact state behind them (a file from before, keys edited by hand): the state at
    rest on the tag's group (eq. 20) is the element, and a product a rounding from -1 is -1."""
    scene = bpy.context.scene
    for axis in ("i", "j", "k"):
        belt.pop(exact_states.PROPERTY, None)
        start = scene.frame_current
        bpy.ops.qd.multiply(axis=axis)
        assert scene.frame_current - start == 96
    np.testing.assert_allclose(belt.qd.w, [0, 0, math.pi], atol=1e-6)


def test_a_state_is_recalled_from_its_single_precision_rounding(belt):
    w = np.array([[0.0, 0.0, math.pi / 2], [0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.3, 0.2, 0.1]])
    q = np.array([[math.cos(np.linalg.norm(v)), *np.sin(np.linalg.norm(v)) * v / np.linalg.norm(v)] for v in w])
    exact_states.remember(belt, w, q)
    assert exact_states.recall(belt, w[1].astype(np.float32).tolist()) == State(q[1], w[1])  # held
    assert exact_states.recall(belt, w[3].astype(np.float32).tolist()) == State(q[3], w[3])  # the last
    assert exact_states.recall(belt, w[0].astype(np.float32).tolist()) is None  # moving on: not a start
    assert exact_states.recall(belt, [0.1, 0.2, 0.30001]) is None
    many = np.zeros((2 * exact_states.MOST + 20, 3))
    many[:, 0] = np.repeat(np.linspace(0.0, 1.0, len(many) // 2), 2)  # each state held a frame
    exact_states.remember(belt, many, np.tile([1.0, 0, 0, 0], (len(many), 1)))
    assert len(belt[exact_states.PROPERTY]) == 7 * exact_states.MOST


class Reference:
    """The core demonstrator and presentation.pacing fed the same moves: the keys they make."""

    def __init__(self, belt):
        self.demonstrator, self.pace = core_demonstrator(belt), pace(belt)
        self.frame, self.keyed = 1, {}  # the playhead; {frame: (w, q)}

    def program(self, text):
        """The timeline of ``text`` from the state reached, keyed from the playhead on (its first
        frame the start state); ValueError as the core raises it."""
        line = pacing.schedule(parse(text), self.pace, self.demonstrator)
        self.keyed.update({self.frame + n: (w, q) for n, (w, q) in enumerate(zip(line.w, line.q))})
        self.frame += line.frames - 1

    def steps(self, axis, count):
        """Interactive Mode's ticks, recorded: a step a frame after the playhead."""
        for _ in range(count):
            state = self.demonstrator.step(axis)
            self.frame += 1
            self.keyed[self.frame] = state.w, state.q

    def keys(self):
        frames = sorted(self.keyed)
        return np.array(frames), np.array([np.concatenate(self.keyed[frame]) for frame in frames])


def interactive_session(rng, reference):
    """Interactive Mode with Record on: one demonstrator from invoke on, a few ticks of held keys."""
    scene, belt = bpy.context.scene, the_belt()
    demonstrator = timeline.demonstrator_at(belt, scene.frame_current)  # what invoke does
    for _ in range(rng.integers(1, 4)):
        axis, count = str(rng.choice(AXES)), int(rng.integers(1, 40))
        timeline.interactive_tick(belt, scene, demonstrator, axis, record=True, steps=count)
        reference.steps(axis, count)
    bpy.ops.ed.undo_push(message="Interactive Mode")


@pytest.mark.parametrize("seed", range(24))
def test_every_path_reaches_the_cores_state_frame_for_frame(empty_scene, seed):
    """Random sequences of presses (buttons, programs, interactive sessions, the redo panel
    changing the last button's axis) key, frame for frame, what the core demonstrator and the
    pacing key for the same moves, each key the core's state rounded to single precision; the
    state read back at the end is the core's own, bit for bit."""
    rng = np.random.default_rng(seed)
    bpy.ops.ed.undo_push(message="start")
    bpy.ops.qd.add_demonstrator("EXEC_DEFAULT", True)
    reference = Reference(the_belt())
    last = None  # (the reference before the last button, its token) while the redo panel may change it
    for _ in range(8):
        kind = rng.choice(["button", "button", "button", "program", "interactive", "redo"])
        if kind == "interactive":
            interactive_session(rng, reference)
            last = None
            continue
        if kind == "redo" and last is not None:  # Adjust Last Operation: undone, then again with another axis
            reference, token = copy.deepcopy(last[0]), str(rng.choice(AXES))
            bpy.ops.ed.undo()
            press(token)
            reference.program(token)
            continue
        program = kind == "program"
        token = " ".join(rng.choice(BUTTONS, size=rng.integers(2, 4))) if program else str(rng.choice(BUTTONS))
        before = copy.deepcopy(reference)
        try:
            reference.program(token)
        except ValueError:  # a belt trick away from -1: refused, nothing keyed
            reference = before
            kept = keys(the_belt())
            with pytest.raises(RuntimeError, match="-1"):
                press(token, program)
            np.testing.assert_array_equal(keys(the_belt())[1], kept[1])
            continue
        assert press(token, program) == {"FINISHED"}
        last = (before, token) if token in AXES else None
    belt = the_belt()
    frames, values = keys(belt)
    expected_frames, expected = reference.keys()
    np.testing.assert_array_equal(frames, expected_frames)
    np.testing.assert_array_equal(values, expected.astype(np.float32))
    assert bpy.context.scene.frame_current == reference.frame
    assert timeline.demonstrator_at(belt, reference.frame).state == reference.demonstrator.state
    np.testing.assert_allclose(belt.qd.w, reference.demonstrator.w, atol=1e-6)
