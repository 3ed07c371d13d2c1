"""Sphere tracing the deformed belt (appendix, eq. 21-32): distance bounds, the inverse
deformation, the Lipschitz bound of eq. 32, the camera, a small render and bad input."""

import re

import numpy as np
import pytest

from qd_addon.core import belt_trick_deformation, unfurling_deformation
from qd_addon.core import sphere_tracing as st
from qd_addon.core.deformations import lipschitz_bound, lipschitz_constant

R0 = 0.25
STATES = [(1.0, 0.0), (1.0, 0.5), (0.3, 0.0), (-0.4, 0.8), (1.0, 1.0), (-1.0, 0.0)]
BELTS = [st.DeformedBelt(s, t, R0) for s, t in STATES] + [st.DeformedBelt(0.0, t, R0, "belt_trick") for t in (0.0, 0.5)]


def ball_points(rng, n, radius=1.0):
    v = rng.normal(size=(n, 3))
    return radius * v / np.linalg.norm(v, axis=1, keepdims=True) * rng.random((n, 1)) ** (1 / 3)


def point_pairs(rng, n, radius=1.0):
    """Pairs in the ball at separations from 1e-6 to 1."""
    a = ball_points(rng, n, radius)
    offset = rng.normal(size=a.shape)
    offset *= 10.0 ** rng.uniform(-6, 0, (n, 1)) / np.linalg.norm(offset, axis=1, keepdims=True)
    return a, a + offset


def in_belt(p, belt):
    radius = np.linalg.norm(p, axis=-1)
    return (
        (np.abs(p[:, 0]) <= belt.rho)
        & (np.abs(p[:, 1]) <= belt.thickness / 2)
        & (p[:, 2] >= 0)
        & (radius >= belt.r0)
        & (radius <= 1.0)
    )


def test_undeformed_sdf_is_a_distance_bound(rng):
    belt = BELTS[0]
    a, b = point_pairs(rng, 50_000, radius=1.3)
    ratio = np.abs(belt.undeformed_sdf(a) - belt.undeformed_sdf(b)) / np.linalg.norm(a - b, axis=1)
    assert ratio.max() <= 1.0 + 1e-9


def test_undeformed_sdf_is_negative_exactly_inside_the_belt(rng):
    belt = BELTS[0]
    near_belt = np.array([belt.rho, belt.thickness / 2, 1.0]) * rng.uniform(-1.3, 1.3, (50_000, 3))
    points = np.concatenate([near_belt, ball_points(rng, 20_000, radius=1.2)])
    np.testing.assert_array_equal(belt.undeformed_sdf(points) < 0, in_belt(points, belt))
    assert in_belt(near_belt, belt).mean() > 0.1  # both signs well sampled
    inside, outside = [[0, 0, 0.6], [0.9 * belt.rho, 0, 0.5]], [[0, 0, 0.1], [0, 0.02, 0.5], [0, 0, 1.01], [0, 0, -0.5]]
    assert np.all(belt.undeformed_sdf(np.array(inside)) < 0) and np.all(belt.undeformed_sdf(np.array(outside)) > 0)


@pytest.mark.parametrize("belt", BELTS, ids=lambda b: f"{b.family}-{b.s}-{b.t}")
def test_undeform_inverts_deform(rng, belt):
    x = ball_points(rng, 5000, radius=1.2)
    np.testing.assert_allclose(belt.undeform(belt.deform(x)), x, atol=1e-12)
    np.testing.assert_allclose(belt.deform(belt.undeform(x)), x, atol=1e-12)
    reference = (
        unfurling_deformation(x, belt.s, belt.t, R0)
        if belt.family == "unfurling"
        else belt_trick_deformation(x, belt.t, R0)
    )
    np.testing.assert_array_equal(belt.deform(x), reference)


def stretched_pairs(rng, n, r0):
    """Pairs where B_{1,0} and its inverse stretch most: just inside the outer sphere in the
    i-j plane (|a| = 4 pi/(1 - r0) there), a step mostly radial, n + c a/|a| with |c| about
    the 1/|a| of the shear's singular vectors, 1e-7 to 1e-4 long."""
    azimuth, radius = rng.uniform(0, 2 * np.pi, n), 1.0 - 10.0 ** rng.uniform(-4, -1.5, n)
    normal = np.stack([np.cos(azimuth), np.sin(azimuth), 1e-3 * rng.normal(size=n)], axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    tangent = np.cross([0.0, 0.0, 1.0], normal)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    slope = rng.uniform(-2, 2, (n, 1)) * (1 - r0) / (4 * np.pi)
    step = normal + slope * tangent
    step *= 10.0 ** rng.uniform(-7, -4, (n, 1)) / np.linalg.norm(step, axis=1, keepdims=True)
    a = radius[:, None] * normal - step
    return a, a + step * rng.choice([-1.0, 1.0], (n, 1))


@pytest.mark.parametrize("belt", BELTS, ids=lambda b: f"{b.family}-{b.s}-{b.t}")
def test_deformed_sdf_and_inverse_deformation_keep_the_lipschitz_constant_where_it_is_reached(rng, belt):
    """Random pairs in the ball and pairs where the stretch is largest: at most
    lipschitz_constant; for B_{1,0} these pairs come closer to it than eq. 32 (they would fail it)."""
    pairs = [point_pairs(rng, 20_000), stretched_pairs(rng, 20_000, R0)]
    a, b = (np.concatenate(points) for points in zip(*pairs))
    distance = np.linalg.norm(a - b, axis=1)
    sdf_ratio = np.abs(belt.sdf(a) - belt.sdf(b)) / distance
    inverse_ratio = np.linalg.norm(belt.undeform(a) - belt.undeform(b), axis=1) / distance
    assert sdf_ratio.max() <= lipschitz_constant(R0)
    assert inverse_ratio.max() <= lipschitz_constant(R0) * (1 + 1e-9)
    if (belt.family, belt.s, belt.t) == ("unfurling", 1.0, 0.0):
        assert inverse_ratio.max() > lipschitz_bound(R0)


@pytest.mark.parametrize("r0", [0.1, 0.25, 0.6])
def test_eq32_falls_just_short_of_the_largest_dilation_of_b10(r0):
    """Eq. 30-32 stretch the radial segment; the shear's singular value is (a + sqrt(a^2+4))/2."""
    belt = st.DeformedBelt(1.0, 0.0, r0)
    x, h = np.array([1.0 - 1e-6, 0.0, 0.0]), 1e-8
    jacobian = np.stack([belt.undeform(x + e) - belt.undeform(x - e) for e in h * np.eye(3)], axis=1) / (2 * h)
    largest = np.linalg.svd(jacobian, compute_uv=False)[0]
    assert largest == pytest.approx(lipschitz_constant(r0), rel=1e-5)
    a = 4 * np.pi / (1 - r0)
    assert lipschitz_constant(r0) - lipschitz_bound(r0) == pytest.approx(1 / (2 * a), rel=0.01)


@pytest.mark.parametrize("s, t", [(1.0, 0.0), (1.0, 0.5), (0.3, 0.0), (0.0, 0.7)])
def test_the_bound_holds_along_the_traced_rays(s, t):
    ratio = st.lipschitz_ratio(s, t, R0, width=40, height=30, pairs=16)
    assert 0.0 < ratio <= 1.0


def test_camera_conventions():
    camera = st.Camera(position=(0.0, 0.0, 3.0), fov_y=60.0)
    right, up, forward = camera.basis()
    np.testing.assert_allclose([right, up, forward], [[1, 0, 0], [0, 1, 0], [0, 0, -1]], atol=1e-15)
    rays = camera.rays(5, 3)
    assert rays.shape == (3, 5, 3)
    np.testing.assert_allclose(rays[1, 2], forward, atol=1e-15)
    assert rays[0, 2, 1] > 0 and rays[1, 0, 0] < 0  # row 0 is the top, column 0 the left
    half_pixel = np.tan(np.radians(30.0)) * (1 - 1 / 3)
    assert np.degrees(np.arctan2(rays[0, 2, 1], -rays[0, 2, 2])) == pytest.approx(np.degrees(np.arctan(half_pixel)))
    matrix = st.Camera().matrix_world()
    np.testing.assert_allclose(matrix[:3, :3] @ matrix[:3, :3].T, np.eye(3), atol=1e-15)
    assert np.linalg.det(matrix[:3, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(-matrix[:3, 2], st.Camera().basis()[2])


def test_a_small_render_hits_the_belt_on_both_sides():
    rgb, hit = st.render(1.0, 0.5, R0, 64, 48)
    assert rgb.shape == (48, 64, 3) and hit.shape == (48, 64)
    assert 0 < hit.sum() < hit.size
    np.testing.assert_array_equal(rgb[~hit], np.broadcast_to(st.BACKGROUND, rgb[~hit].shape))
    assert rgb.min() >= 0 and rgb.max() <= 1
    blue = rgb[hit][:, 2] > rgb[hit][:, 0]
    assert blue.any() and not blue.all()  # the +j side is orange, the -j side blue


def test_the_identity_states_render_the_undeformed_belt():
    """B_{-1,0} and B_{1,1} leave the belt unchanged (eq. 11, consistent form)."""
    _, unchanged = st.render(-1.0, 0.0, R0, 48, 36)
    _, unfurled = st.render(1.0, 1.0, R0, 48, 36)
    np.testing.assert_array_equal(unchanged, unfurled)
    assert unchanged.any()


BAD = [
    (dict(r0=1.0), "1.0"),
    (dict(r0=0), "0"),
    (dict(r0=-0.5), "-0.5"),
    (dict(s=1.5), "1.5"),
    (dict(s=-2), "-2"),
    (dict(t=-0.1), "-0.1"),
    (dict(t=1.01), "1.01"),
    (dict(s=float("nan")), "nan"),
    (dict(width=0), "0"),
    (dict(height=-3), "-3"),
    (dict(width=2.5), "2.5"),
    (dict(family="twist"), "'twist'"),
    (dict(rho=0.3), "0.3"),
    (dict(thickness=0.0), "0.0"),
    (dict(r0=float("nan")), "nan"),
    (dict(t=float("inf")), "inf"),
    (dict(rho=float("nan")), "nan"),
    (dict(thickness=float("inf")), "inf"),
    (dict(width=4000, height=3000), "4000x3000"),
]


@pytest.mark.parametrize("change, named", BAD, ids=[next(iter(c)) + "=" + n for c, n in BAD])
def test_bad_input_raises_a_value_error_naming_the_value(change, named):
    arguments = dict(s=1.0, t=0.5, r0=R0, width=8, height=6) | change
    with pytest.raises(ValueError, match=rf"got {re.escape(named)}$"):
        st.render(**arguments)


@pytest.mark.parametrize(
    "change",
    [
        dict(fov_y=0.0),
        dict(fov_y=180),
        dict(up=(0, 0, 0)),
        dict(position=(0, 0, 0)),
        dict(position=(0, 3, 0)),
        dict(target=(1, 2)),
    ],
)
def test_bad_cameras_raise_value_errors(change):
    with pytest.raises(ValueError, match="camera|fov_y"):
        st.Camera(**change)


@pytest.mark.parametrize(
    "change, named",
    [
        (dict(lipschitz=0.0), "lipschitz"),
        (dict(lipschitz=float("nan")), "lipschitz"),
        (dict(epsilon=-1.0), "epsilon"),
        (dict(max_steps=0), "max_steps"),
        (dict(max_steps=2.5), "max_steps"),
        (dict(radius=float("inf")), "radius"),
        (dict(origin=(0.0, float("nan"), 3.0)), "origin"),
    ],
)
def test_bad_tracing_arguments_raise_naming_them(change, named):
    arguments = (
        dict(
            sdf=BELTS[0].sdf,
            origin=(0.0, 0.0, 3.0),
            directions=np.array([[0.0, 0.0, -1.0]]),
            lipschitz=BELTS[0].lipschitz,
        )
        | change
    )
    with pytest.raises(ValueError, match=named):
        st.sphere_trace(**arguments)
