"""Keys of the demonstrator's state, through whichever action API the running Blender has."""

import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from qd_addon.blender import animation
from tests.addon.helpers import evaluated_vertices, ribbon


def blenders_fcurves(obj):
    """The F-curves of the data-block's action as Blender's own helper finds them (slotted actions)."""
    action = obj.animation_data.action
    try:
        from bpy_extras.anim_utils import action_get_channelbag_for_slot
    except ImportError:  # Blender 4.2, 4.3: one list of F-curves an action
        return list(action.fcurves)
    return list(action_get_channelbag_for_slot(action, obj.animation_data.action_slot).fcurves)


def test_the_state_is_keyed_in_one_group_and_read_back_from_the_same_curves(belt):
    assert bpy.ops.qd.multiply(axis="i") == {"FINISHED"}
    curves = blenders_fcurves(belt)
    assert sorted((curve.data_path, curve.array_index) for curve in curves) == sorted(animation.CHANNELS)
    assert [curve.group.name if curve.group else None for curve in curves] == ["qd State"] * len(curves)
    assert {(c.data_path, c.array_index) for c in animation.fcurve_collection(belt)} == set(animation.CHANNELS)


def evaluated(obj, frame, read):
    """``read(obj)`` of the object as Blender evaluates it at ``frame``."""
    bpy.context.scene.frame_set(frame)
    return read(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))


def test_constant_keys_hold_each_value_until_the_next(empty_scene):
    cube = bpy.data.objects.new("Cube", bpy.data.meshes.new("Cube"))
    empty_scene.collection.objects.link(cube)
    cube.shape_key_add(name="Basis")
    cube.shape_key_add(name="frame 4")
    keys = cube.data.shape_keys
    animation.key_constant(keys, 'key_blocks["frame 4"].value', [(1, 0.0), (4, 1.0), (9, 0.25)])
    animation.key_constant(cube, "location", [(2, 3.0), (6, -1.0)], index=2)
    values = {f: evaluated(cube, f, lambda o: o.data.shape_keys.key_blocks["frame 4"].value) for f in range(1, 12)}
    assert values == {1: 0.0, 2: 0.0, 3: 0.0, 4: 1.0, 5: 1.0, 6: 1.0, 7: 1.0, 8: 1.0, 9: 0.25, 10: 0.25, 11: 0.25}
    assert [evaluated(cube, f, lambda o: o.location.z) for f in (1, 5, 6, 30)] == [3.0, 3.0, -1.0, -1.0]
    curves = blenders_fcurves(cube) + blenders_fcurves(keys)
    assert {point.interpolation for curve in curves for point in curve.keyframe_points} == {"CONSTANT"}


def test_constant_transforms_and_visibility_are_what_blender_evaluates(empty_scene):
    cube = bpy.data.objects.new("Cube", None)
    empty_scene.collection.objects.link(cube)
    turned = Matrix.LocRotScale(Vector((1, 2, 3)), Quaternion((0, 0, 1), 1.0), Vector((2, 2, 2)))
    animation.key_transforms(cube, [1, 5], [Matrix.Identity(4), turned])
    for frame, matrix in ((1, Matrix.Identity(4)), (4, Matrix.Identity(4)), (5, turned), (20, turned)):
        basis = evaluated(cube, frame, lambda o: o.matrix_basis.copy())
        assert max(abs(a - b) for row, other in zip(basis, matrix) for a, b in zip(row, other)) < 1e-6, frame
    animation.key_shown(cube, {3, 4, 8}, list(range(1, 11)))
    shown = [f for f in range(1, 11) if not evaluated(cube, f, lambda o: o.hide_render)]
    in_viewport = [f for f in range(1, 11) if not evaluated(cube, f, lambda o: o.hide_viewport)]
    assert shown == in_viewport == [3, 4, 8]
    keyed = {c.data_path: [p.co[0] for p in c.keyframe_points] for c in blenders_fcurves(cube)}
    assert keyed["hide_render"] == keyed["hide_viewport"] == [1, 3, 5, 8, 9]  # a key only where it changes


# --- the state keyed twice: an edit of either w or q is honoured ----------------------------------


def edit_keys(obj, data_path, frame, values):
    """Set the keys of ``data_path`` at ``frame`` to ``values`` as a user would in the Graph
    Editor: the keyframe points' values changed, then ``fcurve.update()``."""
    for index, value in enumerate(values):
        curve = animation.fcurve_collection(obj).find(data_path, index=index)
        point = next(p for p in curve.keyframe_points if p.co[0] == frame)
        point.co[1] = value
        curve.update()


def shortest_geodesic(q):
    """log q with |log q| <= pi (eq. 13's geodesic from 1 to q), from mathutils' exponential map
    (axis times the full angle, in [0, 2 pi])."""
    return np.array(Quaternion(q).normalized().to_exponential_map()) / 2


def tag_rotation(belt):
    """The tag's rotation in its parent belt's frame, as Blender evaluates it."""
    evaluated = belt.qd.tag.evaluated_get(bpy.context.evaluated_depsgraph_get())
    return evaluated.matrix_parent_inverse.inverted() @ evaluated.matrix_local


def test_an_edit_of_the_q_keys_moves_the_tag_and_the_belt_follows(belt):
    scene = bpy.context.scene
    assert bpy.ops.qd.run_program(program="k") == {"FINISHED"}  # from frame 1 to q = k
    end = scene.frame_current
    edits = {end: (0.0, 0.0, 0.0, -1.0), end - 1: (0.0, 0.0, 1.0, 0.0)}  # the tag turned on to -k; j before it
    for frame, q in edits.items():
        edit_keys(belt, "qd.q", frame, q)
    np.testing.assert_allclose(shortest_geodesic(edits[end]), (0.0, 0.0, -np.pi / 2), atol=1e-6)  # not k's way
    for frame, q in edits.items():
        scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, shortest_geodesic(q)), atol=2e-6)
        assert abs(tag_rotation(belt).to_quaternion().dot(Quaternion(q))) > 1 - 1e-6
    scene.frame_set(end - 2)  # a frame whose keys are as qd keyed them: the belt follows w
    keyed_w = [animation.fcurve_collection(belt).find("qd.w", index=n).evaluate(end - 2) for n in range(3)]
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, keyed_w), atol=2e-6)
    for frame in (end - 2, end - 1):  # between an edited frame and another frame: the tag follows q
        scene.frame_set(frame, subframe=0.5)
        q = [animation.fcurve_collection(belt).find("qd.q", index=n).evaluate(frame + 0.5) for n in range(4)]
        np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, shortest_geodesic(q)), atol=2e-6)


def test_an_edit_of_the_w_keys_moves_the_belt(belt):
    scene = bpy.context.scene
    assert bpy.ops.qd.run_program(program="i") == {"FINISHED"}
    end = scene.frame_current
    edited = (0.3, -0.2, 0.5)
    edit_keys(belt, "qd.w", end, edited)
    scene.frame_set(end - 1)
    scene.frame_set(end)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, edited), atol=2e-6)
    rotation = tag_rotation(belt).to_quaternion()
    assert (
        abs(rotation.dot(Quaternion(np.array(edited) / np.linalg.norm(edited), 2 * np.linalg.norm(edited)))) > 1 - 1e-6
    )


def test_keys_keyed_again_are_not_taken_for_edits(belt):
    """A move keyed over an earlier one from a frame inside it replaces its keys and their record:
    the belt follows w at every frame, the q keys being e^w."""
    scene = bpy.context.scene
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    end = scene.frame_current
    scene.frame_set(end // 2)
    assert bpy.ops.qd.run_program(program="k") == {"FINISHED"}
    curves = animation.fcurve_collection(belt)
    for frame in range(1, scene.frame_current + 1):
        keyed_w = [curves.find("qd.w", index=n).evaluate(frame) for n in range(3)]
        assert animation.geodesic_at(belt, frame) == tuple(keyed_w)


def test_an_edit_of_the_q_keys_is_honoured_in_a_saved_file(belt, tmp_path):
    scene = bpy.context.scene
    assert bpy.ops.qd.run_program(program="j") == {"FINISHED"}
    end = scene.frame_current
    edit_keys(belt, "qd.q", end, (0.0, 0.0, -1.0, 0.0))  # -j
    path, name = tmp_path / "edited.blend", belt.name
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene, belt = bpy.context.scene, bpy.data.objects[name]
    scene.frame_set(end - 1)
    scene.frame_set(end)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, (0.0, -np.pi / 2, 0.0)), atol=2e-6)
