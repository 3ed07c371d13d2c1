"""The follow preset: an object keyed with a quaternion flip and its belt, then the keys fixed."""

import math

import numpy as np
import pytest

from qd_addon.blender import quaternion_curves
from qd_addon.kinds import follower
from qd_addon.pipeline import scene as scene_module


@pytest.fixture(scope="module")
def built():
    scene, _, animated = scene_module.build_scene(scene_module.SceneOptions(program="follow"))
    (belt,) = [obj for obj in scene.objects if obj.qd.role == follower.ROLE]
    return scene, animated, belt


def hold_frames(animated):
    """The middle frame of each hold: the cues of the preset's holds, in order (30 fps)."""
    return [round(1 + 0.5 * (cue.start + cue.end) * 30 / 1000) for cue in animated.cues[2::2]]


def test_the_flip_turns_the_long_way_and_the_fixed_keys_the_short_way(built):
    scene, animated, belt = built
    twists = [math.degrees(follower.state_at(belt, frame).twist) for frame in hold_frames(animated)]
    assert twists == pytest.approx([300.0, 0.0, 60.0], abs=1e-3)  # the long way, back, the short way


def test_the_keys_of_both_halves_are_the_same_rotations_only_the_first_half_flipped(built):
    scene, animated, belt = built
    (owner,) = quaternion_curves.quaternion_curves(belt.qd.follow_source)
    every = quaternion_curves.key_frames(owner)
    # the keys of the story, where its captions change; a still before a turn while its caption is
    # read repeats the key before it
    steps = {round(1 + cue.start * 30 / 1000) for cue in animated.cues[1:]} | {max(every)}
    frames = [frame for frame in every if frame in steps]
    keys = quaternion_curves.evaluate(owner, frames)
    assert len(keys) == 8 and len(every) > 8
    np.testing.assert_allclose(np.abs(np.sum(keys[:4] * keys[4:], axis=1)), 1.0, atol=1e-6)
    flips = quaternion_curves.find_flips(owner)
    before = {frame: every[every.index(frame) - 1] for frame in frames[1:]}  # the key just before
    assert [(flip.before, flip.frame) for flip in flips] == [(before[frames[1]], frames[1]), (frames[2], frames[3])]
    assert all(flip.turn == pytest.approx(math.radians(300.0), abs=1e-3) for flip in flips)


def test_every_step_is_captioned_in_order(built):
    _, animated, _ = built
    texts = [cue.text for cue in animated.cues]
    assert len(texts) == 8 and "\u2212r" in texts[1] and "Make Quaternions Continuous" in texts[4]
    assert all(a.end == b.start for a, b in zip(animated.cues, animated.cues[1:]))
