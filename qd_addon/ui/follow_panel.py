"""A belt on any object, and quaternion flips found and fixed: operators, the flip list, the
"Follow" panel in the Quaternion tab and entries in the Graph Editor's Channel menu."""

import math

import bpy
from bpy.props import CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from .. import follow_updates
from ..blender import objects, quaternion_curves, roles, rotation_path
from ..kinds import follower
from . import labels

PLACEMENT_ITEMS = (
    ("BESIDE", "Beside", "The belt's fixed end beside the object"),
    ("ORIGIN", "At Origin", "The belt's fixed end at the object's origin"),
)
LISTED = 40  # flips listed in the panel; the report counts them all
FRAME_LIMIT = 1_048_574  # Blender's MAXFRAME: a flip's frames beyond it are no frames of a scene


def follower_of(obj):
    """The follower belt that ``obj`` is part of (the belt, its stand or its tag), or None."""
    for candidate in (obj, *(obj.children if obj else ()), obj.parent if obj else None):
        if candidate is not None and candidate.qd.role == follower.ROLE:
            return candidate
    return None


def selected_curves(context):
    """The QuaternionCurves of the selection: in Pose Mode the selected bones' (and the armature's
    own), else each selected object's own and all its bones'."""
    if context.mode == "POSE":
        owners = []
        bones = {}
        for bone in context.selected_pose_bones or ():
            bones.setdefault(bone.id_data, set()).add(bone.name)
        for obj, names in bones.items():
            owners += quaternion_curves.quaternion_curves(obj, bones=names)
        return owners
    return [owner for obj in context.selected_objects for owner in quaternion_curves.quaternion_curves(obj)]


class QD_Flip(bpy.types.PropertyGroup):
    """One flip found: keys ``before`` and ``frame`` of an object or bone."""

    owner: PointerProperty(type=bpy.types.Object)
    bone: StringProperty()
    before: FloatProperty()
    frame: FloatProperty()
    far_side: bpy.props.BoolProperty()
    turn: FloatProperty(subtype="ANGLE")


def _record(scene, flips):
    scene.qd_flips.clear()
    for flip in flips:
        item = scene.qd_flips.add()
        item.owner, item.bone = flip.owner.obj, flip.owner.bone
        item.before, item.frame, item.far_side, item.turn = flip.before, flip.frame, flip.far_side, flip.turn


def _find(scene, owners):
    flips = [flip for owner in owners for flip in quaternion_curves.find_flips(owner)]
    _record(scene, flips)
    return flips


class _CurvesOperator:
    """Operators on the quaternion curves of the selection: ``act(context, owners)`` returns the
    report or raises ValueError, reported, with nothing changed."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if context.scene is None or not (context.selected_objects or context.selected_pose_bones):
            cls.poll_message_set("Select objects or pose bones with quaternion rotation keys")
            return False
        return True

    def execute(self, context):
        owners = selected_curves(context)
        if not owners:
            self.report({"WARNING"}, "The selection has no quaternion rotation keys")
            return {"CANCELLED"}
        try:
            self.report({"INFO"}, self.act(context, owners))
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}


class QD_OT_find_quaternion_flips(_CurvesOperator, bpy.types.Operator):
    """Find the quaternion keys of the selection on the far side of the key before them, and the
    keys between which the rotation turns by more than 180 degrees"""

    bl_idname = "qd.find_quaternion_flips"
    bl_label = "Find Quaternion Flips"

    def act(self, context, owners):
        flips = _find(context.scene, owners)
        far = sum(flip.far_side for flip in flips)
        return (
            f"{len(flips)} flip(s) in {len(owners)} quaternion rotation(s): {far} key(s) on the far side of the "
            f"one before, {sum(flip.turn > math.pi for flip in flips)} turn(s) of more than 180\u00b0"
        )


class QD_OT_make_quaternion_continuous(_CurvesOperator, bpy.types.Operator):
    """Negate quaternion keys (values and handles) so that each lies on the side of the key before:
    every key's rotation stays, the interpolation turns the short way"""

    bl_idname = "qd.make_quaternion_continuous"
    bl_label = "Make Quaternions Continuous"

    def act(self, context, owners):
        negations = [quaternion_curves.negations(owner) for owner in owners]  # all checked before any change
        changed = sum(quaternion_curves.negate(owner, points) for owner, points in zip(owners, negations))
        try:
            left = _find(context.scene, owners)
        except ValueError:  # the keys as they were: a cancelled operator leaves no undo step
            for owner, points in zip(owners, negations):
                quaternion_curves.negate(owner, points)
            raise
        return f"Negated {changed} key(s) in {len(owners)} quaternion rotation(s); {len(left)} flip(s) left"


class QD_OT_jump_to_flip(bpy.types.Operator):
    """Go to the frame of a flip found, between the two keys"""

    bl_idname = "qd.jump_to_flip"
    bl_label = "Jump to Flip"
    bl_options = {"REGISTER"}

    index: IntProperty(name="Flip", min=0)

    def execute(self, context):
        flips = context.scene.qd_flips
        if self.index >= len(flips):
            self.report({"ERROR"}, f"No flip {self.index}: {len(flips)} found; find them again")
            return {"CANCELLED"}
        flip = flips[self.index]
        middle = 0.5 * (flip.before + flip.frame)
        if not (math.isfinite(middle) and -FRAME_LIMIT <= middle <= FRAME_LIMIT):
            self.report(
                {"ERROR"},
                f"Flip {self.index} lies between frames {flip.before:g} and {flip.frame:g}: find the flips again",
            )
            return {"CANCELLED"}
        context.scene.frame_set(math.floor(middle))
        return {"FINISHED"}


class QD_OT_attach_belt(bpy.types.Operator):
    """Add a demonstrator whose tag turns as the active object (or pose bone) turns, and whose
    belt is the double cover of its rotation path"""

    bl_idname = "qd.attach_belt"
    bl_label = "Attach Belt"
    bl_options = {"REGISTER", "UNDO"}

    space: EnumProperty(name="Rotation", items=rotation_path.SPACE_ITEMS, default="WORLD")
    placement: EnumProperty(name="Place", items=PLACEMENT_ITEMS, default="BESIDE")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if context.scene is None or context.collection is None or obj is None:
            cls.poll_message_set("Select the object whose rotation the belt should follow")
            return False
        if obj.qd.role != roles.NONE:
            cls.poll_message_set("Select an object of your own, not a part of qd's demonstrators")
            return False
        return True

    def execute(self, context):
        source = context.active_object
        bone = context.active_pose_bone.name if context.mode == "POSE" and context.active_pose_bone else ""
        try:
            belt = follower.attach(context, source, bone, self.space, self.placement)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if context.mode != "OBJECT":  # Pose Mode: the belt is an object of its own
            bpy.ops.object.mode_set(mode="OBJECT")
        objects.select_only(context, belt)  # the panel shows the new belt, not Attach Belt again
        objects.require_interface_lock(context.scene)
        self.report({"INFO"}, f"A belt follows {source.name}" + (f": {bone}" if bone else ""))
        return {"FINISHED"}


class QD_OT_update_follow_path(bpy.types.Operator):
    """Sample the followed object's rotation again over the scene's frame range (after changing
    its animation)"""

    bl_idname = "qd.update_follow_path"
    bl_label = "Update Belt Path"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if follower_of(context.active_object) is None:
            cls.poll_message_set("Select a belt made by Attach Belt")
            return False
        return True

    def execute(self, context):
        belt = follower_of(context.active_object)
        try:
            frames = follower.sample_path(belt, context.scene)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        follower.refresh(belt, context.scene.frame_current)
        self.report({"INFO"}, f"Sampled {frames} frames of {belt.qd.follow_source.name}")
        return {"FINISHED"}


class QD_PT_follow(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Quaternion"
    bl_label = "Follow and Flips"

    def draw(self, context):
        layout = self.layout
        belt = follower_of(context.active_object)
        if belt is None:
            layout.operator(QD_OT_attach_belt.bl_idname, icon="CON_FOLLOWPATH")
        else:
            column = layout.column(align=True)
            column.prop(belt.qd, "follow_source")
            column.prop(belt.qd, "follow_space")
            column.operator(QD_OT_update_follow_path.bl_idname, icon="FILE_REFRESH")
            if follow_updates.is_stale(context.scene, belt):
                labels.draw_lines(column, context, ["The animation changed: the belt follows when playback stops"])
        row = layout.row(align=True)
        row.operator(QD_OT_find_quaternion_flips.bl_idname, text="Find Flips", icon="VIEWZOOM")
        row.operator(QD_OT_make_quaternion_continuous.bl_idname, text="Fix", icon="CHECKMARK")
        draw_flips(layout, context.scene.qd_flips)


def draw_flips(layout, flips):
    """The flips found, one row each with a jump to it (the first LISTED)."""
    if not flips:
        return
    column = layout.column(align=True)
    for index, flip in enumerate(flips[:LISTED]):
        owner = flip.owner.name if flip.owner else "?"
        what = "far side" if flip.far_side else "long turn"
        text = f"{owner}{': ' + flip.bone if flip.bone else ''}  {flip.before:g}-{flip.frame:g}  {what} {math.degrees(flip.turn):.0f}\u00b0"
        column.operator(QD_OT_jump_to_flip.bl_idname, text=text, icon="ERROR").index = index
    if len(flips) > LISTED:
        column.label(text=f"... and {len(flips) - LISTED} more")


def menu_channel(self, context):
    self.layout.operator(QD_OT_make_quaternion_continuous.bl_idname, icon="CHECKMARK")
    self.layout.operator(QD_OT_find_quaternion_flips.bl_idname)


CLASSES = (
    QD_Flip,
    QD_OT_find_quaternion_flips,
    QD_OT_make_quaternion_continuous,
    QD_OT_jump_to_flip,
    QD_OT_attach_belt,
    QD_OT_update_follow_path,
    QD_PT_follow,
)


def register():
    bpy.types.Scene.qd_flips = CollectionProperty(type=QD_Flip)


def unregister():
    follow_updates.stop()
    del bpy.types.Scene.qd_flips
