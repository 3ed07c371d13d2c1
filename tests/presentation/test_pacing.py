"""The schedule with rhythm: holds, easing, the regulated belt trick, the animated reset."""

import math

import numpy as np
import pytest

from qd_addon.core import Demonstrator
from qd_addon.presentation.pacing import TAG_POINTS, Pace, schedule, smoothstep, tag_points
from qd_addon.presentation.program import parse, run_program

FPS = 30


def rotated(w, v):
    """R(e^w) v, a rotation of v by 2|w| about w/|w| (Rodrigues' formula), over the leading axes
    of w and v (broadcast, the last axis the three components)."""
    half_angle = np.linalg.norm(w, axis=-1, keepdims=True)
    u = np.divide(w, half_angle, out=np.zeros(np.shape(w)), where=half_angle > 0)
    cos, sin = np.cos(2.0 * half_angle), np.sin(2.0 * half_angle)
    return v * cos + np.cross(u, v) * sin + u * np.sum(u * v, axis=-1, keepdims=True) * (1.0 - cos)


def reference_tags(ws, samples=4001):
    """The tag's points at each of the states ``ws`` by eq. 14 integrated numerically (trapezoid
    rule over R(e^{s w}) k): (states, points, 3)."""
    ws = np.atleast_2d(ws)
    s = np.linspace(0.0, 1.0, samples)
    tangents = rotated(s[None, :, None] * ws[:, None, :], np.array([0.0, 0.0, 1.0]))
    ends = np.trapezoid(tangents, s, axis=1) if hasattr(np, "trapezoid") else np.trapz(tangents, s, axis=1)
    return ends[:, None, :] + rotated(ws[:, None, :], np.array(TAG_POINTS)[None, :, :])


def reference_speeds(ws):
    points = reference_tags(ws, samples=401)
    return np.max(np.linalg.norm(np.diff(points, axis=0), axis=2), axis=1)


def still_runs(w):
    """Lengths of the runs of identical consecutive frames."""
    runs, length = [], 1
    for a, b in zip(w[:-1], w[1:]):
        if np.array_equal(a, b):
            length += 1
        else:
            runs.append(length)
            length = 1
    return runs + [length]


@pytest.fixture(scope="module")
def hold_k():
    return schedule(parse("hold:k:720"), Pace(fps=FPS))


def test_smoothstep():
    u = np.linspace(0, 1, 101)
    np.testing.assert_allclose(smoothstep(u), 3 * u**2 - 2 * u**3)
    assert smoothstep(-1.0) == 0.0 and smoothstep(2.0) == 1.0


def test_tag_points_follow_eq_14():
    rng = np.random.default_rng(3)
    states = [np.zeros(3), np.array([0, 0, math.pi]), np.array([math.pi / 2, 0, 0])]
    for w in states + list(rng.uniform(-1.8, 1.8, (4, 3))):
        np.testing.assert_allclose(tag_points(w)[0], reference_tags(w)[0], atol=1e-6)


def test_a_multiplication_is_eased_and_held():
    pace = Pace(fps=FPS)
    result = schedule(parse("i"), pace)
    lead, move = result.segments
    assert (lead.start, lead.still, lead.end) == (0, 0, 19)  # 0.6 s of the 1 state after frame 0
    assert move.still - move.start + 1 == 45  # 1.5 s at 30 fps
    assert move.end - move.still == 1 + 75  # the arrival, then 2.5 s still
    assert result.frames == move.end
    np.testing.assert_array_equal(result.q[-1], [0, 1, 0, 0])  # exactly i
    np.testing.assert_allclose(result.w[-1], [math.pi / 2, 0, 0], atol=1e-12)
    steps = np.linalg.norm(np.diff(result.w[move.start - 1 : move.still + 1], axis=0), axis=1)
    assert steps[0] < 0.1 * steps.max() and steps[-1] < 0.1 * steps.max()  # eased in and out
    assert abs(np.argmax(steps) - (len(steps) - 1) / 2) <= 1
    assert steps.max() == pytest.approx(1.5 * steps.mean(), rel=0.03)  # smoothstep's peak
    # every frame's q is the exponential of its w (eq. 4): cos|w| + sin|w| w/|w|
    length = np.linalg.norm(result.w, axis=1)
    direction = np.divide(result.w, length[:, None], out=np.zeros_like(result.w), where=length[:, None] > 0)
    np.testing.assert_allclose(
        result.q, np.column_stack([np.cos(length), np.sin(length)[:, None] * direction]), atol=1e-12
    )


def test_every_state_reached_is_held_for_a_class():
    result = schedule(parse("i j -k reset k k trick hold:k:360 pause"), Pace(fps=FPS))
    for segment in result.segments[1:-1]:
        assert np.all(result.w[segment.still : segment.end] == result.w[segment.still])
        assert segment.end - segment.still >= 2.5 * FPS
    pause = result.segments[-1]
    assert pause.start == pause.still and pause.end - pause.start == FPS  # pause: 1 s by default
    assert min(still_runs(result.w)) == 1 and max(still_runs(result.w)) >= FPS
    assert schedule(parse("i pause:2.5"), Pace(fps=FPS)).segments[-1].end - schedule(parse("i")).frames == 75


def test_the_automatic_belt_trick_is_slowed(hold_k):
    """Section 5.1: holding k, the trick at the midway point; it lasts >= 2 s and the tag moves at
    most 3 times as fast as in the fastest frame of a multiplication by k (which turns it in place)
    or by i (which swings it round)."""
    (segment,) = hold_k.segments[1:]
    (trick,) = segment.tricks
    a, b = trick
    assert b - a >= 2 * FPS
    np.testing.assert_array_equal(hold_k.q[a:b], np.tile([-1.0, 0, 0, 0], (b - a, 1)))  # the tag stays at -1
    np.testing.assert_allclose(hold_k.w[a - 1], [0, 0, math.pi], atol=1e-9)  # from pi k
    assert np.arccos(-hold_k.w[b - 1][2] / math.pi) <= 0.1 + 1e-9  # to -pi k, within s_max
    np.testing.assert_allclose(np.linalg.norm(hold_k.w[a:b], axis=1), math.pi, atol=1e-9)
    speeds = reference_speeds(hold_k.w)
    during_trick = speeds[a - 1 : b - 1].max()
    turning = np.delete(speeds, np.arange(a - 1, b - 1))
    assert during_trick <= 3.0 * turning.max()
    multiply_k, multiply_i = (reference_speeds(schedule(parse(axis), Pace(fps=FPS)).w).max() for axis in "ki")
    assert during_trick <= 3.0 * multiply_k * 1.001 and during_trick <= 3.0 * multiply_i
    assert np.allclose(hold_k.q[-1], [1, 0, 0, 0]) and np.linalg.norm(hold_k.w[-1]) < 1e-6  # back to 1 after 720


def test_a_near_miss_of_minus_one_is_a_slowed_trick_too():
    """Section 4.3: a tag path that misses -1 narrowly swings the geodesic across S^3 in a few
    regulated steps while the tag barely turns; that too is a trick, and is slowed."""
    result = schedule(parse("hold:k:720"), Pace(fps=FPS), Demonstrator.from_geodesic([0.1, 0.2, 3.0]))
    ((a, b),) = result.segments[1].tricks
    assert b - a >= 2 * FPS
    before, after = result.w[a - 1], result.w[b - 1]
    assert np.degrees(np.arccos(before @ after / np.linalg.norm(before) / np.linalg.norm(after))) > 150
    assert np.all(np.linalg.norm(result.w[a:b], axis=1) > 3.0)  # near the sphere |w| = pi
    speeds = reference_speeds(result.w)
    multiply_k = reference_speeds(schedule(parse("k"), Pace(fps=FPS)).w).max()
    assert speeds[a - 1 : b - 1].max() <= 3.0 * multiply_k * 1.001


def test_the_belt_never_passes_a_full_twist():
    result = schedule(parse("k k k k i i i reset hold:j:1080"), Pace(fps=FPS))
    assert np.max(np.linalg.norm(result.w, axis=1)) <= math.pi
    assert sum(len(segment.tricks) for segment in result.segments) >= 3


def test_reset_unwinds_monotonically():
    demonstrator = Demonstrator()
    run_program(demonstrator, "i j")  # k, w = (pi/2) k
    demonstrator.multiply("i")  # k i = j, off the principal path
    result = schedule(parse("reset"), Pace(fps=FPS), demonstrator)
    start = np.linalg.norm(result.w[0])
    twist = 2 * np.linalg.norm(result.w, axis=1)
    assert np.all(np.diff(twist) <= 1e-12) and twist[0] == pytest.approx(2 * start)
    moving = result.w[: result.segments[1].still]
    directions = moving / np.linalg.norm(moving, axis=1)[:, None]
    np.testing.assert_allclose(np.abs(directions @ (result.w[0] / start)), 1.0, atol=1e-9)
    np.testing.assert_array_equal(result.w[-1], [0, 0, 0])
    np.testing.assert_array_equal(result.q[-1], [1, 0, 0, 0])
    assert np.array_equal(demonstrator.q, [1, 0, 0, 0])
    assert schedule(parse("reset reset"), Pace(fps=FPS)).segments[1].still == schedule(parse("reset")).segments[1].start


def test_durations_are_configurable():
    pace = Pace(fps=24, multiply_seconds=2.0, hold_seconds=1.0, trick_seconds=5.0, lead_in_seconds=0.25)
    result = schedule(parse("k k trick"), pace)
    lead, first, second, trick = result.segments
    assert lead.end == 7 and first.still - first.start + 1 == 48 and first.end - first.still == 1 + 24
    assert trick.tricks[0][1] - trick.tricks[0][0] >= 5 * 24


def test_bad_input_changes_nothing():
    demonstrator = Demonstrator()
    demonstrator.multiply("i")
    before = demonstrator.state
    with pytest.raises(ValueError, match="move 2 'trick': a belt trick needs the -1 state"):
        schedule(parse("j trick"), Pace(), Demonstrator())
    with pytest.raises(ValueError, match="token 1 'x'"):
        schedule(parse("x"), Pace(), demonstrator)
    assert demonstrator.state == before
    with pytest.raises(ValueError, match="would pass 200 frames at move 2 'j'"):
        schedule(parse("i j k"), Pace(max_frames=200))
    assert schedule(parse("i"), Pace(hold_seconds=0, lead_in_seconds=0)).frames == 1 + 45
    for bad in (
        {"fps": 0},
        {"hold_seconds": -1},
        {"trick_seconds": 0},
        {"trick_speed_ratio": math.nan},
        {"max_frames": 1.5},
        {"multiply_seconds": True},
    ):
        with pytest.raises(ValueError, match=next(iter(bad))):
            Pace(**bad)


def test_distinct_frames_skip_the_holds(hold_k):
    distinct = hold_k.distinct()
    assert distinct[0] and distinct.sum() == hold_k.frames - sum(run - 1 for run in still_runs(hold_k.w))


def test_a_narrated_timeline_starts_each_move_at_its_cue():
    """Cues at 0, 3 and 7.5 s (30 fps): the moves start on frames 1 (the first after the start
    state), 90 and 225, each state held until the next cue, the last until its cue's end."""
    narration = ((0, 2000), (3000, 6000), (7500, 9010))
    result = schedule(parse("i j reset"), Pace(fps=FPS, narration=narration))
    moves = result.segments[1:]
    assert [segment.start for segment in moves] == [1, 90, 225]
    assert [segment.end for segment in moves] == [90, 225, 271]  # 9.01 s: 270.3 frames, rounded up
    assert all(segment.still - segment.start + 1 == 45 for segment in moves)  # half turns at the pace
    with pytest.raises(ValueError, match=r"move 2 'j' is due at 1\.00 s .* runs to 1\.53 s"):
        schedule(parse("i j reset"), Pace(fps=FPS, narration=((0, 1000), (1000, 2000), (5000, 6000))))
    with pytest.raises(ValueError, match="the narration has 2 cues and the program 3 steps"):
        schedule(parse("i j reset"), Pace(fps=FPS, narration=((0, 1000), (3000, 4000))))
    for bad in (((0, 1000), (900, 2000)), ((500, 500),), ((0.5, 1000),)):
        with pytest.raises(ValueError, match="narration cue"):
            Pace(narration=bad)


@pytest.mark.parametrize(("program", "s_max", "tilt", "swing"), [("k", 3.0, 1.0, 179.0), ("trick", 4.0, 0.0, 180.0)])
def test_a_swing_across_the_sphere_at_once_is_paced_evenly(program, s_max, tilt, swing):
    """At -1 with s_max near or past pi (little or no regulation, section 4.3), the demonstrator
    swings its geodesic across the sphere |w| = pi at once: turning on by k from a geodesic
    ``tilt`` degrees off k, it slides s_max towards -k (eq. 16-18 allow that much) and the rest
    of the way to -pi k in a shortened step, and an explicit trick from pi k goes to -pi k in
    one step. The trick eases it along a great circle, each step its length's share of the frames
    (every frame's w in one plane through 0), its direction turning at most 1.5 times
    (smoothstep's peak) its mean angle a frame, never snapping, in the pace's trick_seconds."""
    off = math.radians(tilt)
    start = Demonstrator.from_geodesic(np.pi * np.array([math.sin(off), 0.0, math.cos(off)]), s_max=s_max)
    result = schedule(parse(program), Pace(fps=FPS), start)
    ((a, b),) = result.segments[-1].tricks
    assert b - a == round(Pace().trick_seconds * FPS)
    w = result.w[a - 1 : b]
    directions = w / np.linalg.norm(w, axis=1)[:, None]
    assert np.degrees(np.arccos(np.clip(directions[0] @ directions[-1], -1, 1))) == pytest.approx(swing, abs=1e-3)
    normal = np.linalg.svd(directions)[2][-1]  # the plane's normal: the least squares fit
    np.testing.assert_allclose(directions @ normal, 0.0, atol=1e-9)
    turns = np.arccos(np.clip(np.sum(directions[1:] * directions[:-1], axis=1), -1.0, 1.0))
    assert turns.max() <= 1.5 * turns.mean() * 1.001


@pytest.mark.parametrize("hours", [2000, 24])
def test_a_cue_past_the_longest_movie_is_refused_before_its_hold_is_made(hours):
    import tracemalloc

    late = hours * 3_600_000
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"move 2 'j' is due at .* past the 108000 frames"):
            schedule(parse("i j"), Pace(fps=FPS, narration=((0, 1000), (late, late + 1000))))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 50e6, peak  # the hold of 2000 hours would take gigabytes


def test_the_pacing_takes_moves_not_text():
    """Programs are parsed at the edge; text given to the pacing is refused, saying so."""
    with pytest.raises(TypeError, match="program.parse"):
        schedule("i j")
