"""The eyepoints (presentation.eyepoint): the view from an elevation and an azimuth against its
closed form."""

import math

import numpy as np
import pytest

from qd_addon.presentation import eyepoint


@pytest.mark.parametrize(
    "elevation, azimuth",
    [(eyepoint.ELEVATION, eyepoint.AZIMUTH), (eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH), (0.0, 0.0), (-0.7, 2.5)],
)
def test_the_view_axes_are_the_turned_frame(elevation, azimuth):
    """Seen from (elevation, azimuth) the picture's right is i turned by the azimuth about j, its up
    j tilted back by the elevation, and the three form a right-handed orthonormal frame."""
    right, up, towards = (np.array(axis) for axis in eyepoint.view_axes(elevation, azimuth))
    e, a = elevation, azimuth
    np.testing.assert_allclose(right, [math.cos(a), 0.0, -math.sin(a)], atol=1e-15)
    np.testing.assert_allclose(up, [-math.sin(e) * math.sin(a), math.cos(e), -math.sin(e) * math.cos(a)], atol=1e-15)
    np.testing.assert_allclose(towards, eyepoint.direction(elevation, azimuth), atol=0)
    np.testing.assert_allclose(np.array([right, up, towards]) @ np.array([right, up, towards]).T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(np.cross(right, up), towards, atol=1e-15)


def test_the_balls_axes_stand_apart_in_its_picture():
    """From the ball's eyepoint i points right, j up and k down to the left, each at least 0.75 of its
    length in the picture."""
    right, up, _ = eyepoint.view_axes(eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH)
    seen = {axis: np.array([right[n], up[n]]) for n, axis in enumerate("ijk")}
    assert all(np.linalg.norm(v) >= 0.75 for v in seen.values())
    assert seen["i"][0] > 0.7 and seen["j"][1] > 0.85 and seen["k"][0] < -0.6 and seen["k"][1] < 0
