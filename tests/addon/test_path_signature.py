"""What a rotation path depends on, digested: the same at every frame, another after any edit of
the keys, drivers, NLA strips, constraints or parents that the path depends on."""

import math

import bpy
import pytest

from qd_addon.blender import animation
from qd_addon.blender.path_signature import signature


def keyed_turn(obj, path="rotation_euler", frames=(1, 25), angles=(0.0, math.pi)):
    for frame, angle in zip(frames, angles):
        value = getattr(obj, path)
        value[2] = angle
        obj.keyframe_insert(path, index=2, frame=frame)


@pytest.fixture
def rig(empty_scene):
    """A pose bone with a keyed turn, a constraint targeting a keyed empty, its armature parented
    to another keyed empty, and a driver: everything a WORLD path of the bone depends on."""
    scene = empty_scene
    bpy.ops.object.empty_add()
    parent = bpy.context.active_object
    keyed_turn(parent)
    bpy.ops.object.empty_add()
    target = bpy.context.active_object
    keyed_turn(target, angles=(0.0, 1.0))
    bpy.ops.object.armature_add()
    armature = bpy.context.active_object
    armature.parent = parent
    bone = armature.pose.bones[0]
    bone.rotation_mode = "XYZ"
    bone.keyframe_insert("rotation_euler", frame=1)
    bone.rotation_euler[0] = 1.0
    bone.keyframe_insert("rotation_euler", frame=25)
    constraint = bone.constraints.new("COPY_ROTATION")
    constraint.target, constraint.influence = target, 0.5
    driver = armature.driver_add("delta_rotation_euler", 1).driver
    driver.expression = "frame / 100"
    scene.frame_set(1)
    return armature, bone.name, parent, target


def changes(rig, edit, space="WORLD"):
    armature, bone, *_ = rig
    before = signature(armature, bone, space)
    edit(*rig)
    bpy.context.view_layer.update()
    return signature(armature, bone, space) != before


def test_the_same_at_every_frame(rig):
    armature, bone, *_ = rig
    first = signature(armature, bone, "WORLD")
    for frame in (7, 25, 13, 40, 1):
        bpy.context.scene.frame_set(frame)
        assert signature(armature, bone, "WORLD") == first, frame


def bone_key(armature, bone, parent, target):
    curve = next(c for c in animation.fcurve_collection(armature) if c.data_path.endswith("rotation_euler"))
    curve.keyframe_points[-1].interpolation = "CONSTANT"


def parent_key(armature, bone, parent, target):
    animation.fcurve_collection(parent)[0].keyframe_points[-1].co[1] = 2 * math.pi


def target_key(armature, bone, parent, target):
    animation.fcurve_collection(target)[0].keyframe_points[0].handle_right[1] += 0.5


def bone_constraint(armature, bone, parent, target):
    armature.pose.bones[bone].constraints[0].mix_mode = "AFTER"


def driver_expression(armature, bone, parent, target):
    armature.animation_data.drivers[0].driver.expression = "frame / 50"


def unparented(armature, bone, parent, target):
    armature.parent = None


def nla_strip(armature, bone, parent, target):
    track = parent.animation_data.nla_tracks.new()
    track.strips.new("turn", 30, parent.animation_data.action)


def rotation_mode(armature, bone, parent, target):
    parent.rotation_mode = "ZYX"


@pytest.mark.parametrize(
    "edit",
    [bone_key, parent_key, target_key, bone_constraint, driver_expression, unparented, nla_strip, rotation_mode],
)
def test_an_edit_of_what_the_path_depends_on_changes_it(rig, edit):
    assert changes(rig, edit)


def test_a_local_path_depends_on_the_owners_own_animation_only(rig):
    assert not changes(rig, parent_key, "LOCAL") and not changes(rig, bone_constraint, "LOCAL")
    assert changes(rig, bone_key, "LOCAL")


def test_selecting_or_renaming_a_constraint_changes_nothing(rig):
    def select_and_rename(armature, bone, parent, target):
        parent.select_set(not parent.select_get())
        armature.pose.bones[bone].constraints[0].name = "Another name"

    assert not changes(rig, select_and_rename)
