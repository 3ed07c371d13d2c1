"""Quaternion algebra (section 2, eq. 1-7) against mathutils and closed forms."""

import math

import numpy as np
import pytest

from qd_addon.core import quat

BASIS = {
    "1": np.array([1.0, 0, 0, 0]),
    "i": np.array([0, 1.0, 0, 0]),
    "j": np.array([0, 0, 1.0, 0]),
    "k": np.array([0, 0, 0, 1.0]),
}


def random_unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_hamilton_rules_eq1():
    i, j, k, one = BASIS["i"], BASIS["j"], BASIS["k"], BASIS["1"]
    for square in (quat.mul(i, i), quat.mul(j, j), quat.mul(k, k), quat.mul(quat.mul(i, j), k)):
        np.testing.assert_array_equal(square, -one)


@pytest.mark.parametrize(
    "a, b, product, sign",
    [
        ("i", "j", "k", 1),
        ("j", "k", "i", 1),
        ("k", "i", "j", 1),
        ("j", "i", "k", -1),
        ("k", "j", "i", -1),
        ("i", "k", "j", -1),
    ],
)
def test_products_of_imaginaries_eq2(a, b, product, sign):
    np.testing.assert_array_equal(quat.mul(BASIS[a], BASIS[b]), sign * BASIS[product])


def test_mul_matches_mathutils(rng, mathutils):
    p, q = random_unit_quaternions(rng, 50), random_unit_quaternions(rng, 50)
    ours = quat.mul(p, q)
    for a, b, c in zip(p, q, ours):
        reference = mathutils.Quaternion(a) @ mathutils.Quaternion(b)
        np.testing.assert_allclose(c, tuple(reference), atol=3e-7)


def test_mul_broadcasts_over_leading_axes(rng):
    p = random_unit_quaternions(rng, 6).reshape(2, 3, 4)
    q = random_unit_quaternions(rng, 1)[0]
    out = quat.mul(p, q)
    assert out.shape == (2, 3, 4)
    np.testing.assert_allclose(out[1, 2], quat.mul(p[1, 2], q))


def test_conjugate_is_inverse_eq6_and_norm_eq5(rng):
    q = random_unit_quaternions(rng, 20)
    np.testing.assert_allclose(quat.mul(q, quat.conj(q)), np.tile(BASIS["1"], (20, 1)), atol=1e-15)
    np.testing.assert_allclose(quat.norm(3.0 * q), 3.0)
    np.testing.assert_allclose(quat.norm(quat.normalize(5.0 * q)), 1.0, atol=1e-15)


def test_rotate_and_matrix_eq7_match_mathutils(rng, mathutils):
    q = random_unit_quaternions(rng, 30)
    v = rng.normal(size=(30, 3))
    rotated = quat.rotate(q, v)
    matrices = quat.to_matrix(q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", matrices, v), rotated, atol=1e-14)
    for qn, vn, rn, mn in zip(q, v, rotated, matrices):
        reference = mathutils.Quaternion(qn)
        np.testing.assert_allclose(rn, tuple(reference @ mathutils.Vector(vn)), atol=1e-6)
        np.testing.assert_allclose(mn, np.array(reference.to_matrix()), atol=3e-7)


def test_rotate_equals_quaternion_sandwich_eq7(rng):
    q = random_unit_quaternions(rng, 10)
    v = rng.normal(size=(10, 3))
    sandwich = quat.mul(quat.mul(q, np.concatenate([np.zeros((10, 1)), v], axis=1)), quat.conj(q))
    np.testing.assert_allclose(sandwich[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(sandwich[:, 1:], quat.rotate(q, v), atol=1e-14)


def test_exp_is_cos_plus_sin_u():
    u = np.array([2.0, -1.0, 2.0]) / 3.0
    for half_angle in (0.0, 1e-9, 0.3, np.pi / 2, np.pi, 2.5 * np.pi):
        q = quat.exp(half_angle * u)
        np.testing.assert_allclose(q, np.concatenate([[np.cos(half_angle)], np.sin(half_angle) * u]), atol=1e-15)


def test_log_inverts_exp_inside_the_ball(rng):
    w = rng.normal(size=(200, 3))
    w *= (rng.uniform(0, np.pi * 0.999999, size=200) / np.linalg.norm(w, axis=1))[:, None]
    np.testing.assert_allclose(quat.log(quat.exp(w)), w, atol=1e-12)
    assert np.all(np.linalg.norm(quat.log(random_unit_quaternions(rng, 100)), axis=1) <= np.pi)


def test_log_is_principal_beyond_pi():
    """e^{4k} (a rotation of 8 rad about k) has principal log (4 - 2 pi)k."""
    np.testing.assert_allclose(quat.log(quat.exp([0, 0, 4.0])), [0, 0, 4.0 - 2 * np.pi], atol=1e-14)


def test_log_at_minus_one_takes_the_given_axis():
    np.testing.assert_array_equal(quat.log(-BASIS["1"]), [0, 0, np.pi])
    np.testing.assert_allclose(quat.log(-BASIS["1"], axis_at_minus_one=[2.0, 0, 0]), [np.pi, 0, 0])
    np.testing.assert_array_equal(quat.log(BASIS["1"]), [0, 0, 0])


def test_axis_angle_keeps_the_double_cover():
    """Angles in [0, 2 pi] keep e^{2k} apart from -e^{2k}: the same
    rotation, but the belt of the other geodesic (twisted the other way)."""
    q = quat.from_axis_angle([0, 0, 1], 4.0)
    np.testing.assert_allclose(q, [np.cos(2.0), 0, 0, np.sin(2.0)], atol=1e-15)
    axis, angle = quat.to_axis_angle(q)
    np.testing.assert_allclose(angle, 4.0, atol=1e-14)
    np.testing.assert_allclose(axis, [0, 0, 1], atol=1e-15)
    axis, angle = quat.to_axis_angle(-q)  # the same rotation, the other belt: 2 pi - 4 about -k
    np.testing.assert_allclose(angle, 2 * np.pi - 4.0, atol=1e-14)
    np.testing.assert_allclose(axis, [0, 0, -1], atol=1e-15)


def test_mathutils_wraps_the_angle_and_loses_the_sign(mathutils):
    """mathutils wraps the angle into (-pi, pi]: the same rotation matrix, the opposite q."""
    q = quat.from_axis_angle([0, 0, 1], 4.0)
    reference = mathutils.Quaternion((0, 0, 1), 4.0)
    np.testing.assert_allclose(np.array(reference.to_matrix()), quat.to_matrix(q), atol=3e-7)
    assert reference.w == pytest.approx(-q[0], abs=1e-6)


def test_axis_angle_round_trip(rng):
    axes = rng.normal(size=(50, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0, 2 * np.pi, size=50)
    axis, angle = quat.to_axis_angle(quat.from_axis_angle(axes, angles))
    np.testing.assert_allclose(angle, angles, atol=1e-12)
    np.testing.assert_allclose(axis, axes, atol=1e-12)


def test_polar_form_section_4_3(rng):
    q = random_unit_quaternions(rng, 100)
    alpha, phi, theta = quat.to_polar(q)
    x = np.sin(alpha) * np.sin(phi) * np.cos(theta)
    y = np.sin(alpha) * np.sin(phi) * np.sin(theta)
    z = np.sin(alpha) * np.cos(phi)
    np.testing.assert_allclose(np.stack([np.cos(alpha), x, y, z], axis=1), q, atol=1e-14)
    np.testing.assert_allclose(quat.from_polar(alpha, phi, theta), q, atol=1e-14)
    assert np.all((alpha >= 0) & (alpha <= np.pi) & (phi >= 0) & (phi <= np.pi))
    # alpha is the geodesic distance from the north pole 1: |log q|
    np.testing.assert_allclose(alpha, np.linalg.norm(quat.log(q), axis=1), atol=1e-14)


@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [np.nan, 0, 0, 1], [1, 0, np.inf, 0]])
def test_bad_quaternions_raise_naming_the_value(bad):
    with pytest.raises(ValueError, match="quaternion"):
        quat.normalize(bad)
    with pytest.raises(ValueError):
        quat.log(bad)
    with pytest.raises(ValueError):
        quat.rotate(bad, [1, 0, 0])


BIGGEST = np.finfo(float).max
TINIEST = np.finfo(float).smallest_subnormal


@pytest.mark.parametrize(
    "q, unit",
    [
        ([1e300, 1e300, 0, 0], [2**-0.5, 2**-0.5, 0, 0]),
        ([BIGGEST] * 4, [0.5] * 4),
        ([-3e300, 0, 4e300, 0], [-0.6, 0, 0.8, 0]),
        ([1e-300, 0, 0, -1e-300], [2**-0.5, 0, 0, -(2**-0.5)]),
        ([0, TINIEST, 0, 0], [0, 1, 0, 0]),
        ([1e300, 1e-300, 0, 0], [1, 0, 0, 0]),
    ],
)
def test_finite_extremes_normalize(q, unit):
    """Scaled by the largest component before squaring, no finite quaternion overflows or
    underflows; the 3-4-5 triangle gives the exact norm."""
    np.testing.assert_allclose(quat.normalize(q), unit, rtol=1e-15, atol=1e-300)
    assert quat.norm([3e300, 4e300, 0, 0]) == pytest.approx(5e300, rel=1e-15)
    assert quat.norm([0, 3e-310, 0, 4e-310]) == pytest.approx(5e-310, rel=1e-9)
    np.testing.assert_allclose(quat.norm([[0, 0, 0, 0], [BIGGEST, 0, 0, 0]]), [0, BIGGEST])


def test_exp_and_log_of_finite_extremes():
    """e^v = cos|v| + sin|v| v/|v| for any finite v (math's cos and sin as the reference)."""
    for v in ([1e300, 0, 0], [0, -2e200, 0], [0, 0, 1e-310]):
        half_angle = math.hypot(*v)
        expected = [math.cos(half_angle)] + [math.sin(half_angle) * (c / half_angle) for c in v]
        np.testing.assert_allclose(quat.exp(v), expected, rtol=1e-14, atol=1e-320)
        np.testing.assert_allclose(quat.exp_of_floats(v), expected, rtol=1e-14, atol=1e-320)
    np.testing.assert_allclose(quat.log([1e300, -1e300, 0, 0]), [-math.pi / 4, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(quat.log([-BIGGEST, 0, 0, 0], (0, 1, 0)), [0, math.pi, 0])


NON_FINITE = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", NON_FINITE)
def test_nan_and_infinity_raise_value_errors_everywhere(bad):
    calls = {
        "exp": lambda: quat.exp([bad, 0, 0]),
        "exp_of_floats": lambda: quat.exp_of_floats((0, bad, 0)),
        "log": lambda: quat.log([1, 0, 0, bad]),
        "norm": lambda: quat.normalize([bad, 1, 0, 0]),
        "angle": lambda: quat.from_axis_angle([0, 0, 1], bad),
        "axis": lambda: quat.from_axis_angle([bad, 0, 1], 1),
        "polar": lambda: quat.from_polar(0.5, bad, 0.1),
        "rotate": lambda: quat.rotate([1, 0, 0, 0], [bad, 0, 0]),
        "format": lambda: quat.format_quaternion([0, 0, bad, 1]),
        "format_exponential": lambda: quat.format_exponential([0, 0, bad]),
        "log_axis": lambda: quat.log([-1, 0, 0, 0], (0, bad, 1)),
    }
    for call in calls.values():
        with pytest.raises(ValueError, match=str(bad)):
            call()


def test_wrong_shapes_and_axes_raise():
    with pytest.raises(ValueError, match="4 components"):
        quat.normalize([1, 0, 0])
    with pytest.raises(ValueError, match="3 components"):
        quat.exp([1, 0, 0, 0])
    with pytest.raises(ValueError, match="'x'"):
        quat.axis_vector("x")
    with pytest.raises(ValueError, match="non-zero"):
        quat.from_axis_angle([0, 0, 0], 1.0)


def test_formatting_as_the_paper_prints_it():
    assert quat.format_quaternion([0, 0, 0, 1]) == "0.000 + 0.000i + 0.000j + 1.000k"
    assert quat.format_quaternion([-1, -1e-9, 0.5, -0.25]) == "-1.000 + 0.000i + 0.500j - 0.250k"
    assert quat.format_exponential([0, 0, np.pi / 2]) == "e^{(\u03c0/2)k}"
    assert quat.format_exponential([-np.pi + 0.01, 0, 0]) == "e^{-3.132i}"
    assert quat.format_exponential([0.3, 0, -0.4]) == "e^{0.500(0.600i + 0.000j - 0.800k)}"
    assert (
        quat.format_exponential([0, 0, np.pi / 2], angles="degrees") == "e^{(180.0\u00b0/2)(0.000i + 0.000j + 1.000k)}"
    )
    assert (
        quat.format_exponential([-np.pi + 0.01, 0, 0], angles="degrees")
        == "e^{(358.9\u00b0/2)(-1.000i + 0.000j + 0.000k)}"
    )
    with pytest.raises(ValueError, match="angles must be one of radians, degrees"):
        quat.format_exponential([0, 0, 1], angles="turns")


@pytest.mark.parametrize(
    "value, text",
    [
        (np.pi, "\u03c0"),
        (np.pi / 2, "\u03c0/2"),
        (1.5708, "\u03c0/2"),
        (3 * np.pi / 4, "3\u03c0/4"),
        (2 * np.pi / 3, "2\u03c0/3"),
        (np.pi / 5, "\u03c0/5"),
        (4 * np.pi / 5, "4\u03c0/5"),
        (5 * np.pi / 6, "5\u03c0/6"),
        (1.0, None),
        (0.0, None),
        (np.pi / 7, None),
        (np.pi / 2 + 0.001, None),
    ],
)
def test_multiples_of_pi_are_found_to_the_readouts_places(value, text):
    fraction = quat.pi_fraction(value)
    assert (quat.pi_text(*fraction) if fraction else None) == text


def test_at_plus_and_minus_one_the_exponential_form_names_no_axis():
    """q = cos(theta/2) + sin(theta/2)u (section 2.1) with sin(theta/2) = 0 holds for every u."""
    assert quat.format_exponential([0, 0, 0]) == "e^{0u}, any axis u"
    assert quat.format_exponential([-np.pi, 0, 0]) == "e^{\u03c0u}, any axis u"
    assert quat.format_exponential([0, np.pi * (1 - 1e-5), 0]) == "e^{\u03c0u}, any axis u"
    assert quat.format_exponential([0, 0, 0], angles="degrees") == "e^{(0.0\u00b0/2)(any axis)}"
    assert quat.format_exponential([-np.pi, 0, 0], angles="degrees") == "e^{(360.0\u00b0/2)(any axis)}"
    # an imaginary part that prints as 0.001 (sin 0.001 = 0.001) names its axis
    assert quat.format_exponential([0, 0.001, 0]) == "e^{0.001j}"
    assert quat.format_exponential([0, 0.001, 0], angles="degrees") == "e^{(0.1\u00b0/2)(0.000i + 1.000j + 0.000k)}"
    assert quat.any_axis([0, 0, 4e-4]) and not quat.any_axis([0, 0, 6e-4])


def test_exp_of_floats_is_exp(rng):
    for w in [(0.0, 0.0, 0.0), (1e-9, 0, 0), *rng.normal(size=(20, 3)).tolist()]:
        np.testing.assert_allclose(quat.exp_of_floats(w), quat.exp(w), atol=1e-15)


def test_the_core_imports_without_bpy():
    """qd_addon.core and qd_addon.presentation are pure numpy: they import in a Python that has
    no bpy at all."""
    import subprocess
    import sys

    script = (
        "import sys; sys.modules['bpy'] = None; sys.modules['mathutils'] = None\n"
        "from qd_addon.core import Demonstrator, belt_vertices, quat, binary_groups, dirac, sphere_tracing\n"
        "from qd_addon.presentation import captions, morph_keys, pacing, readout, topology, typeset\n"
        "from qd_addon.presentation.program import run_program\n"
        "d = Demonstrator(); run_program(d, 'i j'); print(quat.format_quaternion(d.q))"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "0.000 + 0.000i + 0.000j + 1.000k"
