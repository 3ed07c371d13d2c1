"""Interactive mode's event handling, driven with stand-in events (the bpy module has no window)."""

import types

import bpy
import numpy as np

from qd_addon import timeline
from qd_addon.core import Demonstrator
from qd_addon.operators import QD_OT_interactive


class Area:
    def __init__(self):
        self.header = "unset"

    def header_text_set(self, text):
        self.header = text

    def tag_redraw(self):
        pass


class WindowManager:
    def __init__(self):
        self.timers = []

    def event_timer_remove(self, timer):
        self.timers.remove(timer)


def session(belt):
    """An operator-like object in the state invoke() leaves, and a context for it."""
    manager = WindowManager()
    manager.timers.append("timer")
    operator = types.SimpleNamespace(belt=belt, demonstrator=timeline.demonstrator_at(belt, 1), held=None,
                                     timer="timer", KEYS=QD_OT_interactive.KEYS)
    for name in ("show_status", "finish", "cancel"):
        setattr(operator, name, getattr(QD_OT_interactive, name).__get__(operator))
    context = types.SimpleNamespace(scene=bpy.context.scene, area=Area(), window_manager=manager)
    return operator, context


def send(operator, context, kind, value="PRESS", shift=False):
    event = types.SimpleNamespace(type=kind, value=value, shift=shift)
    return QD_OT_interactive.modal(operator, context, event)


def test_holding_keys_turns_the_tag_and_releasing_stops_it(belt):
    belt.qd.record = False
    operator, context = session(belt)
    reference = Demonstrator(epsilon=belt.qd.epsilon, s_max=belt.qd.s_max)
    assert send(operator, context, "J", shift=True) == {"RUNNING_MODAL"} and operator.held == "-j"
    for _ in range(5):
        send(operator, context, "TIMER", value="NOTHING")
        reference.step("-j")
    send(operator, context, "J", value="RELEASE")
    send(operator, context, "TIMER", value="NOTHING")  # released: no step
    np.testing.assert_allclose(belt.qd.w, reference.w, atol=1e-7)
    send(operator, context, "SPACE")
    np.testing.assert_array_equal(belt.qd.w, [0, 0, 0])
    assert send(operator, context, "MOUSEMOVE", value="NOTHING") == {"PASS_THROUGH"}  # navigation still works


def test_recording_keys_a_step_a_frame(belt):
    belt.qd.record = False
    operator, context = session(belt)
    send(operator, context, "R")
    assert belt.qd.record and "record (on)" in context.area.header
    send(operator, context, "K")
    for _ in range(3):
        send(operator, context, "TIMER", value="NOTHING")
    assert bpy.context.scene.frame_current == 4


def test_every_way_out_removes_the_timer_and_the_header(belt):
    operator, context = session(belt)
    assert send(operator, context, "ESC") == {"FINISHED"}
    assert context.window_manager.timers == [] and context.area.header is None
    operator, context = session(belt)
    send(operator, context, "I")
    send(operator, context, "WINDOW_DEACTIVATE", value="NOTHING")
    assert operator.held is None  # a key released elsewhere does not stay held
    bpy.data.objects.remove(belt)
    assert send(operator, context, "TIMER", value="NOTHING") == {"CANCELLED"}
    assert context.window_manager.timers == [] and context.area.header is None
