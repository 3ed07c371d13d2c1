"""Keys of the demonstrator's state, through whichever action API the running Blender has."""

import bpy

from qd_addon.blender import animation


def blenders_fcurves(obj):
    """The F-curves of the object's action as Blender's own helper finds them (slotted actions)."""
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
