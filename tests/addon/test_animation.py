"""Keys of the demonstrator's state, through whichever action API the running Blender has."""

import bpy
from mathutils import Matrix, Quaternion, Vector

from qd_addon.blender import animation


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
