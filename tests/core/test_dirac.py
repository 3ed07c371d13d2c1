"""Belts in the hollow ball (section 3): ends on the spheres, the deformations' endpoints."""

import math

import numpy as np
import pytest

from qd_addon.core import dirac, quat
from qd_addon.core.deformations import unfurling_deformation

R0 = 0.3


def test_directions_are_unit_and_spread():
    for count in (1, 2, 8, 64):
        d = dirac.belt_directions(count)
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
        if count > 1:
            closest = min(np.linalg.norm(a - b) for n, a in enumerate(d) for b in d[n + 1 :])
            assert closest > 1.5 / math.sqrt(count)  # no two belts crowd together
    np.testing.assert_allclose(np.mean(dirac.belt_directions(64), axis=0), 0.0, atol=0.01)  # balanced


def test_belts_are_the_papers_strip_ending_on_the_spheres():
    points = dirac.belt_points(8, 0.05, R0, radial=17, across=5)
    assert points.shape == (8, 17, 5, 3)
    np.testing.assert_allclose(np.linalg.norm(points[:, 0], axis=-1), R0)
    np.testing.assert_allclose(np.linalg.norm(points[:, -1], axis=-1), 1.0)
    single = dirac.belt_points(1, 0.05, R0, radial=9, across=3)[0]  # along k, across i: section 3.1
    np.testing.assert_allclose(single[..., 1], 0.0, atol=1e-15)
    assert np.all(np.abs(single[..., 0]) <= 0.05 + 1e-15) and np.all(single[..., 2] > 0)


@pytest.mark.parametrize("mode", dirac.MODES)
def test_ends_stay_on_their_spheres_and_the_outer_end_never_moves(mode):
    points = dirac.belt_points(16, 0.05, R0, radial=9, across=3)
    for tau in np.linspace(0, 1, 9):
        moved = dirac.deform(points, mode, 2 * tau - 1, tau, R0)
        np.testing.assert_allclose(np.linalg.norm(moved, axis=-1), np.linalg.norm(points, axis=-1), atol=1e-12)
        np.testing.assert_allclose(moved[:, -1], points[:, -1], atol=1e-12)


def test_the_inner_end_turns_with_the_inner_sphere():
    points = dirac.belt_points(16, 0.05, R0, radial=9, across=3)
    for mode, s, t in (("unfurl", 0.3, 0.0), ("spin", 0.0, 0.35), ("trick", 0.0, 0.6)):
        q = dirac.inner_rotation(mode, s, t, R0)
        np.testing.assert_allclose(dirac.deform(points, mode, s, t, R0)[:, 0], quat.rotate(q, points[:, 0]), atol=1e-12)


def test_the_spin_turns_the_inner_sphere_720_degrees_and_returns_to_untwisted():
    points = dirac.belt_points(8, 0.05, R0, radial=9, across=3)
    np.testing.assert_allclose(dirac.deform(points, "spin", 0, 0.0, R0), points, atol=1e-12)
    np.testing.assert_allclose(dirac.deform(points, "spin", 0, 1.0, R0), points, atol=1e-12)
    turns = []
    for tau in np.linspace(0, 1, 401):
        q = dirac.inner_rotation("spin", 0, tau, R0)
        turns.append(2 * math.atan2(q[3], q[0]))  # the inner sphere turns about k
    assert np.unwrap(turns)[-1] - np.unwrap(turns)[0] == pytest.approx(4 * math.pi, abs=1e-9)


def test_unfurl_is_the_unfurling_deformation():
    points = dirac.belt_points(4, 0.05, R0, radial=9, across=3)
    np.testing.assert_allclose(
        dirac.deform(points, "unfurl", 0.4, 0.7, R0), unfurling_deformation(points, 0.4, 0.7, R0), atol=1e-15
    )


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: dirac.belt_directions(0), "1 to 64"),
        (lambda: dirac.belt_directions(65), "1 to 64"),
        (lambda: dirac.belt_points(4, 0.4, R0), "half width"),
        (lambda: dirac.belt_points(4, 0.05, 1.2), "inner radius"),
        (lambda: dirac.belt_points(4, 0.05, R0, radial=1), "radial"),
        (lambda: dirac.deform(np.zeros((1, 3)) + 0.5, "twirl", 0, 0, R0), "twirl"),
        (lambda: dirac.deform(np.zeros((1, 3)) + 0.5, "unfurl", 2.0, 0, R0), "s must"),
        (lambda: dirac.deform(np.zeros((1, 3)) + 0.5, "trick", 0, -0.5, R0), "t must"),
        (lambda: dirac.belt_points(4, 0.05, R0, radial=dirac.MAX_RADIAL + 1), "radial.*513$"),
        (lambda: dirac.belt_points(4, 0.05, R0, across=dirac.MAX_ACROSS + 1), "across.*33$"),
        (lambda: dirac.belt_points(4, "wide", R0), "half width.*'wide'$"),
        (lambda: dirac.deform(np.zeros((1, 3)) + 0.5, "unfurl", "s", 0, R0), "s must.*'s'$"),
    ],
)
def test_bad_input_raises(call, message):
    with pytest.raises(ValueError, match=message):
        call()


NON_FINITE = [float("nan"), float("inf"), -float("inf")]


@pytest.mark.parametrize("bad", NON_FINITE)
@pytest.mark.parametrize("mode", dirac.MODES)
def test_non_finite_s_t_and_r0_raise_value_errors_naming_them(mode, bad):
    """A NaN r0 (or s, t) is refused by every function the rig calls, before any point moves."""
    points = dirac.belt_points(2, 0.05, R0, radial=3, across=2)
    for message, call in [
        ("inner radius.*nan|inner radius.*inf", lambda: dirac.belt_points(2, 0.05, bad)),
        ("half width", lambda: dirac.belt_points(2, bad, R0)),
        ("inner radius", lambda: dirac.deform(points, mode, 0.5, 0.5, bad)),
        ("inner radius", lambda: dirac.inner_rotation(mode, 0.5, 0.5, bad)),
        ("t must", lambda: dirac.deform(points, mode, 0.5, bad, R0)),
        ("NaN or infinite", lambda: dirac.deform(points + [0, 0, bad], mode, 0.5, 0.5, R0)),
    ]:
        with pytest.raises(ValueError, match=message):
            call()
    if mode != "spin":  # the spin derives s from t
        with pytest.raises(ValueError, match="s must"):
            dirac.deform(points, mode, bad, 0.5, R0)


def test_the_largest_grid_is_allowed():
    points = dirac.belt_points(1, 0.05, R0, radial=dirac.MAX_RADIAL, across=dirac.MAX_ACROSS)
    assert points.shape == (1, dirac.MAX_RADIAL, dirac.MAX_ACROSS, 3)
    np.testing.assert_allclose(np.linalg.norm(points[0, [0, -1]], axis=-1), [[R0] * 32, [1.0] * 32])


def test_the_slab_is_the_strip_thickened_along_its_normal_ends_on_the_spheres():
    """The belts as thin solids (two-coloured in the add-on): top and bottom surfaces either side
    of the paper's strip, along n = d x e (j for the single belt along k, across i)."""
    slab = dirac.slab_points(8, 0.05, 0.006, R0, radial=9, across=3)
    middle = dirac.belt_points(8, 0.05, R0, radial=9, across=3)
    assert slab.shape == (2, 8, 9, 3, 3)
    np.testing.assert_allclose(np.linalg.norm(slab[:, :, 0], axis=-1), R0)
    np.testing.assert_allclose(np.linalg.norm(slab[:, :, -1], axis=-1), 1.0)
    normals = dirac.belt_normals(8)
    np.testing.assert_allclose(
        np.einsum("sbrak,bk->sbra", slab - middle, normals)[:, :, 1:],
        np.array([0.006, -0.006])[:, None, None, None] * np.ones((2, 8, 8, 3)),
        atol=1e-12,
    )
    np.testing.assert_allclose(dirac.belt_normals(1), [[0.0, 1.0, 0.0]], atol=1e-15)
    with pytest.raises(ValueError, match="half thickness"):
        dirac.slab_points(8, 0.05, 0.0, R0)
    with pytest.raises(ValueError, match="offset"):
        dirac.slab_points(8, 0.05, R0, R0)
