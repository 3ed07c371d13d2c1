"""The double cover of a path of rotations and its belt (core.lift), against closed forms."""

import math

import numpy as np
import pytest

from qd_addon.core import Demonstrator, lift, quat


def about_k(angles):
    """e^{(theta/2) k}: the rotations by theta about k, as unit quaternions."""
    angles = np.asarray(angles, dtype=float)
    return np.stack([np.cos(angles / 2), 0 * angles, 0 * angles, np.sin(angles / 2)], axis=1)


def random_signs(count, seed=3):
    return np.where(np.random.default_rng(seed).random(count) < 0.5, -1.0, 1.0)


def test_the_lift_of_a_spin_with_random_signs_is_the_closed_form():
    angles = np.linspace(0.0, 4 * math.pi, 97)
    sampled = about_k(angles) * random_signs(len(angles))[:, None]
    np.testing.assert_allclose(lift.continuous(sampled), about_k(angles), atol=1e-15)


def test_a_full_turn_ends_on_minus_one_and_two_full_turns_on_one():
    lifted = lift.continuous(about_k(np.linspace(0.0, 4 * math.pi, 49)) * random_signs(49, seed=5)[:, None])
    np.testing.assert_allclose(lifted[24], quat.MINUS_ONE, atol=1e-15)
    np.testing.assert_allclose(lifted[48], quat.ONE, atol=1e-15)


def test_the_lift_starts_on_the_positive_side_unless_asked_not_to():
    sampled = -about_k([0.2, 0.3])
    assert lift.continuous(sampled)[0, 0] > 0
    np.testing.assert_allclose(lift.continuous(sampled, start_positive=False), sampled, atol=1e-15)


def test_flips_are_the_keys_on_the_far_side_of_the_one_before():
    keys = about_k([0.0, 0.5, 1.0, 1.5, 2.0]) * np.array([1, 1, -1, -1, 1])[:, None]
    assert lift.flips(keys) == [2, 4]
    assert lift.continuous_signs(keys).tolist() == [1, 1, -1, -1, 1]
    assert lift.flips(lift.continuous(keys)) == []


def test_turn_between_is_the_angle_of_the_relative_rotation_either_sign():
    assert lift.turn_between(about_k([0.3])[0], -about_k([2.3])[0]) == pytest.approx(2.0)
    assert lift.turn_between(about_k([0.0])[0], about_k([1.5 * math.pi])[0]) == pytest.approx(0.5 * math.pi)


def test_the_path_turn_counts_the_long_way_round():
    assert lift.path_turn(about_k(np.linspace(0, 3 * math.pi, 61))) == pytest.approx(3 * math.pi)
    linear = np.linspace(about_k([0.2])[0], -about_k([0.4])[0], 200)  # a flipped key, interpolated
    assert lift.path_turn(linear) == pytest.approx(2 * math.pi - 0.2, abs=1e-9)


def test_the_belt_of_a_720_degree_spin_twists_fully_and_comes_back_untwisted():
    """Section 5.1: twist theta up to 360 degrees, then 4 pi - theta (the automatic belt trick)."""
    angles = np.linspace(0.0, 4 * math.pi, 121)
    states = lift.belt_states(about_k(angles) * random_signs(len(angles), seed=9)[:, None])
    twists = np.array([state.twist for state in states])
    np.testing.assert_allclose(twists, np.minimum(angles, 4 * math.pi - angles), atol=1e-9)
    assert twists[60] == pytest.approx(2 * math.pi)
    np.testing.assert_allclose(states[-1].q, quat.ONE, atol=1e-12)
    held = Demonstrator().turn("k", 4 * math.pi)[-1]
    np.testing.assert_allclose(states[-1].w, held.w, atol=1e-9)


def test_every_belt_ends_on_the_lifted_tag():
    rng = np.random.default_rng(11)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    angles = np.linspace(0.0, 5 * math.pi, 151)
    path = np.array([quat.from_axis_angle(axis + 0.2 * math.sin(a) * np.array([1, 0, 0]), a) for a in angles])
    lifted = lift.continuous(path * rng.choice([-1.0, 1.0], len(path))[:, None])
    for state, q in zip(lift.belt_states(path), lifted):
        assert np.linalg.norm(state.w) <= math.pi
        np.testing.assert_allclose(state.q, q, atol=1e-12)
        np.testing.assert_allclose(quat.exp(state.w), q, atol=1e-9)


@pytest.mark.parametrize("bad", [[[0, 0, 0, 0]], [[1, math.nan, 0, 0]], [], [[1, 0, 0]]])
def test_no_rotation_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="quaternion|shape"):
        lift.continuous(bad)


def test_a_path_too_long_for_one_animation_is_refused_before_any_step():
    with pytest.raises(ValueError, match="rotation path"):
        lift.belt_states(about_k(np.linspace(0, 1200 * math.pi, 4000)), epsilon=0.0005)


def test_quaternions_near_the_largest_floats_are_rotations_and_normalize():
    big32, big64 = float(np.finfo(np.float32).max), float(np.finfo(np.float64).max)
    q = np.array([[big32, 0, 0, 0], [big32, -big32, big32, big32], [big64, big64, 0, 0], [1e-300, 0, 0, 1e-300]])
    expected = np.array([[1, 0, 0, 0], [0.5, -0.5, 0.5, 0.5], [math.sqrt(0.5), math.sqrt(0.5), 0, 0], [0, 0, 0, 0]])
    assert lift.rotations(q).tolist() == [True, True, True, False]  # 1e-300 is below the smallest rotation
    np.testing.assert_allclose(lift.unit_quaternions(q[:3]), expected[:3], atol=1e-15)


def test_the_midpoint_from_q_to_minus_q_and_what_is_not_finite_are_no_rotations():
    q = np.array([0.5, 0.5, 0.5, 0.5])
    between = np.array([(1 - t) * q - t * q for t in np.linspace(0, 1, 33)])  # the components interpolated
    mask = lift.rotations(between)
    assert mask.sum() == 32 and not mask[16]  # through zero half-way
    assert lift.path_turn(between[mask]) == pytest.approx(2 * math.pi)  # a full turn on S^3, at once
    assert lift.rotations([[math.nan, 0, 0, 1], [math.inf, 0, 0, 0], [0, 0, 0, -math.inf]]).tolist() == [False] * 3
