"""Operators: animation and keys, reports on a wrong context or bad input, undo, interactive mode."""

import math

import bpy
import numpy as np
import pytest

from qd_addon import timeline
from qd_addon.blender import animation, lookup
from qd_addon.core import Demonstrator
from qd_addon.presentation.program import parse
from tests.addon.helpers import evaluated_vertices, paced_states, ribbon


def keyed(belt):
    """Every key of the state channels, as {(path, index): [(frame, value), ...]}."""
    return {
        channel: [tuple(p.co) for p in curve.keyframe_points]
        for channel, curve in sorted(animation.state_fcurves(belt).items())
    }


def test_multiply_keys_an_eased_turn_and_a_hold_and_moves_the_playhead(belt):
    scene = bpy.context.scene
    assert bpy.ops.qd.multiply(axis="i") == {"FINISHED"}
    states = paced_states("i")
    assert scene.frame_current == len(states)  # frame 1 holds the start state
    np.testing.assert_allclose(belt.qd.q, [0, 1, 0, 0], atol=1e-7)
    keys = keyed(belt)
    assert len(keys) == 7 and all(len(points) == len(states) for points in keys.values())
    assert [p.interpolation for p in animation.state_fcurves(belt)["qd.w", 0].keyframe_points] == ["LINEAR"] * len(
        states
    )
    np.testing.assert_allclose([v for _, v in keys["qd.w", 0]], [s.w[0] for s in states], atol=1e-7)
    angle = np.array([v for _, v in keys["qd.w", 0]])  # w = (theta/2) i: half the tag's turn
    fps = scene.render.fps / scene.render.fps_base
    held = int(np.sum(np.isclose(angle, np.pi / 2, atol=1e-6)))
    assert held >= 2.5 * fps  # the state reached is held
    turn = np.diff(angle[: len(angle) - held + 1])
    assert (turn >= 0).all() and turn[0] < 0.25 * turn.max() and turn[-1] < 0.25 * turn.max()  # eased in and out
    assert len(turn) == pytest.approx(1.5 * fps, abs=1)  # a half turn in the turn time


def test_the_turn_time_scales_the_turn_not_the_hold(belt):
    bpy.ops.qd.multiply(axis="j")
    quick = bpy.context.scene.frame_current
    bpy.ops.qd.reset()
    start = bpy.context.scene.frame_current
    belt.qd.multiply_seconds = 3.0
    bpy.ops.qd.multiply(axis="j")
    fps = bpy.context.scene.render.fps
    assert bpy.context.scene.frame_current - start == pytest.approx(2 * (quick - 1) - round(2.5 * fps), abs=2)


def test_multiplying_from_a_later_frame_continues_from_the_state_there(belt):
    scene = bpy.context.scene
    bpy.ops.qd.multiply(axis="i")
    at_i = scene.frame_current
    bpy.ops.qd.multiply(axis="j")
    np.testing.assert_allclose(belt.qd.q, [0, 0, 0, 1], atol=1e-7)  # ij = k
    bpy.ops.qd.multiply(axis="-k")
    np.testing.assert_allclose(belt.qd.q, [1, 0, 0, 0], atol=1e-7)  # k(-k) = 1
    scene.frame_set(at_i)  # back at i: multiplying again replaces everything after it
    bpy.ops.qd.multiply(axis="i")
    np.testing.assert_allclose(belt.qd.q, [-1, 0, 0, 0], atol=1e-7)
    assert max(f for f, _ in keyed(belt)["qd.w", 0]) == scene.frame_current


def test_reset_keys_the_1_state(belt):
    bpy.ops.qd.run_program(program="i j")
    bpy.ops.qd.reset()
    np.testing.assert_array_equal(belt.qd.w, [0, 0, 0])
    np.testing.assert_array_equal(belt.qd.q, [1, 0, 0, 0])


def test_reset_takes_the_reset_time_and_never_less_than_a_turn(belt):
    scene, fps = bpy.context.scene, bpy.context.scene.render.fps
    bpy.ops.qd.multiply(axis="j")
    for reset_seconds, seconds in ((4.0, 4.0), (0.5, 1.5)):  # 1.5 s: a half turn at the turn time
        belt.qd.reset_seconds = reset_seconds
        start = scene.frame_current
        bpy.ops.qd.reset()
        angles = np.array([animation.geodesic_at(belt, frame)[1] for frame in range(start, scene.frame_current + 1)])
        assert np.count_nonzero(np.diff(angles)) == pytest.approx(seconds * fps, abs=1)  # keys are single precision
        bpy.ops.qd.multiply(axis="j")


def test_belt_trick_operator_reproduces_k_squared_equals_minus_k_squared(belt):
    scene = bpy.context.scene
    bpy.ops.qd.run_program(program="k k")
    np.testing.assert_allclose(belt.qd.w, [0, 0, math.pi], atol=1e-6)
    start = scene.frame_current
    assert bpy.ops.qd.belt_trick() == {"FINISHED"}
    np.testing.assert_allclose(belt.qd.w, [0, 0, -math.pi], atol=1e-6)
    w = np.array([animation.geodesic_at(belt, frame) for frame in range(start, scene.frame_current + 1)])
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), math.pi, atol=1e-5)  # the tag stays at -1 throughout
    arrived = start + int(np.argmax(np.isclose(w[:, 2], -math.pi, atol=1e-6)))
    assert arrived - start >= 2.0 * scene.render.fps  # the trick takes its time: at least 2 s
    assert np.min(np.linalg.norm(w - [math.pi, 0, 0], axis=1)) < 0.2  # half way through i (figure 4)


def test_plate_trick_j4_is_1_with_the_belt_untwisted(belt):
    bpy.ops.qd.run_program(program="j j")
    bpy.ops.qd.belt_trick()
    bpy.ops.qd.run_program(program="j j")
    np.testing.assert_allclose(belt.qd.q, [1, 0, 0, 0], atol=1e-7)
    np.testing.assert_allclose(belt.qd.w, [0, 0, 0], atol=1e-7)


def snapshot(scene):
    belts = [o for o in scene.objects if o.qd.role == "BELT"]
    return (
        scene.frame_current,
        scene.frame_end,
        sorted(o.name for o in bpy.data.objects),
        [keyed(b) for b in belts],
        [tuple(b.qd.w) for b in belts],
    )


@pytest.mark.parametrize(
    "call",
    [
        lambda: bpy.ops.qd.multiply(axis="i"),
        lambda: bpy.ops.qd.reset(),
        lambda: bpy.ops.qd.belt_trick(),
        lambda: bpy.ops.qd.run_program(program="i"),
        lambda: bpy.ops.qd.interactive("INVOKE_DEFAULT"),
    ],
)
def test_operators_without_a_demonstrator_report_and_change_nothing(call):
    bpy.ops.mesh.primitive_cube_add()
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match="Select a quaternion demonstrator|3D Viewport"):
        call()
    assert snapshot(bpy.context.scene) == before


@pytest.mark.parametrize("program, message", [("i x j", "'x'"), ("", "empty"), ("k 2 reset -q", "'2'.*'-q'")])
def test_bad_programs_report_by_name_and_key_nothing(belt, program, message):
    belt.qd.program = ""
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.qd.run_program(program=program)
    assert snapshot(bpy.context.scene) == before


def test_a_caption_too_long_for_the_render_size_is_reported_and_keys_nothing(belt):
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    long = "a caption far too long " * 6
    before = snapshot(scene)
    with pytest.raises(
        RuntimeError, match=r"\(137 characters\) does not fit in 2 lines at 640x360: about \d+ characters"
    ):
        bpy.ops.qd.run_program(program=f'i ="{long}"')
    assert snapshot(scene) == before
    assert bpy.ops.qd.run_program(program=f'i ="{long[:60]}"') == {"FINISHED"}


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
    assert lookup.find_belt(tag) == belt and lookup.find_belt(root) == belt


def test_duplicated_demonstrators_are_independent(belt):
    root = belt.parent
    bpy.ops.object.select_all(action="DESELECT")
    for obj in (root, *root.children_recursive):
        obj.select_set(True)
    bpy.context.view_layer.objects.active = root
    bpy.ops.object.duplicate()
    copy = next(o for o in bpy.context.selected_objects if o.qd.role == "BELT")
    assert copy != belt and lookup.find_belt(copy.parent) == copy
    bpy.context.view_layer.objects.active = copy
    bpy.ops.qd.multiply(axis="j")
    np.testing.assert_allclose(evaluated_vertices(copy), ribbon(copy.qd, [0, math.pi / 2, 0]), atol=2e-6)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [0, 0, 0]), atol=2e-6)


def test_undo_and_redo_restore_the_state_and_keys(empty_scene):
    """Blender's own undo. The bpy module starts with no undo stack: ed.undo_push makes one,
    and operators called with undo=True push their steps as the interface does."""
    bpy.ops.ed.undo_push(message="start")
    bpy.ops.qd.add_demonstrator("EXEC_DEFAULT", True)
    bpy.ops.qd.multiply("EXEC_DEFAULT", True, axis="i")
    before = snapshot(bpy.context.scene)
    bpy.ops.qd.multiply("EXEC_DEFAULT", True, axis="j")
    after = snapshot(bpy.context.scene)
    assert after != before
    bpy.ops.ed.undo()
    assert snapshot(bpy.context.scene) == before
    belt = next(o for o in bpy.context.scene.objects if o.qd.role == "BELT")  # undo replaced the Python objects
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [math.pi / 2, 0, 0]), atol=2e-6)
    bpy.ops.ed.redo()
    assert snapshot(bpy.context.scene) == after
    belt = next(o for o in bpy.context.scene.objects if o.qd.role == "BELT")
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [0, 0, math.pi / 2]), atol=2e-6)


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


@pytest.mark.parametrize(
    "shape, faces", [("TETRAHEDRON", 4), ("CUBE", 6), ("OCTAHEDRON", 8), ("DODECAHEDRON", 12), ("ICOSAHEDRON", 20)]
)
def test_a_solid_tag_with_numbered_faces(belt, shape, faces):
    belt.qd.tag_shape = shape
    tag = next(child for child in belt.children if child.qd.role == "TAG")
    solid_slots = {n for n, m in enumerate(tag.data.materials) if m.name.startswith("QD Solid")}
    assert sum(p.material_index in solid_slots for p in tag.data.polygons) == faces
    assert sorted(int(group.name) for group in tag.vertex_groups) == list(range(1, faces + 1))
    belt.qd.tag_shape = "TAG"
    assert sorted(group.name for group in tag.vertex_groups) == ["1", "i", "j", "k"]
    assert not any(m.name.startswith("QD Solid") for m in tag.data.materials)
    assert not [mesh for mesh in bpy.data.meshes if mesh.users == 0]  # the solid's mesh is gone


def test_generators_land_on_group_elements_and_the_belt_needs_twice_the_turns(belt):
    """The cube's 4-fold turn: the cube is back after 4 (q = -1, a full twist), the belt after 8."""
    from qd_addon.core.binary_groups import binary_group

    belt.qd.tag_shape = "CUBE"
    group = binary_group("cube")
    for turn in range(1, 9):
        assert bpy.ops.qd.multiply_generator(generator="face4") == {"FINISHED"}
        index, word, q = timeline.group_element(belt)
        np.testing.assert_allclose(Demonstrator.from_geodesic(belt.qd.w).q, group[index], atol=1e-6)
        if turn == 4:
            assert Demonstrator.from_geodesic(belt.qd.w).at_minus_one  # exactly -1: the solid is back
            assert np.linalg.norm(belt.qd.w) == pytest.approx(math.pi, abs=1e-6)  # the belt is not
    assert timeline.group_element(belt)[0] == 0 and np.allclose(belt.qd.w, 0, atol=1e-6)


def test_group_element_names_the_word(belt):
    bpy.ops.qd.run_program(program="i j")
    index, word, q = timeline.group_element(belt)
    np.testing.assert_allclose(q, [0, 0, 0, 1], atol=1e-12)  # ij = k, in the tag's group (eq. 20)
    assert word == ["i", "j"]
    belt.qd.w = (0.1, 0, 0)
    assert timeline.group_element(belt) is None


def test_an_unknown_generator_reports_and_changes_nothing(belt):
    belt.qd.tag_shape = "TETRAHEDRON"
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError, match="'face5'.*vertex3, edge2"):
        bpy.ops.qd.multiply_generator(generator="face5")
    assert snapshot(bpy.context.scene) == before


def test_the_generator_operator_keys_states_that_land_on_the_element_to_1e_12(belt, monkeypatch):
    """Blender keeps keys in single precision; the states the operator computes and keys are
    exact: capture them on their way to the F-curves."""
    from qd_addon.core import quat
    from qd_addon.core.binary_groups import binary_group, element_index, generators

    belt.qd.tag_shape = "ICOSAHEDRON"
    keyed_states = []
    original = animation.keyframe_states
    monkeypatch.setattr(
        animation, "keyframe_states", lambda obj, frames, w, q: (keyed_states.append(q), original(obj, frames, w, q))[1]
    )
    group, gens = binary_group("icosahedron"), generators("icosahedron")
    expected = np.array([1.0, 0, 0, 0])
    for generator in ("vertex5", "face3", "vertex5"):
        bpy.ops.qd.multiply_generator(generator=generator)
        expected = quat.mul(expected, gens[generator])
        final = keyed_states[-1][-1]
        np.testing.assert_allclose(final, expected, atol=1e-12)
        assert np.abs(group[element_index(group, final)] - final).max() < 1e-12


@pytest.mark.parametrize(
    "call",
    [
        lambda: bpy.ops.qd.run_program(program='"' + "c" * 10_000 + '" i'),  # a caption past 200 characters
        lambda: bpy.ops.qd.run_program(program="pause:" + "1" * 10_000),
        lambda: bpy.ops.qd.run_program(program="x" * 19_000),
        lambda: bpy.ops.qd.run_program(program='i "' + "c" * 10_000),  # no closing quote
        lambda: bpy.ops.qd.run_program(program='i +"' + "c" * 190 + '"'),  # a caption with no move after it
        lambda: bpy.ops.qd.multiply_generator(generator="g" * 10_000),
    ],
    ids=["caption", "pause", "token", "unclosed", "trailing caption", "generator"],
)
def test_a_report_quotes_a_long_text_in_part(belt, call):
    before = snapshot(bpy.context.scene)
    with pytest.raises(RuntimeError) as error:
        call()
    assert len(str(error.value)) < 400, len(str(error.value))
    assert snapshot(bpy.context.scene) == before


@pytest.mark.parametrize("text", ["i\x00j", "\x00", "i j\x00"])
def test_a_program_with_a_nul_is_refused_where_qd_reads_it_whole(belt, text):
    """Blender's string properties end at a NUL before an operator runs (bpy.ops.qd.run_program
    receives "i" for "i\\x00j"); the Python API reads the whole text and refuses it."""
    before = snapshot(bpy.context.scene)
    with pytest.raises(ValueError, match="unknown token"):
        timeline.run_program(belt, bpy.context.scene, parse(text))
    assert snapshot(bpy.context.scene) == before
