"""Global deformations of the hollow ball (section 3, eq. 8-11; appendix eq. 32)."""

import math

import numpy as np
import pytest

from qd_addon.core import belt_trick_deformation, unfurling_deformation
from qd_addon.core.deformations import lipschitz_bound, lipschitz_constant, shell_angle

R0 = 0.25


def sphere_points(radius, n=200, seed=3):
    x = np.random.default_rng(seed).normal(size=(n, 3))
    return radius * x / np.linalg.norm(x, axis=1, keepdims=True)


def ball_points(n=3000, seed=5):
    rng = np.random.default_rng(seed)
    directions = sphere_points(1.0, n, seed)
    return directions * rng.uniform(R0, 1.0, size=(n, 1))


def belt_twist(deform, samples=401, h=1e-7):
    """Total turn of the belt ([-rho, rho], 0, [r0, 1]) about its spine, from the fixed end in.

    The spine stays on the k axis for these deformations; the twist is the unwrapped angle
    of the deformed cross-section direction (the image of i at the spine) in the i-j plane.
    """
    z = np.linspace(1.0, R0, samples)
    spine = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
    across = deform(spine + [h, 0, 0]) - deform(spine - [h, 0, 0])
    np.testing.assert_allclose(deform(spine), spine, atol=1e-12)
    angles = np.unwrap(np.arctan2(across[:, 1], across[:, 0]))
    return angles[-1] - angles[0]


def test_shell_angle_eq8():
    x = np.array([[0, 0, 1.0], [0, R0, 0], [0.5 * (1 + R0), 0, 0], [0, 0, 0.1], [2.0, 0, 0]])
    np.testing.assert_allclose(shell_angle(x, R0), [0, 2 * math.pi, math.pi, 2 * math.pi, 0])


def test_belt_trick_matches_rotation_about_u_of_t(mathutils):
    """B_t(x) = R(e^{theta(x) u(t)/2}) x with u(t) = (sin pi t, 0, cos pi t) (eq. 9-10)."""
    x = ball_points(20)
    for t in (0.0, 0.3, 0.5, 1.0):
        axis = mathutils.Vector((math.sin(math.pi * t), 0, math.cos(math.pi * t)))
        for point, moved in zip(x, belt_trick_deformation(x, t, R0)):
            rotation = mathutils.Quaternion(axis, float(shell_angle(point, R0)))
            np.testing.assert_allclose(moved, tuple(rotation @ mathutils.Vector(point)), atol=1e-6)


@pytest.mark.parametrize("t", np.linspace(0, 1, 11))
def test_inner_and_outer_spheres_stay_put(t):
    for radius in (R0, 1.0):
        x = sphere_points(radius)
        np.testing.assert_allclose(belt_trick_deformation(x, t, R0), x, atol=1e-12)
        for s in (-1.0, 1.0):
            np.testing.assert_allclose(unfurling_deformation(x, s, t, R0), x, atol=1e-12)


def test_belt_trick_turns_a_full_twist_into_the_opposite_one():
    assert belt_twist(lambda x: belt_trick_deformation(x, 0.0, R0)) == pytest.approx(2 * math.pi, abs=1e-6)
    assert belt_twist(lambda x: belt_trick_deformation(x, 1.0, R0)) == pytest.approx(-2 * math.pi, abs=1e-6)


def test_unfurling_takes_720_degrees_to_an_untwisted_belt():
    x = ball_points(500)
    np.testing.assert_allclose(unfurling_deformation(x, -1.0, 0.0, R0), x, atol=1e-12)
    assert belt_twist(lambda p: unfurling_deformation(p, 1.0, 0.0, R0)) == pytest.approx(4 * math.pi, abs=1e-6)
    np.testing.assert_allclose(unfurling_deformation(x, 1.0, 1.0, R0), x, atol=1e-12)


def test_unfurling_at_t0_turns_the_inner_sphere_by_one_plus_s_full_turns():
    """Section 3.2: as s goes -1 -> 1 at t = 0 the inner sphere turns 720 degrees about k."""
    x = sphere_points(R0, 50)
    for s in (-0.5, 0.0, 0.25):
        angle = (1 + s) * 2 * math.pi
        c, n = math.cos(angle), math.sin(angle)
        expected = np.stack([c * x[:, 0] - n * x[:, 1], n * x[:, 0] + c * x[:, 1], x[:, 2]], axis=1)
        np.testing.assert_allclose(unfurling_deformation(x, s, 0.0, R0), expected, atol=1e-12)


def test_appendix_b10_winds_the_radius_twice_around_the_origin():
    """Eq. 25-26: B_{1,0} takes [r0, 1]i to x (cos 2 theta(x), sin 2 theta(x))."""
    radius = np.linspace(R0, 1.0, 101)
    x = np.stack([radius, np.zeros_like(radius), np.zeros_like(radius)], axis=1)
    moved = unfurling_deformation(x, 1.0, 0.0, R0)
    theta = 2 * math.pi * (1 - radius) / (1 - R0)
    np.testing.assert_allclose(
        moved[:, :2], np.stack([radius * np.cos(2 * theta), radius * np.sin(2 * theta)], 1), atol=1e-12
    )


def largest_dilation(deform, x, h=1e-6):
    """The largest singular value of the Jacobian, by central differences, over points x."""
    columns = [(deform(x + h * e) - deform(x - h * e)) / (2 * h) for e in np.eye(3)]
    return np.linalg.svd(np.stack(columns, axis=-1), compute_uv=False)[:, 0].max()


@pytest.mark.parametrize("r0", [0.25, 0.5])
def test_the_lipschitz_constant_bounds_the_dilation_of_every_deformation(r0):
    x = ball_points(2000) * 0.999
    x = x[(np.linalg.norm(x, axis=1) > r0 * 1.001)]
    bound = lipschitz_constant(r0)
    unfurling = max(
        largest_dilation(lambda p, s=s, t=t: unfurling_deformation(p, s, t, r0), x)
        for s in np.linspace(-1, 1, 5)
        for t in np.linspace(0, 1, 5)
    )
    trick = max(largest_dilation(lambda p, t=t: belt_trick_deformation(p, t, r0), x) for t in np.linspace(0, 1, 5))
    at_b10 = largest_dilation(lambda p: unfurling_deformation(p, 1.0, 0.0, r0), x)
    assert unfurling <= bound and trick <= bound
    assert at_b10 == pytest.approx(unfurling)  # B_{1,0} dilates most (appendix)
    assert at_b10 > 0.9 * bound  # and the bound is close to tight there


@pytest.mark.parametrize("r0", [0.25, 0.5, 0.75])
def test_eq32_falls_short_of_the_largest_stretch_near_the_outer_sphere(r0):
    """Eq. 32 measures the radius's stretch; B_{1,0} stretches more across, at |x| -> 1 in the
    i-j plane, where the Jacobian is the shear I + a n^T with |a| = 4 pi/(1 - r0)."""
    x = np.array([[0.99999, 0.0, 0.0], [0.0, 0.99999, 0.0], [0.70710, 0.70710, 0.0]])
    measured = largest_dilation(lambda p: unfurling_deformation(p, 1.0, 0.0, r0), x, h=1e-7)
    assert lipschitz_bound(r0) < measured <= lipschitz_constant(r0) * (1 + 1e-6)
    assert measured == pytest.approx(lipschitz_constant(r0), rel=2e-5)


@pytest.mark.parametrize("r0", [0, 1, -0.5, 1.5, float("nan"), "half"])
def test_bad_inner_radius_raises(r0):
    with pytest.raises(ValueError, match="inner radius"):
        belt_trick_deformation([[0, 0, 0.5]], 0.0, r0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_parameters_raise_naming_them(bad):
    calls = [
        ("t must be finite", lambda: belt_trick_deformation([[0, 0, 0.5]], bad, R0)),
        ("s must be finite", lambda: unfurling_deformation([[0, 0, 0.5]], bad, 0.0, R0)),
        ("t must be finite", lambda: unfurling_deformation([[0, 0, 0.5]], 0.3, [0.1, bad], R0)),
        ("NaN or infinite", lambda: unfurling_deformation([[0, bad, 0.5]], 0.0, 0.0, R0)),
        ("inner radius", lambda: unfurling_deformation([[0, 0, 0.5]], 0.0, 0.0, bad)),
        ("inner radius", lambda: lipschitz_constant(bad)),
        ("inner radius", lambda: shell_angle([0, 0, 0.5], bad)),
    ]
    for message, call in calls:
        with pytest.raises(ValueError, match=message):
            call()
