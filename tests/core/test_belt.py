"""The belt (section 4.2, eq. 13-14, figures 7-8) against quadrature, mathutils and the paper."""

import numpy as np
import pytest

from qd_addon.core import belt, belt_vertices, quat

PI = np.pi


def simpson_spine(w, s_values, intervals=4000):
    """An independent reference for eq. 14: composite Simpson over t(sigma) = R(e^{sigma w}) k."""
    points = []
    for s in s_values:
        sigma = np.linspace(0.0, s, intervals + 1)
        tangent = quat.rotate(quat.exp(sigma[:, None] * np.asarray(w)), np.tile([0.0, 0, 1], (sigma.size, 1)))
        weights = np.ones(intervals + 1)
        weights[1:-1:2], weights[2:-1:2] = 4, 2
        points.append((s / intervals / 3) * weights @ tangent)
    return np.array(points)


STATES = {
    "1": [0, 0, 0],
    "i": [PI / 2, 0, 0],
    "j": [0, PI / 2, 0],
    "k": [0, 0, PI / 2],
    "i^2": [PI, 0, 0],
    "k^2": [0, 0, PI],
    "tiny": [1e-7, -2e-7, 5e-8],
    "small": [3e-5, 1e-5, 0.0],
    "generic": [0.3, -1.2, 2.0],
}


@pytest.mark.parametrize("name", STATES)
def test_exact_spine_matches_quadrature_at_any_sample_count(name):
    w = np.array(STATES[name], dtype=float)
    for samples in (2, 7, 256):
        s = belt.sample_parameters(samples)
        picks = np.unique(np.linspace(0, samples - 1, 5).astype(int))
        np.testing.assert_allclose(belt.spine(w, samples)[picks], simpson_spine(w, s[picks]), atol=1e-12)


def test_paper_tag_positions_section_4_2():
    """State i: tag under the fixed end at (0, -2/pi, 0); j: to the right at (2/pi, 0, 0);
    i^2: back at the fixed end; k: straight, with the tag at (0, 0, 1)."""
    tip = {name: belt.tag_pose(STATES[name])[0] for name in ("i", "j", "i^2", "k", "k^2")}
    np.testing.assert_allclose(tip["i"], [0, -2 / PI, 0], atol=1e-15)
    np.testing.assert_allclose(tip["j"], [2 / PI, 0, 0], atol=1e-15)
    np.testing.assert_allclose(tip["i^2"], [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(tip["k"], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(tip["k^2"], [0, 0, 1], atol=1e-15)


def test_tag_pose_rotation_is_R_of_q(mathutils):
    w = np.array(STATES["generic"])
    _, matrix = belt.tag_pose(w)
    reference = mathutils.Quaternion(quat.exp(w)).to_matrix()
    np.testing.assert_allclose(matrix, np.array(reference), atol=3e-7)


def test_frames_are_the_rotated_fixed_frame_fig8(mathutils):
    w = np.array(STATES["generic"])
    t, b, n = belt.frames(w, samples=9)
    for s, tk, bk, nk in zip(belt.sample_parameters(9), t, b, n):
        rotation = mathutils.Quaternion(quat.exp(s * w))
        np.testing.assert_allclose(tk, tuple(rotation @ mathutils.Vector((0, 0, 1))), atol=1e-6)
        np.testing.assert_allclose(bk, tuple(rotation @ mathutils.Vector((1, 0, 0))), atol=1e-6)
        np.testing.assert_allclose(nk, tuple(rotation @ mathutils.Vector((0, 1, 0))), atol=1e-6)


def test_belt_vertices_layout_and_width():
    w = np.array(STATES["generic"])
    vertices = belt_vertices(w, samples=64, half_width=0.05, length=2.0)
    assert vertices.dtype == np.float32 and vertices.shape == (128, 3)
    x = belt.spine(w, samples=64, length=2.0)
    _, b, _ = belt.frames(w, samples=64)
    np.testing.assert_allclose(vertices[0::2], x + 0.05 * b, atol=2e-7)
    np.testing.assert_allclose(vertices[1::2], x - 0.05 * b, atol=2e-7)
    np.testing.assert_allclose(np.linalg.norm(vertices[0::2] - vertices[1::2], axis=1), 0.1, atol=1e-6)


def test_fixed_end_is_centred_at_origin_with_binormal_i():
    for w in STATES.values():
        vertices = belt_vertices(w, samples=16, half_width=0.06)
        np.testing.assert_allclose(vertices[:2], [[0.06, 0, 0], [-0.06, 0, 0]], atol=1e-8)


def test_belt_is_inextensible():
    """The frame is only rotated, so the spine keeps its length (section 4.2)."""
    w = np.array(STATES["generic"])
    x = belt.spine(w, samples=4097, length=1.5)
    assert np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)) == pytest.approx(1.5, abs=1e-7)


def test_full_twist_of_k_squared():
    """k^2: a straight belt whose binormal turns through 360 degrees about k."""
    _, b, _ = belt.frames(STATES["k^2"], samples=257)
    turned = np.unwrap(np.arctan2(b[:, 1], b[:, 0]))
    assert turned[-1] - turned[0] == pytest.approx(2 * PI, abs=1e-12)


def test_out_buffer_is_filled_in_place():
    out = np.empty((32, 3), dtype=np.float32)
    result = belt_vertices(STATES["generic"], samples=16, out=out)
    assert result is out
    np.testing.assert_array_equal(out, belt_vertices(STATES["generic"], samples=16))
    with pytest.raises(ValueError, match="out must be"):
        belt_vertices(STATES["generic"], samples=16, out=np.empty((32, 3)))


def test_euler_method_is_the_papers_left_sum():
    """Section 5.1: x_{k+1} = x_k + t(s_k) ds; first order, so doubling samples halves the error."""
    w = np.array(STATES["generic"])
    samples = 33
    s = belt.sample_parameters(samples)
    tangents = quat.rotate(quat.exp(s[:, None] * w), np.tile([0.0, 0, 1], (samples, 1)))
    reference = np.vstack([[0, 0, 0], np.cumsum(tangents[:-1], axis=0) / (samples - 1)])
    np.testing.assert_allclose(belt.spine(w, samples, method="euler"), reference, atol=1e-15)
    errors = [np.linalg.norm(belt.spine(w, n, method="euler")[-1] - belt.spine(w, n)[-1]) for n in (256, 511)]
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.02)
    assert 1e-4 < errors[0] < 1e-2


SIZE_CORNERS = [
    (belt.MIN_SIZE, belt.MIN_SIZE, belt.MIN_SIZE),
    (belt.MAX_SIZE, belt.MAX_SIZE, belt.MAX_SIZE),
    (belt.MIN_SIZE, belt.MAX_SIZE, belt.MIN_SIZE),
    (belt.MAX_SIZE, belt.MIN_SIZE, belt.MAX_SIZE),
]


@pytest.mark.parametrize("length, half_width, thickness", SIZE_CORNERS)
def test_the_corners_of_the_size_range_keep_the_stated_error(length, half_width, thickness):
    """From a micron to 1000 km: still within 3e-7 (length + |offset|) of the exact surface,
    5e-7 where the offset is wider than the belt is long."""
    offset = np.hypot(half_width, thickness / 2)
    bound = (3e-7 if offset <= length else 5e-7) * (length + offset)
    for w in ([0, 0, 0], [1e-13, 0, 0], [0, 1e-7, 0], [0.3, -1.2, 2.0], [0, 0, PI]):
        ribbon = belt.ribbon_vertices(w, 257, half_width, thickness, length)
        assert np.all(np.isfinite(ribbon))
        assert np.abs(ribbon - exact_ribbon(w, 257, half_width, thickness, length)).max() <= bound
    w = [0.3, -1.2, 2.0]
    edges, x, (_, b, _) = belt_vertices(w, 65, half_width, length), belt.spine(w, 65, length), belt.frames(w, 65)
    assert np.abs(edges - np.stack([x + half_width * b, x - half_width * b], axis=1).reshape(-1, 3)).max() <= bound


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"samples": 0}, "samples"),
        ({"samples": -3}, "samples"),
        ({"samples": 1}, "samples"),
        ({"samples": 2.5}, "samples"),
        ({"samples": True}, "samples"),
        ({"samples": belt.MAX_SAMPLES + 1}, "samples.*65537$"),
        ({"half_width": 0}, "half_width"),
        ({"half_width": -0.1}, "half_width"),
        ({"half_width": 1e300}, "half_width.*1e\\+300$"),
        ({"half_width": 3e38}, "half_width.*3e\\+38$"),
        ({"half_width": np.nextafter(belt.MAX_SIZE, np.inf)}, "half_width"),
        ({"length": np.nextafter(belt.MIN_SIZE, 0)}, "length"),
        ({"length": np.inf}, "length.*inf$"),
        ({"length": np.nan}, "length"),
        ({"method": "rk4"}, "rk4"),
    ],
)
def test_bad_arguments_raise_naming_the_value(kwargs, message):
    with pytest.raises(ValueError, match=message):
        belt_vertices([0, 0, 1], **kwargs)


@pytest.mark.parametrize("w", [[np.nan, 0, 0], [0, 0, 3.2], [1, 2]])
def test_bad_states_raise(w):
    with pytest.raises(ValueError, match="belt state"):
        belt_vertices(w)


def test_ribbon_is_the_belt_offset_along_the_normal():
    w = np.array(STATES["generic"])
    ribbon = belt.ribbon_vertices(w, samples=32, half_width=0.05, thickness=0.01)
    assert ribbon.shape == (128, 3) and ribbon.dtype == np.float32
    surface = belt_vertices(w, samples=32, half_width=0.05)
    _, _, n = belt.frames(w, samples=32)
    for corner, (edge, side) in enumerate(((0, 1), (1, 1), (0, -1), (1, -1))):
        np.testing.assert_allclose(ribbon[corner::4], surface[edge::2] + side * 0.005 * n, atol=2e-7)
    for thickness in (0, np.nan, 2e6):
        with pytest.raises(ValueError, match="thickness"):
            belt.ribbon_vertices(w, thickness=thickness)


def exact_ribbon(w, samples, half_width, thickness, length, method="exact"):
    """The ribbon's corners from the double-precision spine and frames (eq. 14, figure 8)."""
    x, (_, b, n) = belt.spine(w, samples, length, method), belt.frames(w, samples)
    corners = [x + sb * half_width * b + sn * 0.5 * thickness * n for sn in (1, -1) for sb in (1, -1)]
    return np.stack(corners, axis=1).reshape(-1, 3)


@pytest.mark.parametrize("method", ["exact", "euler"])
@pytest.mark.parametrize("length", [0.5, 1.0, 12.0])
@pytest.mark.parametrize("samples", [2, 256, 4097])
def test_float32_ribbon_is_within_its_stated_error_of_the_exact_surface(samples, length, method):
    """Single-precision arithmetic, at most 3e-7 (length + |offset|) off, from the straight belt
    through angles near the straight cut-off to the full turn (the Euler sum: off its own spine)."""
    rng = np.random.default_rng(samples)
    directions = rng.normal(size=(24, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    half_angles = [0.0, 1e-13, 1e-11, 1e-7, 1e-4, 0.01, 0.5, 1.0, 2.0, 3.0, PI, PI]
    half_width, thickness = 0.06, 0.006
    bound = 3e-7 * (length + np.hypot(half_width, thickness / 2))
    for direction, half_angle in zip(directions, half_angles * 2):
        w = half_angle * direction
        ribbon = belt.ribbon_vertices(w, samples, half_width, thickness, length, method)
        error = np.abs(ribbon - exact_ribbon(w, samples, half_width, thickness, length, method)).max()
        assert error <= bound, f"w = {w.tolist()}: off by {error:.2e}"


def test_as_belt_state_repairs_stored_geodesics():
    np.testing.assert_array_equal(belt.as_belt_state([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3])
    pi32 = float(np.float32(PI))
    repaired = belt.as_belt_state([0, pi32, 0])
    assert np.linalg.norm(repaired) <= PI and repaired[1] == pytest.approx(PI, abs=1e-14)
    np.testing.assert_allclose(belt.as_belt_state([0, 0, 4.0]), [0, 0, 4.0 - 2 * PI], atol=1e-14)
    np.testing.assert_allclose(quat.exp(belt.as_belt_state([1.0, 2.0, 3.0])), quat.exp([1.0, 2.0, 3.0]), atol=1e-15)


def test_free_ends_are_the_spines_ends_by_quadrature_for_many_states_at_once():
    """x(1) of eq. 14 for every state of a batch, including the straight belt, tiny angles
    (the series branch) and the full turn, against Simpson quadrature of the tangent."""
    states = np.array(list(STATES.values()), dtype=float)
    expected = np.array([simpson_spine(w, [1.0])[0] for w in states])
    np.testing.assert_allclose(belt.free_ends(states), expected, atol=1e-12)
    np.testing.assert_allclose(belt.free_ends(states[-1], length=2.0), 2.0 * expected[-1:], atol=1e-12)
    with pytest.raises(ValueError, match="pi"):
        belt.free_ends([[4.0, 0.0, 0.0]])


def test_every_spine_of_every_state_lies_within_the_reach():
    """Spines by Simpson quadrature (eq. 14) of random states filling the ball |w| <= pi, the full
    twists |w| = pi among them, every point inside the reach's solid of revolution about k; and
    the reach is not loose: every level holds a spine point within 0.15 of its radius."""
    edges, radii = belt.reach()
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    lengths = PI * np.concatenate([rng.random(300) ** (1 / 3), np.ones(100)])
    s_values = np.linspace(0.0, 1.0, 21)
    points = np.concatenate([simpson_spine(w, s_values, intervals=200) for w in directions * lengths[:, None]])
    level = np.searchsorted(edges, points[:, 2], side="right") - 1
    assert 0 <= level.min() and level.max() < len(radii)
    radius = np.hypot(points[:, 0], points[:, 1])
    assert np.all(radius <= radii[level])
    for n in range(len(radii)):
        assert radii[n] - radius[level == n].max() < 0.15, n
    assert edges[0] < -0.2 and edges[-1] > 1.0
