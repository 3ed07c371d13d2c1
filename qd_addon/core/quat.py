"""Quaternion algebra in exponential notation (section 2 of the paper, eq. 1-7).

Quaternions are numpy arrays of shape (..., 4) ordered (w, x, y, z) = r + xi + yj + zk;
pure quaternions (vectors, eq. 3) are arrays of shape (..., 3). Every function is
vectorized over the leading axes and works in double precision.

The exponential map follows the paper's notation: ``exp(v)`` of a pure quaternion v with
|v| = theta/2 and v = (theta/2) u is e^{(theta/2) u} = cos(theta/2) + sin(theta/2) u, the
rotation of theta about u. ``log`` is its principal inverse, |log q| <= pi.
"""

import math
from collections.abc import Sequence
from typing import TypeAlias, overload

import numpy as np

#: A quaternion (w, x, y, z) as four floats, or an array of them, shape (..., 4).
QuaternionLike: TypeAlias = Sequence[float] | np.ndarray
#: A pure quaternion (a vector x, y, z) as three floats, or an array of them, shape (..., 3).
VectorLike: TypeAlias = Sequence[float] | np.ndarray
#: A number, or an array of numbers taken element by element (angles, parameters).
NumberLike: TypeAlias = float | np.ndarray
#: What a reduction over the last axis returns: one float64 for one quaternion or vector, an
#: array for many. numpy's stubs know neither that a float64 indexes as a 0-d array does nor
#: that many points give an array: the few ``type: ignore`` comments of the core mark where
#: the code relies on one of these.
FloatOrArray: TypeAlias = np.float64 | np.ndarray
#: Four plain floats (w, x, y, z): a quaternion for scalar code.
FloatQuaternion: TypeAlias = tuple[float, float, float, float]

ONE = np.array([1.0, 0.0, 0.0, 0.0])
MINUS_ONE = -ONE

#: The principal imaginaries and their negatives, as unit pure quaternions (eq. 3).
AXES = {
    "i": np.array([1.0, 0.0, 0.0]),
    "j": np.array([0.0, 1.0, 0.0]),
    "k": np.array([0.0, 0.0, 1.0]),
    "-i": np.array([-1.0, 0.0, 0.0]),
    "-j": np.array([0.0, -1.0, 0.0]),
    "-k": np.array([0.0, 0.0, -1.0]),
}


def axis_vector(axis: str) -> np.ndarray:
    """The unit vector of an axis name: one of i, j, k, -i, -j, -k."""
    try:
        return AXES[axis].copy()
    except (KeyError, TypeError):
        raise ValueError(f"unknown axis {axis!r}: expected one of {', '.join(AXES)}") from None


def as_quaternion(q: QuaternionLike) -> np.ndarray:
    """``q`` as a float array of shape (..., 4); ValueError for another shape or NaN."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise ValueError(f"a quaternion needs 4 components (w, x, y, z), got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"quaternion has a NaN or infinite component: {q.tolist()}")
    return q


def as_vector(v: VectorLike) -> np.ndarray:
    """``v`` as a float array of shape (..., 3); ValueError for another shape or NaN."""
    v = np.asarray(v, dtype=float)
    if v.shape[-1:] != (3,):
        raise ValueError(f"a pure quaternion needs 3 components (x, y, z), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"vector has a NaN or infinite component: {v.tolist()}")
    return v


def cross(a: VectorLike, b: VectorLike) -> np.ndarray:
    """The cross product a x b over the last axis (faster than np.cross for small arrays)."""
    ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


@overload
def hamilton_product(p: Sequence[float], q: Sequence[float]) -> FloatQuaternion: ...
@overload
def hamilton_product(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
def hamilton_product(
    p: Sequence[float] | np.ndarray, q: Sequence[float] | np.ndarray
) -> FloatQuaternion | tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The components of pq from the components of p and q (arrays or plain floats).

    pq = a1 a2 - v1.v2 + a1 v2 + a2 v1 + v1 x v2 (section 2); one formula for the
    vectorized ``mul`` and for scalar code that cannot afford numpy's per-call cost.
    """
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 + y1 * w2 + z1 * x2 - x1 * z2,
        w1 * z2 + z1 * w2 + x1 * y2 - y1 * x2,
    )


def mul(p: QuaternionLike, q: QuaternionLike) -> np.ndarray:
    """The quaternion product pq (section 2), vectorized over leading axes."""
    p = np.moveaxis(np.asarray(p, dtype=float), -1, 0)
    q = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack(hamilton_product(p, q), axis=-1)


def conj(q: QuaternionLike) -> np.ndarray:
    """The conjugate a - bu; for a unit quaternion also the inverse (eq. 6)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def _by_largest(q):
    """(q / m, m) with m = max |component| (1 where q = 0): components of at most 1, whose
    squares neither overflow (1e300) nor underflow (1e-300)."""
    largest = np.max(np.abs(q), axis=-1, keepdims=True)
    largest = np.where(largest > 0.0, largest, 1.0)
    return q / largest, largest[..., 0]


def norm(q: QuaternionLike | VectorLike) -> FloatOrArray:
    """The magnitude ||q|| = sqrt(a^2 + b^2) (eq. 5), for any finite q (scaled before squaring);
    also the length of pure quaternions (..., 3)."""
    scaled, largest = _by_largest(np.asarray(q, dtype=float))
    return largest * np.linalg.norm(scaled, axis=-1)


def normalize(q: QuaternionLike) -> np.ndarray:
    """q / ||q|| for any finite non-zero q (scaled by its largest component first, so that
    [1e300, 1e300, 0, 0] and [1e-300, 0, 0, 0] work); ValueError for zero, NaN or infinity."""
    q = as_quaternion(q)
    scaled, _ = _by_largest(q)
    n = np.linalg.norm(scaled, axis=-1)
    if np.any(n == 0.0):
        raise ValueError(f"cannot normalize the zero quaternion: {q.tolist()}")
    return scaled / n[..., None]


def exp(v: VectorLike) -> np.ndarray:
    """e^v for a pure quaternion v = (theta/2) u: cos(theta/2) + sin(theta/2) u (section 2.1).

    Exact for v = 0 and stable near it (sin|v|/|v| through numpy's sinc); |v| is scaled
    before squaring, so any finite v works. ValueError for NaN or infinity.
    """
    v = as_vector(v)
    half_angle = norm(v)[..., None]  # type: ignore[index]
    sin_over_norm = np.sinc(half_angle / np.pi)
    return np.concatenate([np.cos(half_angle), sin_over_norm * v], axis=-1)


def exp_of_floats(w: VectorLike) -> FloatQuaternion:
    """e^w for one pure quaternion given as three floats, as a tuple of four floats.

    The same as ``exp`` without numpy's per-call cost, for code that runs every step or frame.
    """
    x, y, z = w
    half_angle = math.hypot(x, y, z)
    if not math.isfinite(half_angle):
        raise ValueError(f"vector has a NaN or infinite component: {[x, y, z]}")
    if half_angle == 0.0:
        return (1.0, 0.0, 0.0, 0.0)
    scale = math.sin(half_angle) / half_angle
    return (math.cos(half_angle), scale * x, scale * y, scale * z)


def log(q: QuaternionLike, axis_at_minus_one: VectorLike = (0.0, 0.0, 1.0)) -> np.ndarray:
    """The principal logarithm: the pure quaternion v with e^v = q/||q|| and |v| <= pi.

    At exactly -1 every v with |v| = pi qualifies (every geodesic from 1 reaches -1); the
    result is then pi times the unit ``axis_at_minus_one``. Callers that follow a path pass
    their previous direction here, so that a direct hit on -1 keeps its geodesic.
    """
    q = normalize(q)
    r, v = q[..., 0], q[..., 1:]
    sin_half = np.linalg.norm(v, axis=-1)
    half_angle = np.arctan2(sin_half, r)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sin_half > 0.0, half_angle / np.where(sin_half > 0.0, sin_half, 1.0), 1.0)
    result = scale[..., None] * v
    at_minus_one = (sin_half == 0.0) & (r < 0.0)
    if np.any(at_minus_one):
        fallback = np.pi * _unit(as_vector(axis_at_minus_one))
        result = np.where(at_minus_one[..., None], fallback, result)
    return result


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError(f"an axis must be non-zero, got {np.asarray(v).tolist()}")
    return v / n


def from_axis_angle(axis: VectorLike, angle: NumberLike) -> np.ndarray:
    """The unit quaternion e^{(angle/2) u} of a rotation by ``angle`` radians about ``axis``."""
    u = _unit(as_vector(axis))
    angle = np.asarray(angle, dtype=float)
    if not np.all(np.isfinite(angle)):
        raise ValueError(f"a rotation angle must be finite, got {angle.tolist()}")
    return exp(0.5 * angle[..., None] * u)


def to_axis_angle(q: QuaternionLike) -> tuple[np.ndarray, FloatOrArray]:
    """(axis, angle) of the rotation R(q), angle in [0, 2 pi]: q = e^{(angle/2) axis}.

    The angle keeps the double cover: q and -q give angles a and 2 pi - a about
    opposite axes. For q = +-1 the axis is k.
    """
    v = log(q)
    half_angle = np.linalg.norm(v, axis=-1)
    axis = np.where(
        half_angle[..., None] > 0.0, v / np.where(half_angle > 0, half_angle, 1.0)[..., None], np.array([0.0, 0.0, 1.0])
    )
    return axis, 2.0 * half_angle


def rotate(q: QuaternionLike, v: VectorLike) -> np.ndarray:
    """R(q) v = q v q^-1 (eq. 7): the vector v rotated by the unit quaternion q."""
    q = normalize(q)
    v = as_vector(v)
    r, u = q[..., :1], q[..., 1:]
    uv = cross(u, v)
    return v + 2.0 * (r * uv + cross(u, uv))


def to_matrix(q: QuaternionLike) -> np.ndarray:
    """R(q) as a 3x3 rotation matrix (eq. 7), shape (..., 3, 3), columns R(q)i, R(q)j, R(q)k."""
    q = normalize(q)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def to_polar(q: QuaternionLike) -> tuple[FloatOrArray, FloatOrArray, FloatOrArray]:
    """The polar form (alpha, phi, theta) of a unit quaternion (section 4.3, after Misner et al.).

    x = sin a sin p cos t, y = sin a sin p sin t, z = sin a cos p, r = cos a, with
    alpha in [0, pi], phi in [0, pi] and theta in (-pi, pi]. The paper's inverse through
    cos^-1 divides by sin alpha; this one uses arctan2 and is defined everywhere.
    """
    q = normalize(q)
    r, x, y, z = np.moveaxis(q, -1, 0)
    alpha = np.arctan2(np.sqrt(x * x + y * y + z * z), r)
    phi = np.arctan2(np.sqrt(x * x + y * y), z)
    theta = np.arctan2(y, x)
    return alpha, phi, theta


def from_polar(alpha: NumberLike, phi: NumberLike, theta: NumberLike) -> np.ndarray:
    """The unit quaternion of the polar form (alpha, phi, theta) (section 4.3); ValueError
    for a NaN or infinite angle."""
    alpha, phi, theta = (np.asarray(a, dtype=float) for a in (alpha, phi, theta))
    for name, angle in (("alpha", alpha), ("phi", phi), ("theta", theta)):
        if not np.all(np.isfinite(angle)):
            raise ValueError(f"the polar angle {name} must be finite, got {angle.tolist()}")
    sa = np.sin(alpha)
    return np.stack(
        [np.cos(alpha), sa * np.sin(phi) * np.cos(theta), sa * np.sin(phi) * np.sin(theta), sa * np.cos(phi)], axis=-1
    )


def _signed_terms(values, names, digits):
    """'a + bi - cj ...' with the sign of each term shown, and -0.000 printed as +0.000."""
    text = ""
    for value, name in zip(values, names):
        value = float(value)
        negative = value < 0 and round(value, digits) != 0
        number = f"{abs(value):.{digits}f}{name}"
        if not text:
            text = ("-" if negative else "") + number
        else:
            text += (" - " if negative else " + ") + number
    return text


def format_quaternion(q: QuaternionLike, digits: int = 3) -> str:
    """'0.000 + 0.000i + 0.000j + 1.000k', as the paper's qd prints the current state;
    ValueError for a NaN or infinite component."""
    values = [float(c) for c in q]
    if len(values) != 4 or not all(math.isfinite(c) for c in values):
        raise ValueError(f"a quaternion needs 4 finite components, got {values}")
    return _signed_terms(values, ("", "i", "j", "k"), digits)


def any_axis(w: VectorLike, digits: int = 3) -> bool:
    """Whether the state with geodesic w prints as +-1 to ``digits`` decimals (its imaginary part
    all zeros): then q = cos(theta/2) + sin(theta/2)u (section 2.1) holds for every axis u, and
    the exponential form e^{(theta/2)u} names none (theta 0 or 360 degrees)."""
    x, y, z = (float(c) for c in w)
    half_angle = math.hypot(x, y, z)
    sine = math.sin(half_angle) / half_angle if half_angle > 0 else 1.0
    return max(abs(sine * c) for c in (x, y, z)) < 0.5 * 10.0**-digits


ANGLES = ("radians", "degrees")  # how an exponential form writes its angle
PI = "\u03c0"
PI_DENOMINATORS = range(1, 7)  # the multiples of pi written as such: pi/6 to pi, 2pi/5, 3pi/4...


def pi_fraction(value: float, decimals: int = 3) -> tuple[int, int] | None:
    """(m, d) with m/d in lowest terms, 0 < m/d <= 1 and d <= 6, when ``value`` prints to
    ``decimals`` places as m pi/d does (1.571 for pi/2); None otherwise."""
    shown = round(float(value), decimals)
    for d in PI_DENOMINATORS:
        m = round(shown * d / math.pi)
        if 0 < m <= d and math.gcd(m, d) == 1 and round(m * math.pi / d, decimals) == shown:
            return m, d
    return None


def pi_text(m: int, d: int) -> str:
    """m pi/d as a class writes it: 'pi', 'pi/2', '3pi/4' (with the letter pi)."""
    return f"{m if m != 1 else ''}{PI}{f'/{d}' if d != 1 else ''}"


def principal_axis(u: VectorLike, digits: int = 3) -> tuple[int, int] | None:
    """(index 0, 1 or 2 for i, j, k, sign +1 or -1) of the unit ``u`` when its components print
    to ``digits`` places as one of +-i, +-j, +-k does (0.000 and 1.000); None otherwise."""
    components = [round(float(c), digits) for c in u]
    big = [n for n, c in enumerate(components) if c != 0]
    if len(big) == 1 and abs(components[big[0]]) == 1:
        return big[0], 1 if components[big[0]] > 0 else -1
    return None


def format_exponential(w: VectorLike, digits: int = 1, angles: str = "radians") -> str:
    """The exponential form e^{(theta/2)u} of the state with geodesic w (theta/2 = |w|).

    ``angles`` "radians" (a class's way): theta/2 as a multiple of pi where it is one to three
    places (``pi_fraction``), else to three places, and a principal axis by its name:
    'e^{(pi/2)k}' for k, 'e^{-(pi/2)k}' for -k, 'e^{1.234(0.600i + 0.000j + 0.800k)}'; at +-1
    (``any_axis``) 'e^{0u}, any axis u' and 'e^{pi u}, any axis u'. "degrees": theta in degrees
    to ``digits`` places, as qd printed it before: 'e^{(180.0\u00b0/2)(0.000i + 0.000j + 1.000k)}',
    'e^{(0.0\u00b0/2)(any axis)}'. Plain floats throughout: the readout calls it every frame.
    """
    if angles not in ANGLES:
        raise ValueError(f"angles must be one of {', '.join(ANGLES)}, got {angles!r}")
    x, y, z = (float(c) for c in w)
    half_angle = math.hypot(x, y, z)
    if not math.isfinite(half_angle):
        raise ValueError(f"vector has a NaN or infinite component: {[x, y, z]}")
    minus_one = math.cos(half_angle) < 0
    if angles == "degrees":
        if any_axis(w):
            return f"e^{{({360.0 if minus_one else 0.0:.{digits}f}\u00b0/2)(any axis)}}"
        u = (x / half_angle, y / half_angle, z / half_angle)
        return f"e^{{({math.degrees(2 * half_angle):.{digits}f}\u00b0/2)({_signed_terms(u, ('i', 'j', 'k'), 3)})}}"
    if any_axis(w):
        return f"e^{{{PI if minus_one else '0'}u}}, any axis u"
    u = (x / half_angle, y / half_angle, z / half_angle)
    fraction = pi_fraction(half_angle)
    scalar = f"({pi_text(*fraction)})" if fraction else f"{half_angle:.3f}"
    principal = principal_axis(u)
    if principal is not None:
        index, sign = principal
        return f"e^{{{'-' if sign < 0 else ''}{scalar}{'ijk'[index]}}}"
    return f"e^{{{scalar}({_signed_terms(u, ('i', 'j', 'k'), 3)})}}"
