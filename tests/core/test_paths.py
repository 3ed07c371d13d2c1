"""Quaternion paths on the S^2 slice of S^3 (figures 4, 6, 7)."""

import math

import numpy as np
import pytest

from qd_addon.core import paths, quat
from qd_addon.core.deformations import belt_trick_rotation

ONE, MINUS_ONE = (0, 1, 0), (0, -1, 0)  # slice coordinates (x, r, z): i right, 1 up, k towards the viewer
AXIS_K, AXIS_I = (0, 0, 1), (1, 0, 0)


def test_belt_trick_paths_fig4():
    """t = 0: from 1 through k to -1; t = 1/2: through i; t = 1: through -k; all on the slice."""
    for t, middle in ((0.0, AXIS_K), (0.5, AXIS_I), (1.0, (0, 0, -1))):
        q = paths.belt_trick_path(t, samples=129)
        np.testing.assert_array_equal(q[:, 2], 0.0)
        points = paths.to_slice(q)
        np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0, atol=1e-15)
        np.testing.assert_allclose(points[[0, 64, 128]], [ONE, middle, MINUS_ONE], atol=1e-15)


def test_the_slice_is_drawn_in_the_demonstrators_frame():
    """i to the right, the real part up (where the demonstrator has j), k towards the viewer; the
    frame (i, 1, k) right-handed like the demonstrator's (i, j, k)."""
    axes = paths.to_slice(np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1]]))
    np.testing.assert_array_equal(axes, np.eye(3))
    assert np.dot(np.cross(axes[0], axes[1]), axes[2]) == 1.0


def test_belt_trick_path_is_what_the_deformation_applies_shell_by_shell():
    radius = np.linspace(1.0, 0.25, 9)
    x = np.stack([np.zeros(9), np.zeros(9), radius], axis=1)
    np.testing.assert_allclose(paths.belt_trick_path(0.3, samples=9), belt_trick_rotation(x, 0.3, 0.25), atol=1e-15)


def test_unfurling_paths_fig6():
    """s = 1, t = 0: a full circle from 1 through k, -1 and -k back to 1; t = 1: the point 1."""
    circle = paths.to_slice(paths.unfurling_path(1.0, 0.0, samples=129))
    np.testing.assert_allclose(circle[[0, 32, 64, 96, 128]], [ONE, AXIS_K, MINUS_ONE, (0, 0, -1), ONE], atol=1e-15)
    np.testing.assert_allclose(paths.unfurling_path(1.0, 1.0), np.tile([1.0, 0, 0, 0], (129, 1)), atol=1e-15)
    np.testing.assert_allclose(paths.unfurling_path(-1.0, 0.0), np.tile([1.0, 0, 0, 0], (129, 1)), atol=1e-15)
    for t in np.linspace(0, 1, 7):  # every circle begins and ends at 1
        q = paths.unfurling_path(1.0, t)
        np.testing.assert_allclose(q[[0, -1]], [[1, 0, 0, 0], [1, 0, 0, 0]], atol=1e-15)
        np.testing.assert_allclose(quat.norm(q), 1.0, atol=1e-15)


def test_belt_geodesic_fig7():
    w = np.array([0.0, 0.0, math.pi / 2])
    q = paths.belt_path(w, samples=33)
    np.testing.assert_allclose(q[-1], [0, 0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(paths.to_slice(q)[16], [0, math.cos(math.pi / 4), math.sin(math.pi / 4)], atol=1e-15)
    with pytest.raises(ValueError, match="samples"):
        paths.belt_path(w, samples=0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_parameters_raise_naming_them(bad):
    for message, call in [
        ("t must be finite", lambda: paths.belt_trick_path(bad)),
        ("s must be finite", lambda: paths.unfurling_path(bad, 0.5)),
        ("t must be finite", lambda: paths.unfurling_path(0.5, bad)),
        ("NaN or infinite", lambda: paths.belt_path([0, bad, 1])),
        ("NaN or infinite", lambda: paths.to_slice([1, 0, bad, 0])),
    ]:
        with pytest.raises(ValueError, match=message):
            call()
