"""Operators: animation and keys, reports on a wrong context or bad input, undo, interactive mode."""

import math

import bpy
import numpy as np
import pytest

from qd_addon import animation, timeline
from qd_addon.core import Demonstrator
from tests.addon.helpers import evaluated_vertices, expected_states, ribbon


def keyed(belt):
    """Every key of the state channels, as {(path, index): [(frame, value), ...]}."""
    return {channel: [tuple(p.co) for p in curve.keyframe_points]
            for channel, curve in sorted(animation.state_fcurves(belt).items())}


def test_multiply_keys_one_step_a_frame_and_moves_the_playhead(belt):
    scene = bpy.context.scene
    assert bpy.ops.qd.multiply(axis="i") == {"FINISHED"}
    states = expected_states("i")
    assert scene.frame_current == len(states)  # frame 1 holds the start state
    np.testing.assert_allclose(belt.qd.q, [0, 1, 0, 0], atol=1e-7)
    keys = keyed(belt)
    assert len(keys) == 7 and all(len(points) == len(states) for points in keys.values())
    assert [p.interpolation for p in animation.state_fcurves(belt)["qd.w", 0].keyframe_points] == ["LINEAR"] * len(states)
    np.testing.assert_allclose([v for _, v in keys["qd.w", 0]], [s.w[0] for s in states], atol=1e-7)


def test_speed_scales_the_frames(belt):
    belt.qd.steps_per_frame = 2.0
    bpy.ops.qd.multiply(axis="j")
    assert bpy.context.scene.frame_current == 1 + math.ceil(len(expected_states("j")[1:]) / 2)


def test_multiplying_from_a_later_frame_continues_from_the_state_there(belt):
    scene = bpy.context.scene
    bpy.ops.qd.multiply(axis="i")
    bpy.ops.qd.multiply(axis="j")
    np.testing.assert_allclose(belt.qd.q, [0, 0, 0, 1], atol=1e-7)  # ij = k
    bpy.ops.qd.multiply(axis="-k")
    np.testing.assert_allclose(belt.qd.q, [1, 0, 0, 0], atol=1e-7)  # k(-k) = 1
    scene.frame_set(80)  # back at i: multiplying again replaces everything after it
    bpy.ops.qd.multiply(axis="i")
    np.testing.assert_allclose(belt.qd.q, [-1, 0, 0, 0], atol=1e-7)
    assert max(f for f, _ in keyed(belt)["qd.w", 0]) == scene.frame_current


def test_reset_keys_the_1_state(belt):
    bpy.ops.qd.run_program(program="i j")
    bpy.ops.qd.reset()
    np.testing.assert_array_equal(belt.qd.w, [0, 0, 0])
    np.testing.assert_array_equal(belt.qd.q, [1, 0, 0, 0])


def test_belt_trick_operator_reproduces_k_squared_equals_minus_k_squared(belt):
    scene = bpy.context.scene
    bpy.ops.qd.run_program(program="k k")
    np.testing.assert_allclose(belt.qd.w, [0, 0, math.pi], atol=1e-6)
    start = scene.frame_current
    assert bpy.ops.qd.belt_trick() == {"FINISHED"}
    np.testing.assert_allclose(belt.qd.w, [0, 0, -math.pi], atol=1e-6)
    assert scene.frame_current - start == math.ceil(math.pi / belt.qd.s_max)
    scene.frame_set(start + 16)  # half way the geodesic passes through i (figure 4)
    np.testing.assert_allclose(belt.qd.w, [math.pi, 0, 0], atol=0.2)


def test_plate_trick_j4_is_1_with_the_belt_untwisted(belt):
    bpy.ops.qd.run_program(program="j j")
    bpy.ops.qd.belt_trick()
    bpy.ops.qd.run_program(program="j j")
    np.testing.assert_allclose(belt.qd.q, [1, 0, 0, 0], atol=1e-7)
    np.testing.assert_allclose(belt.qd.w, [0, 0, 0], atol=1e-7)


def snapshot(scene):
    belts = [o for o in scene.objects if o.qd.is_belt]
    return (scene.frame_current, scene.frame_end, sorted(o.name for o in bpy.data.objects),
            [keyed(b) for b in belts], [tuple(b.qd.w) for b in belts])


@pytest.mark.parametrize("call", [
    lambda: bpy.ops.qd.multiply(axis="i"), lambda: bpy.ops.qd.reset(), lambda: bpy.ops.qd.belt_trick(),
    lambda: bpy.ops.qd.run_program(program="i"), lambda: bpy.ops.qd.interactive("INVOKE_DEFAULT"),
])
def test_operators_without_a_demonstrator_report_and_change_nothing(call):
    bpy.ops.mesh.primitive_cube_add()
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match="Select a quaternion demonstrator|3D Viewport"):
        call()
    assert snapshot(bpy.context.scene) == before


@pytest.mark.parametrize("program, message", [("i x j", "'x'"), ("", "empty"), ("k 2 reset -q", "'2', '-q'")])
def test_bad_programs_report_by_name_and_key_nothing(belt, program, message):
    belt.qd.program = ""
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.qd.run_program(program=program)
    assert snapshot(bpy.context.scene) == before


def test_belt_trick_away_from_minus_one_reports_and_changes_nothing(belt):
    bpy.ops.qd.multiply(axis="i")
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match="-1 state"):
        bpy.ops.qd.belt_trick()
    assert snapshot(bpy.context.scene) == before


def test_operators_find_the_belt_from_any_part(belt):
    root = belt.parent
    bpy.context.view_layer.objects.active = root
    assert bpy.ops.qd.multiply(axis="k") == {"FINISHED"}
    tag = next(child for child in belt.children if child.qd.role == "TAG")
    assert timeline.find_belt(tag) == belt and timeline.find_belt(root) == belt


def test_duplicated_demonstrators_are_independent(belt):
    root = belt.parent
    bpy.ops.object.select_all(action="DESELECT")
    root.select_set(True)
    bpy.context.view_layer.objects.active = root
    bpy.ops.object.select_grouped(type="CHILDREN_RECURSIVE", extend=True)
    bpy.ops.object.duplicate()
    copy = next(o for o in bpy.context.selected_objects if o.qd.is_belt)
    assert copy != belt and timeline.find_belt(copy.parent) == copy
    bpy.context.view_layer.objects.active = copy
    bpy.ops.qd.multiply(axis="j")
    np.testing.assert_allclose(evaluated_vertices(copy), ribbon(copy.qd, [0, math.pi / 2, 0]), atol=2e-6)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [0, 0, 0]), atol=2e-6)


def test_undo_restores_the_state_and_keys(belt, tmp_path):
    """Blender's undo in Object Mode restores the file's data (memfile undo). The bpy module
    has no window, so ed.undo cannot run here; this test restores a copy saved before the
    multiplication, the same data undo restores, and checks the driver's undo handler."""
    assert "UNDO" in bpy.types.QD_OT_multiply.bl_options
    bpy.ops.qd.multiply(axis="i")
    before = snapshot(bpy.context.scene)
    saved = tmp_path / "before.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(saved), copy=True)
    bpy.ops.qd.multiply(axis="j")
    assert snapshot(bpy.context.scene) != before
    bpy.ops.wm.open_mainfile(filepath=str(saved))
    assert any(h.__module__ == "qd_addon.driver" for h in bpy.app.handlers.undo_post)
    for handler in bpy.app.handlers.undo_post:
        handler(bpy.context.scene)
    assert snapshot(bpy.context.scene) == before
    belt = next(o for o in bpy.context.scene.objects if o.qd.is_belt)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [math.pi / 2, 0, 0]), atol=2e-6)


def test_interactive_ticks_step_reset_and_record(belt):
    scene = bpy.context.scene
    demonstrator = timeline.demonstrator_at(belt, scene.frame_current)
    reference = Demonstrator(epsilon=belt.qd.epsilon, s_max=belt.qd.s_max)  # the belt's float32 settings
    for _ in range(10):
        state = timeline.interactive_tick(belt, scene, demonstrator, "k", record=False)
        np.testing.assert_array_equal(state.w, reference.step("k").w)
    assert scene.frame_current == 1 and not animation.state_fcurves(belt)
    np.testing.assert_allclose(belt.qd.w, reference.w, atol=1e-7)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, reference.w), atol=2e-6)
    for _ in range(5):
        timeline.interactive_tick(belt, scene, demonstrator, "-i", record=True)
        reference.step("-i")
    timeline.interactive_tick(belt, scene, demonstrator, None, record=True)
    assert scene.frame_current == 7
    np.testing.assert_array_equal(belt.qd.w, [0, 0, 0])
    scene.frame_set(6)
    np.testing.assert_allclose(belt.qd.w, reference.w, atol=1e-7)
