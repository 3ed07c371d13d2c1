"""Interactive mode's event handling, driven with stand-in events (the bpy module has no window)
and a stand-in clock."""

import types

import bpy
import numpy as np
import pytest

from qd_addon import timeline
from qd_addon.core import Demonstrator
from qd_addon.ui.interactive import MOST_STEPS_A_TICK, Pace, QD_OT_interactive


class Clock:
    """A clock that moves only when told to (seconds)."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


def steps_while_ticking(pace, clock, interval, seconds):
    """The steps due, ticking every ``interval`` seconds for ``seconds`` from a press."""
    pace.start()
    total = 0
    for _ in range(round(seconds / interval)):
        clock.now += interval
        total += pace.due()
    return total


@pytest.mark.parametrize("interval", [1 / 30, 0.15, 0.2, 0.25, 0.75])
def test_the_steps_follow_the_time_held_not_the_ticks(interval):
    clock = Clock()
    assert steps_while_ticking(Pace(30, clock), clock, interval, seconds=6) == 180


def test_fractions_of_a_step_carry_over():
    clock = Clock()
    pace = Pace(24, clock)
    assert steps_while_ticking(pace, clock, 0.01, seconds=1) == 24  # 0.24 of a step a tick
    clock.now += 0.5 / 24
    assert pace.due() == 0
    clock.now += 0.5 / 24
    assert pace.due() == 1


def test_a_stall_is_bounded_and_not_caught_up_later():
    clock = Clock()
    pace = Pace(30, clock)
    clock.now += 60.0
    assert pace.due() == MOST_STEPS_A_TICK
    clock.now += 0.1
    assert pace.due() == 3


def test_a_press_starts_counting_afresh():
    clock = Clock()
    pace = Pace(30, clock)
    clock.now += 5.0  # no key held meanwhile
    pace.start()
    clock.now += 0.1
    assert pace.due() == 3


@pytest.mark.parametrize("rate", [0, -30, float("nan")])
def test_a_rate_that_is_not_positive_is_refused(rate):
    with pytest.raises(ValueError, match="positive"):
        Pace(rate)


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
    render = bpy.context.scene.render
    clock = Clock()
    operator = types.SimpleNamespace(
        belt=belt,
        demonstrator=timeline.demonstrator_at(belt, 1),
        held=None,
        timer="timer",
        KEYS=QD_OT_interactive.KEYS,
        pace=Pace(render.fps / render.fps_base, clock),
    )
    for name in ("show_status", "advance", "finish", "cancel"):
        setattr(operator, name, getattr(QD_OT_interactive, name).__get__(operator))
    context = types.SimpleNamespace(scene=bpy.context.scene, area=Area(), window_manager=manager, clock=clock)
    return operator, context


def tick(operator, context, seconds):
    """``seconds`` pass, then a timer event arrives."""
    context.clock.now += seconds
    return send(operator, context, "TIMER", value="NOTHING")


def send(operator, context, kind, value="PRESS", shift=False):
    event = types.SimpleNamespace(type=kind, value=value, shift=shift)
    return QD_OT_interactive.modal(operator, context, event)


def test_holding_keys_turns_the_tag_and_releasing_stops_it(belt):
    belt.qd.record = False
    operator, context = session(belt)
    reference = Demonstrator(epsilon=belt.qd.epsilon, s_max=belt.qd.s_max)
    rate = operator.pace.rate
    assert send(operator, context, "J", shift=True) == {"RUNNING_MODAL"} and operator.held == "-j"
    for _ in range(5):
        tick(operator, context, 1 / rate)
        reference.step("-j")
    send(operator, context, "J", shift=True)  # the key's auto-repeat: still the same hold
    send(operator, context, "J", value="RELEASE")
    tick(operator, context, 1.0)  # released: no step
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
        tick(operator, context, 1 / operator.pace.rate)
    assert bpy.context.scene.frame_current == 4


def test_under_a_slow_redraw_a_held_key_keeps_its_speed(belt):
    """Timer events 0.2 s apart (a redraw that slow): a second's hold is still a second's steps,
    counted up to the release, and recorded a step a frame."""
    belt.qd.record = True
    operator, context = session(belt)
    rate = operator.pace.rate
    send(operator, context, "I")
    for _ in range(5):
        tick(operator, context, 0.2)
    context.clock.now += 0.5
    send(operator, context, "I", value="RELEASE")
    steps = round(1.5 * rate)
    assert bpy.context.scene.frame_current == 1 + steps
    reference = Demonstrator(epsilon=belt.qd.epsilon, s_max=belt.qd.s_max)
    states = [reference.step("i") for _ in range(steps)]
    for frame in (2, 1 + steps // 2, 1 + steps):
        bpy.context.scene.frame_set(frame)
        np.testing.assert_allclose(belt.qd.w, states[frame - 2].w, atol=1e-7)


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
