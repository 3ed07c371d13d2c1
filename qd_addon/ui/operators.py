"""Operators: thin wrappers that check the context in ``poll`` and call tested functions
(``timeline`` for the demonstrator's keys, the kind modules for building and the Dirac keys)."""

import bpy
import numpy as np
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty
from mathutils import Vector

from .. import timeline
from ..blender import lookup, objects, placement, roles, stamp
from ..kinds import ball_display, demonstrator_rig, dirac_rig, paths_display
from ..presentation.program import parse
from . import overlay

AXIS_ITEMS = tuple((axis, axis, f"Multiply by {axis}") for axis in ("i", "j", "k", "-i", "-j", "-k"))
NO_DEMONSTRATOR = "Select a quaternion demonstrator (Add > Quaternion Demonstrator)"
NO_RIG = "Select a Dirac belts rig (Add > Dirac Belts)"


class _KeyingOperator:
    """Operators that key motion on what the active object belongs to, undoably.

    ``find`` looks the target up from the active object (None: the poll fails with ``missing``);
    ``key(target, scene)`` keys the motion and returns the last frame keyed, or raises
    ValueError, reported, with nothing keyed.
    """

    bl_options = {"REGISTER", "UNDO"}
    find = staticmethod(lookup.find_belt)
    missing = NO_DEMONSTRATOR

    @classmethod
    def poll(cls, context):
        if context.scene is None or cls.find(context.active_object) is None:
            cls.poll_message_set(cls.missing)
            return False
        return True

    def execute(self, context):
        try:
            end = self.key(self.find(context.active_object), context.scene)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Keyed up to frame {end}")
        return {"FINISHED"}


class _AddOperator:
    """Operators that add something at the 3D cursor, in Object Mode, and select it."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if context.scene is None or context.collection is None:
            cls.poll_message_set("Needs a scene with an active collection")
            return False
        if context.view_layer.objects.active is not None and context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode to add it")
            return False
        return True


class QD_OT_add_demonstrator(_AddOperator, bpy.types.Operator):
    """Add a quaternion demonstrator: a belt fixed at one end, with a labelled tag"""

    bl_idname = "qd.add_demonstrator"
    bl_label = "Quaternion Demonstrator"

    def execute(self, context):
        belt = demonstrator_rig.add_demonstrator(context, location=context.scene.cursor.location.copy())
        placement.move_clear_of_others(belt.parent, context.scene)
        if not context.scene.render.use_stamp:
            stamp.enable(context.scene)
        objects.select_only(context, belt)
        _view_from_eyepoint(context, belt.parent)  # added in a viewport: the paper's view, framed
        return {"FINISHED"}


def _view_from_eyepoint(context, root, others=()):
    """The viewport of ``context`` looks at ``root`` from the paper's eyepoint, every place it and
    the rigs ``others`` can occupy (``placement.extent_points``) framed in the part of the view
    that the sidebar, the header and the toolbar leave clear (whether they overlap the view or
    not), below a band at the top for a demonstrator's readout and the view's text info
    (``overlay.readout_of`` hangs the readout above the rig, ``overlay.top_band``)."""
    if getattr(context.space_data, "region_3d", None) is None:  # not in a viewport: the view is the user's
        return
    context.view_layer.update()  # the world matrices of a rig just moved clear of the others
    region = next((r for r in context.area.regions if r.type == "WINDOW"), context.region)
    ui_scale = context.preferences.system.ui_scale or 1.0
    x0, y0, x1, y1 = overlay.clear_rectangle(
        (region.x, region.y, region.width, region.height), overlay._covering(context.area, region, ui_scale)
    )
    if lookup.find_belt(root) is not None:
        y1 -= overlay.top_band(context.area, region, ui_scale)
    placement.view_from_eyepoint(
        context.space_data.region_3d,
        root,
        context.space_data.lens,
        (region.width, region.height),
        (x0, y0, x1, y1),
        points=np.concatenate([placement.extent_points(rig) for rig in (root, *others)]),
    )


class QD_OT_view_demonstrator(bpy.types.Operator):
    """Look at the selected demonstrator from the paper's eyepoint, in the positive j-k quadrant"""

    bl_idname = "qd.view_demonstrator"
    bl_label = "View from the Paper's Eyepoint"

    @classmethod
    def poll(cls, context):
        if getattr(context.space_data, "region_3d", None) is None:
            cls.poll_message_set("Needs a 3D viewport")
            return False
        if lookup.find_belt(context.active_object) is None:
            cls.poll_message_set(NO_DEMONSTRATOR)
            return False
        return True

    def execute(self, context):
        belt = lookup.find_belt(context.active_object)
        _view_from_eyepoint(context, belt.parent or belt)
        return {"FINISHED"}


class QD_OT_multiply(_KeyingOperator, bpy.types.Operator):
    """Multiply the tag's quaternion by an imaginary, animated from the current frame"""

    bl_idname = "qd.multiply"
    bl_label = "Multiply"
    axis: EnumProperty(name="Axis", items=AXIS_ITEMS, default="i")

    @classmethod
    def description(cls, context, properties):
        return f"Multiply q by {properties.axis}: the tag turns 180 degrees, animated and keyed from the current frame"

    def key(self, belt, scene):
        return timeline.multiply(belt, scene, self.axis)


class QD_OT_reset(_KeyingOperator, bpy.types.Operator):
    """Back to the 1 state with an untwisted belt: the twist unwinds, animated and keyed from the current frame"""

    bl_idname = "qd.reset"
    bl_label = "Reset"

    def key(self, belt, scene):
        return timeline.reset(belt, scene)


class QD_OT_run_program(_KeyingOperator, bpy.types.Operator):
    """Key a whole program, such as "i j -k hold:k:720" (tokens: i, j, k, -i, -j, -k, reset, trick, pause or pause:SECONDS, hold:AXIS:DEGREES; captions in quotes)"""

    bl_idname = "qd.run_program"
    bl_label = "Run Program"
    program: StringProperty(name="Program", description="Leave empty for the demonstrator's own program")

    def key(self, belt, scene):
        return timeline.run_program(belt, scene, parse(self.program or belt.qd.program))


class QD_OT_belt_trick(_KeyingOperator, bpy.types.Operator):
    """Key an explicit belt trick at -1: the twist reverses while the tag stays (figure 3, k^2 = (-k)^2)"""

    bl_idname = "qd.belt_trick"
    bl_label = "Belt Trick"

    def key(self, belt, scene):
        return timeline.belt_trick(belt, scene)


class QD_OT_multiply_generator(_KeyingOperator, bpy.types.Operator):
    """Multiply by a generator of the binary group of what the belt carries (section 5.2)"""

    bl_idname = "qd.multiply_generator"
    bl_label = "Multiply by Generator"
    generator: StringProperty(name="Generator", description="A generator's name, such as face4 for the cube")

    def key(self, belt, scene):
        return timeline.multiply_generator(belt, scene, self.generator)


class QD_OT_add_dirac_belts(_AddOperator, bpy.types.Operator):
    """Add Dirac belts: belts from an inner object to an outer sphere, for the belt trick and the unfurling"""

    bl_idname = "qd.add_dirac_belts"
    bl_label = "Dirac Belts"

    count: IntProperty(name="Belts", default=8, min=1, max=64)
    r0: FloatProperty(name="Inner Radius", default=0.3, min=0.05, max=0.9)
    inner: EnumProperty(
        name="Inner Object",
        default="SPHERE",
        items=(
            ("SPHERE", "Sphere", "A sphere inside the inner sphere"),
            ("CUBE", "Cube", "A cube, the classic picture of orientation entanglement"),
            ("SELECTED", "Selected Mesh", "The selected mesh object, scaled to fit"),
        ),
    )

    def execute(self, context):
        chosen = None
        if self.inner == "SELECTED":
            chosen = context.active_object
            if chosen is None or chosen.type != "MESH" or chosen.qd.role != roles.NONE:
                self.report({"ERROR"}, "Select a mesh object (not part of a demonstrator) for the inner object")
                return {"CANCELLED"}
            size = max(chosen.dimensions) or 1.0
            chosen.scale = chosen.scale * (1.6 * self.r0 / size)
        rig = dirac_rig.add_rig(
            context,
            location=context.scene.cursor.location.copy(),
            count=self.count,
            r0=self.r0,
            inner_shape=self.inner,
            inner_object=chosen,
        )
        placement.move_clear_of_others(rig, context.scene)
        objects.select_only(context, rig)
        _view_from_eyepoint(context, rig)
        return {"FINISHED"}


class _RigOperator(_KeyingOperator):
    find = staticmethod(lookup.find_rig)
    missing = NO_RIG
    frames: IntProperty(name="Frames", default=96, min=2, max=10000, description="Frames for each phase")


class QD_OT_dirac_belt_trick(_RigOperator, bpy.types.Operator):
    """Key the belt trick B_t, t from 0 to 1: the belts' 360-degree twist becomes the opposite one (eq. 10)"""

    bl_idname = "qd.dirac_belt_trick"
    bl_label = "Belt Trick"

    def key(self, rig, scene):
        return dirac_rig.belt_trick(rig, scene, self.frames)


class QD_OT_dirac_unfurl(_RigOperator, bpy.types.Operator):
    """Key the unfurling: s from -1 to 1 twists the belts 720 degrees, then t from 0 to 1 unfurls them (figure 5)"""

    bl_idname = "qd.dirac_unfurl"
    bl_label = "Unfurl"

    def key(self, rig, scene):
        return dirac_rig.unfurl(rig, scene, self.frames)


class QD_OT_dirac_spin(_RigOperator, bpy.types.Operator):
    """Key a continuous spin of the inner object through 720 degrees; the belts never tangle"""

    bl_idname = "qd.dirac_spin"
    bl_label = "Spin 720\u00b0"

    def key(self, rig, scene):
        return dirac_rig.spin(rig, scene, self.frames)


class QD_OT_add_quaternion_paths(bpy.types.Operator):
    """Show the selected belt's geodesic, or the Dirac rig's deformation, as a path on the S^2 slice of S^3"""

    bl_idname = "qd.add_quaternion_paths"
    bl_label = "Quaternion Paths"
    bl_options = {"REGISTER", "UNDO"}

    @staticmethod
    def source(obj):
        return lookup.find_rig(obj) or lookup.find_belt(obj)

    @classmethod
    def poll(cls, context):
        if cls.source(context.active_object) is None:
            cls.poll_message_set("Select a quaternion demonstrator or a Dirac belts rig")
            return False
        return True

    def execute(self, context):
        source = self.source(context.active_object)
        anchor = (source.parent or source).matrix_world.translation
        display = paths_display.add_display(context, source, anchor + Vector((1.8, 0.0, 0.3)))
        placement.move_clear_of_others(display, context.scene)
        root = source.parent or source
        # the paths beside what they show: both in view, neither behind the sidebar
        _view_from_eyepoint(context, root, others=[display])
        return {"FINISHED"}


class QD_OT_rotation_ball(bpy.types.Operator):
    """Show the selected demonstrator's rotation ball beside it, or hide it: the tag's rotations in
    the ball of radius pi, whose path jumps to the antipode at the surface (an odd number of jumps:
    a loop that cannot shrink)"""

    bl_idname = "qd.rotation_ball"
    bl_label = "Rotation Ball"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if context.scene is None or context.collection is None or lookup.find_belt(context.active_object) is None:
            cls.poll_message_set(NO_DEMONSTRATOR)
            return False
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode to show or hide the rotation ball")
            return False
        return True

    def execute(self, context):
        belt = lookup.find_belt(context.active_object)
        shown = ball_display.find(context.scene, belt)
        if shown is not None:
            ball_display.remove(shown)
            self.report({"INFO"}, f"Removed the rotation ball of {belt.name}")
            return {"FINISHED"}
        anchor = (belt.parent or belt).matrix_world.translation
        ball = ball_display.add_ball(context, belt, anchor + Vector((1.8, 0.0, 0.3)))
        placement.move_clear_of_others(ball, context.scene)
        self.report({"INFO"}, f"Showing the rotations of {belt.name}'s tag in the rotation ball")
        return {"FINISHED"}


CLASSES = (
    QD_OT_add_demonstrator,
    QD_OT_multiply,
    QD_OT_reset,
    QD_OT_run_program,
    QD_OT_belt_trick,
    QD_OT_multiply_generator,
    QD_OT_add_dirac_belts,
    QD_OT_dirac_belt_trick,
    QD_OT_dirac_unfurl,
    QD_OT_dirac_spin,
    QD_OT_add_quaternion_paths,
    QD_OT_rotation_ball,
    QD_OT_view_demonstrator,
)


def menu_view(self, context):
    self.layout.operator(QD_OT_view_demonstrator.bl_idname, icon="HIDE_OFF")


def menu_add(self, context):
    self.layout.operator(QD_OT_add_demonstrator.bl_idname, icon="ORIENTATION_GIMBAL")
    self.layout.operator(QD_OT_add_dirac_belts.bl_idname, icon="SPHERE")
