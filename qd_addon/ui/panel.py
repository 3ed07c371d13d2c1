"""The N-panel: a "Quaternion" tab in the 3D Viewport's sidebar."""

import functools
import math

import bpy
import numpy as np

from .. import timeline
from ..blender import lookup
from ..core import belt as core_belt
from ..core import binary_groups, quat
from ..kinds import ball_display
from ..presentation import typeset
from . import labels

#: States whose readouts are the shortest and the longest it has ("any axis" at +-1, an axis
#: with every sign): the readout box is as high as the highest of them, in every state.
READOUT_STATES = ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi), (-1.2, -0.8, -2.1), (0.0, 0.0, math.pi / 2))
AT_MINUS_ONE = ("At \u22121: a belt trick is possible", "A belt trick needs \u22121")


def label_lines(layout, context, text):
    """``text`` as labels wrapped at spaces to the sidebar's width, so that no line is cut."""
    labels.draw_lines(layout.column(align=True), context, [text])


@functools.lru_cache(maxsize=16)
def _readout_height(room, scale, points, angles):
    texts = [typeset.text_of(typeset.readout(w, angles=angles)).split("\n") for w in READOUT_STATES]
    return max(sum(len(labels.wrap(line, room, scale, points)) for line in lines) for lines in texts)


def _status_height(room, scale, points):
    return max(len(labels.wrap(text, room, scale, points)) for text in AT_MINUS_ONE)


def draw_readout(layout, context, w, angles="radians"):
    """The state as the movies print it, the twist and whether a belt trick is possible, in a box
    of one height whatever the state (the buttons below it hold still)."""
    room, scale, points = labels.room(context), labels.ui_scale(context), labels.points_of(context)
    state = layout.box().column(align=True)
    readout = typeset.text_of(typeset.readout(w, angles=angles)).split("\n")
    labels.draw_lines(state, context, readout, _readout_height(room, scale, points, angles), room)
    state.label(text=f"Twist {math.degrees(2 * float(np.linalg.norm(w))):.1f}\u00b0")
    at_minus_one = bool(np.allclose(quat.exp(w), quat.MINUS_ONE, atol=1e-6))
    status = state.column(align=True)
    status.active = at_minus_one
    labels.draw_lines(
        status, context, [AT_MINUS_ONE[0 if at_minus_one else 1]], _status_height(room, scale, points), room
    )


class _QuaternionTab:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Quaternion"


class QD_PT_demonstrator(_QuaternionTab, bpy.types.Panel):
    bl_label = "Quaternion Demonstrator"

    def draw(self, context):
        layout = self.layout
        belt = lookup.find_belt(context.active_object)
        if belt is None:
            layout.label(text="No demonstrator selected", icon="INFO")
            layout.operator("qd.add_demonstrator", icon="ADD")
            return
        draw_readout(layout, context, core_belt.as_belt_state(belt.qd.w), belt.qd.readout_angles)

        layout.label(text="Multiply")
        for row_axes in (("i", "j", "k"), ("-i", "-j", "-k")):
            row = layout.row(align=True)
            row.scale_y = 1.3
            for axis in row_axes:
                row.operator("qd.multiply", text=axis).axis = axis
        row = layout.row(align=True)
        row.operator("qd.reset", icon="LOOP_BACK")
        row.operator("qd.belt_trick", icon="FORCE_VORTEX")

        column = layout.column(align=True)
        column.prop(belt.qd, "program", text="")
        column.operator("qd.run_program", icon="PLAY").program = ""
        row = layout.row(align=True)
        row.operator("qd.interactive", icon="HAND")
        row.prop(belt.qd, "record", toggle=True, icon="REC")
        row = layout.row(align=True)
        row.operator("qd.add_quaternion_paths", icon="CURVE_BEZCIRCLE")
        shown = ball_display.find(context.scene, belt) is not None
        row.operator("qd.rotation_ball", icon="SPHERE", depress=shown)
        layout.operator("qd.view_demonstrator", text="Paper's View", icon="HIDE_OFF")


class _BeltSubpanel(_QuaternionTab):
    """A closed-by-default subpanel of the demonstrator's, shown when one is selected."""

    bl_parent_id = "QD_PT_demonstrator"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return lookup.find_belt(context.active_object) is not None


class QD_PT_symmetry(_BeltSubpanel, bpy.types.Panel):
    bl_label = "Symmetry Group"

    def draw(self, context):
        belt = lookup.find_belt(context.active_object)
        layout = self.layout
        layout.prop(belt.qd, "tag_shape")
        name = timeline.group_name(belt)
        group = binary_groups.binary_group(name)
        row = layout.row(align=True)
        for generator in binary_groups.generators(name):
            row.operator("qd.multiply_generator", text=generator).generator = generator
        element = timeline.group_element(belt)
        box = layout.box().column(align=True)
        if element is None:
            label_lines(box, context, f"Between elements of the {len(group)}-element group")
            return
        index, word, q = element
        box.label(text=f"Element {index} of {len(group)}")
        label_lines(box, context, "Word: " + (" ".join(word) if word else "1 (the empty word)"))
        label_lines(box, context, "q = " + quat.format_quaternion(q))


#: The Belt Settings subpanel's fields of ``obj.qd``, in groups: the belt's shape; its regulation,
#: pace and display.
SETTINGS = (
    ("samples", "half_width", "length", "thickness", "spine_method"),
    (
        "epsilon",
        "s_max",
        "belt_trick",
        "multiply_seconds",
        "hold_seconds",
        "trick_seconds",
        "reset_seconds",
        "show_readout",
        "readout_angles",
        "show_axes",
        "show_frame",
    ),
)


class QD_PT_settings(_BeltSubpanel, bpy.types.Panel):
    bl_label = "Belt Settings"

    def draw(self, context):
        settings = lookup.find_belt(context.active_object).qd
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        for number, group in enumerate(SETTINGS):
            if number:
                layout.separator()
            for name in group:
                layout.prop(settings, name)


class QD_PT_state(_BeltSubpanel, bpy.types.Panel):
    bl_label = "State"

    def draw(self, context):
        settings = lookup.find_belt(context.active_object).qd
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        column = layout.column(align=True)  # a component a row: the value's field as wide as the label's
        for index, name in enumerate(("q  1", "i", "j", "k")):
            column.prop(settings, "q", index=index, text=name)
        column = layout.column(align=True)
        for index, name in enumerate(("w  i", "j", "k")):
            column.prop(settings, "w", index=index, text=name)


class QD_PT_dirac(_QuaternionTab, bpy.types.Panel):
    bl_label = "Dirac Belts"

    @classmethod
    def poll(cls, context):
        return lookup.find_rig(context.active_object) is not None

    def draw(self, context):
        settings = lookup.find_rig(context.active_object).qd_dirac
        layout = self.layout
        row = layout.row(align=True)
        row.operator("qd.dirac_belt_trick", icon="FORCE_VORTEX")
        row.operator("qd.dirac_unfurl", icon="MOD_SCREW")
        row.operator("qd.dirac_spin", icon="FILE_REFRESH")
        layout.operator("qd.add_quaternion_paths", icon="CURVE_BEZCIRCLE")
        layout.use_property_split = True
        for name in ("mode", "s", "t", "count", "r0", "half_width", "radial", "across"):
            layout.prop(settings, name)


CLASSES = (QD_PT_demonstrator, QD_PT_symmetry, QD_PT_settings, QD_PT_state, QD_PT_dirac)
