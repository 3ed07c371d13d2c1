"""presentation.morph_keys: the keyframes kept redraw every frame within the tolerance, and few are kept."""

import numpy as np
import pytest

from qd_addon.presentation.morph_keys import interpolation_error, keyframes


def largest_distance(true):
    return lambda c, points: float(np.max(np.linalg.norm(points - true[c], axis=1)))


def redrawn_error(positions, kept, measure):
    return max(interpolation_error(positions, a, b, measure) for a, b in zip(kept, kept[1:]))


def test_a_straight_steady_motion_and_a_hold_keep_their_ends():
    t = np.r_[np.linspace(0.0, 1.0, 50), np.ones(30)]  # moves at a constant speed, then holds
    positions = t[:, None, None] * np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 3.0]])[None]
    kept = keyframes(positions, 1e-9, largest_distance(positions))
    assert kept == [0, 49, 79]


def test_a_circle_keeps_what_its_sagitta_needs():
    """Chords of a unit circle through angle a miss it by at most 1 - cos(a/2) (the sagitta)."""
    angles = np.linspace(0.0, 2 * np.pi, 721)
    positions = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)[:, None, :]
    tolerance = 1e-3
    kept = keyframes(positions, tolerance, largest_distance(positions))
    assert redrawn_error(positions, kept, largest_distance(positions)) <= tolerance
    step = angles[1] - angles[0]
    widest = 2 * np.arccos(1 - tolerance)  # the widest chord within the tolerance
    least = int(np.ceil(2 * np.pi / widest))
    assert least <= len(kept) - 1 <= 1.3 * least + 2  # near the fewest chords possible
    assert max(np.diff(kept)) * step <= widest + 1e-9


def test_random_motion_is_redrawn_within_the_tolerance(rng):
    positions = np.cumsum(rng.normal(size=(200, 5, 3)) * 0.01, axis=0)
    measure = largest_distance(positions)
    kept = keyframes(positions, 0.02, measure)
    assert kept[0] == 0 and kept[-1] == 199 and kept == sorted(set(kept))
    assert redrawn_error(positions, kept, measure) <= 0.02
    assert len(kept) < 200


def test_one_frame_and_bad_input():
    assert keyframes(np.zeros((1, 4, 3)), 0.5, lambda c, p: 0.0) == [0]
    with pytest.raises(ValueError, match="no frames"):
        keyframes(np.zeros((0, 4, 3)), 0.5, lambda c, p: 0.0)
    with pytest.raises(ValueError, match="tolerance"):
        keyframes(np.zeros((3, 4, 3)), 0.0, lambda c, p: 0.0)


def test_a_bound_stops_the_search_one_keyframe_past_it():
    """With ``most``, the keyframes are the first most + 1 of the unbounded search (it goes
    left to right), and no frame is measured more than two spans beyond the last of them."""
    angles = np.linspace(0.0, 2 * np.pi, 721)
    positions = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)[:, None, :]
    measured = []

    def measure(c, points):
        measured.append(c)
        return largest_distance(positions)(c, points)

    whole = keyframes(positions, 1e-3, measure)
    measured.clear()
    bounded = keyframes(positions, 1e-3, measure, most=10)
    assert bounded == whole[:11] and len(whole) > 11
    assert max(measured) <= bounded[-1] + 2 * (bounded[-1] - bounded[-2])
    assert keyframes(positions, 1e-3, largest_distance(positions), most=len(whole)) == whole
