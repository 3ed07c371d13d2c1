"""Interactive mode: the tag turns while I, J or K is held, in real time.

A held key advances the demonstrator by the time it has been held, not by the timer events
that arrive: Blender delivers a timer event at most once a redraw, and a redraw can cost a
large part of a second (software OpenGL), so counting events would tie the speed to the
redraw rate. The speed is the scene's frame rate in steps a second: recording keys a step a
frame, so what was recorded plays back as fast as it was done.
"""

import time

import bpy

from .. import timeline
from ..blender import lookup
from .operators import NO_DEMONSTRATOR

MOST_STEPS_A_TICK = 30


class Pace:
    """How many steps are due for a held key: the time held times ``rate`` (steps a second).

    ``clock()`` gives seconds. The fraction of a step left over carries to the next call.
    At most ``most`` steps are due at once: after a stall (a slow render, a modal dialog) the
    time beyond that is dropped rather than caught up, so Blender never has to compute more
    than ``most`` steps before it redraws.
    """

    def __init__(self, rate, clock=time.monotonic, most=MOST_STEPS_A_TICK):
        if not rate > 0:
            raise ValueError(f"the rate must be a positive number of steps per second, got {rate!r}")
        self.rate, self.clock, self.most = rate, clock, most
        self.start()

    def start(self):
        """Count from now (a key pressed)."""
        self._since = self.clock()
        self._fraction = 0.0

    def due(self):
        """The whole steps due since ``start`` or the last call."""
        now = self.clock()
        owed = self._fraction + (now - self._since) * self.rate
        self._since = now
        steps = min(int(owed + 1e-9), self.most)  # 1e-9: a clock reading such as 0.1 * 3
        self._fraction = max(owed - steps, 0.0) if steps < self.most else 0.0
        return steps


class QD_OT_interactive(bpy.types.Operator):
    """Turn the tag live, as in the paper's qd: hold I, J or K (Shift: negative), Space resets, R records, Esc leaves"""

    bl_idname = "qd.interactive"
    bl_label = "Interactive Mode"
    bl_options = {"REGISTER", "UNDO"}

    KEYS = {"I": "i", "J": "j", "K": "k"}

    @classmethod
    def poll(cls, context):
        if context.area is None or context.area.type != "VIEW_3D":
            cls.poll_message_set("Run it from a 3D Viewport")
            return False
        if context.scene is None or lookup.find_belt(context.active_object) is None:
            cls.poll_message_set(NO_DEMONSTRATOR)
            return False
        return True

    def invoke(self, context, event):
        self.belt = lookup.find_belt(context.active_object)
        self.demonstrator = timeline.demonstrator_at(self.belt, context.scene.frame_current)
        self.held = None
        render = context.scene.render
        self.pace = Pace(render.fps / render.fps_base)
        self.timer = context.window_manager.event_timer_add(1 / self.pace.rate, window=context.window)
        context.window_manager.modal_handler_add(self)
        self.show_status(context)
        return {"RUNNING_MODAL"}

    def show_status(self, context):
        record = "on" if self.belt.qd.record else "off"
        context.area.header_text_set(
            f"Quaternion demonstrator: hold I, J, K (Shift: -i, -j, -k) | Space: reset | "
            f"R: record ({record}) | Esc: done"
        )

    def modal(self, context, event):
        try:
            _ = self.belt.name  # ReferenceError once the belt is deleted or undone away
        except ReferenceError:
            return self.finish(context, {"CANCELLED"})
        if event.type == "WINDOW_DEACTIVATE":
            self.held = None  # the key may be released elsewhere, unseen
            return {"PASS_THROUGH"}
        if event.type in self.KEYS:
            axis = ("-" if event.shift else "") + self.KEYS[event.type]
            if event.value == "PRESS" and axis != self.held:  # a held key repeats its press: not a new one
                self.advance(context)
                self.held = axis
                self.pace.start()
            elif event.value == "RELEASE" and self.held and self.held.endswith(self.KEYS[event.type]):
                self.advance(context)
                self.held = None
            return {"RUNNING_MODAL"}
        if event.type == "SPACE" and event.value == "PRESS":
            timeline.interactive_tick(self.belt, context.scene, self.demonstrator, None, self.belt.qd.record)
            return {"RUNNING_MODAL"}
        if event.type == "R" and event.value == "PRESS":
            self.belt.qd.record = not self.belt.qd.record
            self.show_status(context)
            return {"RUNNING_MODAL"}
        if event.type == "TIMER" and self.held:
            self.advance(context)
            return {"RUNNING_MODAL"}
        if event.type in {"ESC", "RIGHTMOUSE"} and event.value == "PRESS":
            return self.finish(context, {"FINISHED"})
        return {"PASS_THROUGH"}

    def advance(self, context):
        """The steps due for the held key up to now (none held: nothing)."""
        steps = self.pace.due() if self.held else 0
        if steps:
            timeline.interactive_tick(
                self.belt, context.scene, self.demonstrator, self.held, self.belt.qd.record, steps
            )
            context.area.tag_redraw()

    def finish(self, context, result):
        self.cancel(context)
        return result

    def cancel(self, context):
        """Every way out (Esc, a deleted belt, a file loaded meanwhile) removes the timer and header."""
        if self.timer is not None:
            context.window_manager.event_timer_remove(self.timer)
            self.timer = None
        if context.area is not None:
            context.area.header_text_set(None)


CLASSES = (QD_OT_interactive,)
