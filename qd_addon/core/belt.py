"""The belt of the quaternion demonstrator (section 4.2, eq. 13-14, figures 7-8).

A belt state is a pure quaternion w, the exponential coordinates of the geodesic from 1 to
the tag's quaternion q = e^w, with |w| <= pi. Along the belt, s in [0, 1]:

* the geodesic gamma(s) = e^{s w} (eq. 13), a rotation by s*Theta about u, where
  Theta = 2|w| and u = w/|w|;
* the frame t(s), b(s), n(s) = R(gamma(s)) applied to t0 = k, b0 = i, n0 = j (figure 8);
* the spine x(s) = x0 + integral_0^s t(sigma) dsigma (eq. 14), x0 = 0;
* the ruled surface x(s) +- rho b(s).

The spine integral has a closed form. By Rodrigues' formula
R(gamma(sigma)) v = cos(sigma Theta) v + sin(sigma Theta) (u x v) + (1 - cos(sigma Theta)) u (u.v),
so x(s) = S(s) t0 + C(s) (u x t0) + (s - S(s)) u (u.t0), with S = sin(s Theta)/Theta and
C = (1 - cos(s Theta))/Theta. It is exact for any sample count. The paper's qd used an
Euler sum of eq. 14 (section 5.1); ``method="euler"`` reproduces it.
"""

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from . import quat
from .quat import VectorLike

T0 = np.array([0.0, 0.0, 1.0])
B0 = np.array([1.0, 0.0, 0.0])
N0 = np.array([0.0, 1.0, 0.0])

METHODS = ("exact", "euler")
#: The range of the belt's length, half width and thickness. The vertices are single
#: precision and the closed form's largest intermediate is length/Theta, up to 1e12 length
#: (see _STRAIGHT): sizes within these bounds keep every intermediate far from float32's
#: overflow (3.4e38) and underflow (1.2e-38), so the stated accuracy (``_OffsetSurface``)
#: holds over the whole range.
MIN_SIZE, MAX_SIZE = 1e-6, 1e6
#: The most samples along a belt (a ribbon of 4 * 65536 vertices is 3 MB of float32).
MAX_SAMPLES = 65536
_SMALL_ANGLE = 1e-4
_STRAIGHT = 1e-12  # Theta below this draws the straight belt (off by < length*Theta)


def _check_samples(samples):
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not 2 <= samples <= MAX_SAMPLES:
        raise ValueError(f"samples must be an integer from 2 to {MAX_SAMPLES}, got {samples!r}")


def _check_size(name, value):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.floating, np.integer))
        or not MIN_SIZE <= value <= MAX_SIZE
    ):
        raise ValueError(f"{name} must be a number from {MIN_SIZE:g} to {MAX_SIZE:g}, got {value!r}")


def _state_floats(w):
    """A belt state as plain floats x, y, z and |w|, checked as ``check_state`` checks it
    (which raises, naming the value) without numpy's per-call cost in the usual case."""
    try:
        x, y, z = (float(c) for c in w)
    except (TypeError, ValueError):
        x = y = z = math.nan
    half_angle = math.sqrt(x * x + y * y + z * z)
    if not half_angle <= np.pi * (1 + 1e-12):
        x, y, z = check_state(w).tolist()
        half_angle = math.sqrt(x * x + y * y + z * z)
    return x, y, z, half_angle


def check_state(w: VectorLike) -> np.ndarray:
    """w as a float (3,) array; ValueError for NaN or a geodesic longer than pi."""
    w = np.asarray(w, dtype=float)
    if w.shape != (3,):
        raise ValueError(f"a belt state is one 3-vector, got shape {w.shape}")
    if not w @ w <= (np.pi * (1 + 1e-12)) ** 2:
        raise ValueError(
            f"a belt state needs finite w with |w| <= pi (at most a full turn of twist), got w = {w.tolist()}"
        )
    return w


def as_belt_state(w: VectorLike, rounding: float = 1e-5) -> tuple[float, ...]:
    """The belt state (|w| <= pi) for a stored geodesic w, as a tuple of three floats.

    Stored values (Blender keeps single precision) may overshoot pi by a rounding error:
    within ``rounding`` (relative) such a w is scaled back onto |w| = pi, keeping its belt.
    A longer w has more than a full turn of twist; it becomes the principal log of e^w,
    the shortest belt to the same tag. Plain floats in the usual case: the driver calls
    this every frame. ValueError for NaN or infinite components.
    """
    try:
        x, y, z = (float(c) for c in w)
    except (TypeError, ValueError):
        raise ValueError(f"a belt state is one 3-vector, got {w!r}") from None
    length = math.sqrt(x * x + y * y + z * z)
    if length <= np.pi:
        return x, y, z
    if not math.isfinite(length):
        raise ValueError(f"a belt state needs finite components, got w = {[x, y, z]}")
    if length <= np.pi * (1 + rounding):
        scale = np.pi * (1 - 2.0**-50) / length
        return x * scale, y * scale, z * scale
    return tuple(float(c) for c in quat.log(quat.exp((x, y, z))))


@lru_cache(maxsize=16)
def _parameters(samples):
    s = np.linspace(0.0, 1.0, samples)
    s.setflags(write=False)
    return s


@lru_cache(maxsize=4)
def _scratch(samples):
    # Reused between calls: a fresh array this large would be mapped from the system and
    # page-faulted on every call, which doubles the cost at 16384 samples.
    return np.empty((6, samples))


def sample_parameters(samples: int) -> np.ndarray:
    """s_k = k/(samples-1), k = 0 .. samples-1; ValueError unless 2 <= samples <= MAX_SAMPLES."""
    _check_samples(samples)
    return _parameters(int(samples))


def _axis_and_angle(w):
    half_angle = float(np.sqrt(w @ w))
    u = w / half_angle if half_angle > 0.0 else T0
    return u, 2.0 * half_angle


def _basis(theta, s, method):
    """Rows [S, C, s - S, cos, sin, 1 - cos] of the closed form (or Euler sum) at s, shape (6, n).

    The first three weigh t0, u x t0 and u(u.t0) in the spine, the last three weigh
    b0, u x b0 and u(u.b0) in the binormal.
    """
    basis = _scratch(s.size)
    spine_weights, cos, sin, one_minus_cos = basis[:3], basis[3], basis[4], basis[5]
    np.multiply(theta, s, out=sin)
    np.cos(sin, out=cos)
    np.sin(sin, out=sin)
    np.subtract(1.0, cos, out=one_minus_cos)
    if method == "euler":
        spine_weights[:2, 0] = 0.0
        np.cumsum(basis[3:5, :-1], axis=1, out=spine_weights[:2, 1:])
        spine_weights[:2, 1:] *= s[1]
    elif theta > _SMALL_ANGLE:
        np.divide(basis[4:6], theta, out=spine_weights[:2])
    else:
        x2 = (s * theta) ** 2
        spine_weights[0] = s * (1.0 - x2 / 6.0 + x2 * x2 / 120.0)
        spine_weights[1] = s * (s * theta) * (0.5 - x2 / 24.0 + x2 * x2 / 720.0)
    np.subtract(s, spine_weights[0], out=spine_weights[2])
    return basis


def _rodrigues_rows(u, v):
    """Rows v, u x v, u (u.v): R_u(phi) v = cos phi row0 + sin phi row1 + (1 - cos phi) row2."""
    ux, uy, uz = u
    vx, vy, vz = v
    along = ux * vx + uy * vy + uz * vz
    return np.array([v, (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx), u * along])


def geodesic(w: VectorLike, s: Sequence[float] | np.ndarray) -> np.ndarray:
    """gamma(s) = e^{s w}, the orientations along the belt (eq. 13); shape (len(s), 4)."""
    w = quat.as_vector(w)
    return quat.exp(np.asarray(s, dtype=float)[:, None] * w)


def frames(w: VectorLike, samples: int = 256) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The frame t(s), b(s), n(s) = R(gamma(s)) (t0, b0, n0) at s_k (figure 8), each (samples, 3)."""
    w = check_state(w)
    s = sample_parameters(samples)
    u, theta = _axis_and_angle(w)
    phi = theta * s
    weights = np.stack([np.cos(phi), np.sin(phi), 1.0 - np.cos(phi)], axis=-1)
    return tuple(weights @ _rodrigues_rows(u, v) for v in (T0, B0, N0))


def spine(w: VectorLike, samples: int = 256, length: float = 1.0, method: str = "exact") -> np.ndarray:
    """The spine x(s_k) = length * integral_0^{s_k} t(sigma) dsigma (eq. 14), shape (samples, 3)."""
    w, s, method = _check_belt_arguments(w, samples, length, 1.0, method)
    u, theta = _axis_and_angle(w)
    return length * (_basis(theta, s, method)[:3].T @ _rodrigues_rows(u, T0))


def free_ends(w: VectorLike | Sequence[VectorLike], length: float = 1.0) -> np.ndarray:
    """The spine's end x(1) (eq. 14) of each belt state in ``w``, shape (n, 3): the closed
    form at s = 1, length (S t0 + C (u x t0) + (1 - S) (u.t0) u) with S = sin(Theta)/Theta,
    C = (1 - cos Theta)/Theta, every state at once (``spine(w)[-1]`` one at a time)."""
    w = np.reshape(np.asarray(w, dtype=float), (-1, 3))
    if not np.all(np.einsum("ij,ij->i", w, w) <= (np.pi * (1 + 1e-12)) ** 2):
        raise ValueError(f"belt states need finite w with |w| <= pi, got {w.tolist()}")
    _check_size("length", length)
    half_angle = np.linalg.norm(w, axis=1)
    u = np.where(half_angle[:, None] > 0.0, w / np.maximum(half_angle, 1e-300)[:, None], T0)
    theta = 2.0 * half_angle
    small = theta <= _SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    x2 = theta * theta
    big_s = np.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, np.sin(safe) / safe)
    big_c = np.where(small, theta * (0.5 - x2 / 24.0 + x2 * x2 / 720.0), (1.0 - np.cos(safe)) / safe)
    across = np.stack([u[:, 1], -u[:, 0], np.zeros(len(u))], axis=1)  # u x t0
    ends = big_s[:, None] * T0 + big_c[:, None] * across + ((1.0 - big_s) * u[:, 2])[:, None] * u
    return length * ends


def _check_belt_arguments(w, samples, length, half_width, method):
    w = check_state(w)
    s = sample_parameters(samples)
    _check_size("length", length)
    _check_size("half_width", half_width)
    if method not in METHODS:
        raise ValueError(f"unknown spine method {method!r}: expected one of {', '.join(METHODS)}")
    return w, s, method


def _check_out(out, shape):
    if out is None:
        return np.empty(shape, dtype=np.float32)
    if out.shape != shape or out.dtype != np.float32 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a C-contiguous float32 array of shape {shape}, got {out.dtype} {out.shape}")
    return out


class _OffsetSurface:
    """x(s) + a b(s) + c n(s) for fixed offsets (a, c): float32 vertices interleaved per sample.

    The shape (samples, length, offsets, method) is fixed; ``vertices(w)`` is the per-frame
    arithmetic. For the exact spine, with phi = s Theta and r = length/Theta, each vertex is
    v + 2 sin^2(phi/2) (r (u x t0) - v + u (u.v)) + s length u (u.t0)
    + sin(phi) (r (t0 - u (u.t0)) + u x v), for v = a b0 + c n0: the closed form of the module
    docstring regrouped so that no two terms cancel (each is at most of the size of length).
    So single-precision arithmetic (vectorised sine, one sgemm) is safe: every vertex is within
    about 3e-7 (length + |v|) of the exact surface where |v| <= length (5e-7 for wider belts), which float32 vertices hold only to within
    about 6e-8 of their size anyway. The Euler sum (section 5.1) keeps the double-precision path.
    An instance reuses its scratch arrays between calls: one thread at a time.
    """

    def __init__(self, samples, length, offsets, method):
        self.s = sample_parameters(samples)
        self.length = float(length)
        self.offsets = tuple((float(a), float(c)) for a, c in offsets)
        self.method = method
        # Rows 1, s, sin^2(phi/2), sin(phi) of the exact form; the last two change with w.
        self._basis = np.empty((4, samples), dtype=np.float32)
        self._basis[0] = 1.0
        self._basis[1] = self.s
        self._s_twice = np.stack([self._basis[1], 2.0 * self._basis[1]])  # phi/2 and phi, over |w|
        self._rows = np.empty((4, 3 * len(self.offsets)), dtype=np.float32)
        self._row_weights = _row_weights(self.length, self.offsets).astype(np.float32)
        # Views made once: at a few hundred samples each numpy call costs more than its arithmetic.
        self._sines, self._half_sine = self._basis[2:], self._basis[2]
        self._basis_t, self._rows_flat = self._basis.T, self._rows.reshape(-1)

    def vertices(self, w: VectorLike, out: np.ndarray | None = None) -> np.ndarray:
        out = _check_out(out, (len(self.offsets) * self.s.size, 3))
        if self.method == "euler":
            return self._euler_vertices(check_state(w), out)
        x, y, z, half_angle = _state_floats(w)
        straight = 2.0 * half_angle < _STRAIGHT
        u = (0.0, 0.0, 1.0) if straight else (x / half_angle, y / half_angle, z / half_angle)
        r = 0.0 if straight else self.length / (2.0 * half_angle)
        np.multiply(self._s_twice, np.float32(half_angle), out=self._sines)
        np.sin(self._sines, out=self._sines)
        np.square(self._half_sine, out=self._half_sine)
        np.dot(np.array(_monomials(u, r), dtype=np.float32), self._row_weights, out=self._rows_flat)
        np.dot(self._basis_t, self._rows, out=out.reshape(self.s.size, -1))
        return out

    def _euler_vertices(self, w, out):
        """Rodrigues' rows (v, u x v, u (u.v)) of length*t0 and of each offset, against _basis."""
        u, theta = _axis_and_angle(w)
        ux, uy, uz = (float(c) for c in u)
        length = self.length
        spine_rows = (
            (0.0, 0.0, length),
            (length * uy, -length * ux, 0.0),
            (length * uz * ux, length * uz * uy, length * uz * uz),
        )
        rows = [[], [], [], [], [], []]
        for a, c in self.offsets:
            along = ux * a + uy * c
            offset_rows = ((a, c, 0.0), (-uz * c, uz * a, ux * c - uy * a), (ux * along, uy * along, uz * along))
            for row, values in zip(rows, spine_rows + offset_rows):
                row.extend(values)
        np.matmul(
            _basis(theta, self.s, "euler").T, np.array(rows), out=out.reshape(self.s.size, -1), casting="same_kind"
        )
        return out


def _monomials(u, r):
    """The monomials of the axis u and r = length/Theta that the exact form's weights are linear in."""
    ux, uy, uz = u
    return (
        1.0,
        ux,
        uy,
        uz,
        ux * ux,
        uy * uy,
        uz * uz,
        ux * uy,
        ux * uz,
        uy * uz,
        r * ux,
        r * uy,
        r,
        r * ux * uz,
        r * uy * uz,
        r * uz * uz,
    )


def _row_weights(length, offsets):
    """W, shape (16, 4 * 3m): _monomials(u, r) @ W are the weights of the rows 1, s, sin^2(phi/2)
    and sin(phi) (see _OffsetSurface), coordinate by coordinate of each offset v = (a, c, 0):
    v; length u (u.t0); 2 (r (u x t0) - v + u (u.v)); r (t0 - u (u.t0)) + u x v.
    Zero weights are exact zeros, so that r (huge near the straight belt) leaks nowhere."""
    ONE, UX, UY, UZ, XX, YY, ZZ, XY, XZ, YZ, RX, RY, R, RXZ, RYZ, RZZ = range(16)  # _monomials' order
    width = 3 * len(offsets)
    weights = np.zeros((16, 4, width))
    for k, (a, c) in enumerate(offsets):
        x, y, z = 3 * k, 3 * k + 1, 3 * k + 2
        for row, column, terms in (
            (0, x, {ONE: a}),
            (0, y, {ONE: c}),
            (1, x, {XZ: length}),
            (1, y, {YZ: length}),
            (1, z, {ZZ: length}),
            (2, x, {RY: 2.0, ONE: -2.0 * a, XX: 2.0 * a, XY: 2.0 * c}),
            (2, y, {RX: -2.0, ONE: -2.0 * c, XY: 2.0 * a, YY: 2.0 * c}),
            (2, z, {XZ: 2.0 * a, YZ: 2.0 * c}),
            (3, x, {RXZ: -1.0, UZ: -c}),
            (3, y, {RYZ: -1.0, UZ: a}),
            (3, z, {R: 1.0, RZZ: -1.0, UX: c, UY: -a}),
        ):
            for monomial, weight in terms.items():
                weights[monomial, row, column] = weight
    return weights.reshape(16, 4 * width)


@lru_cache(maxsize=16)
def _edges(samples, half_width, length, method):
    _check_belt_arguments((0.0, 0.0, 0.0), samples, length, half_width, method)
    return _OffsetSurface(samples, length, ((half_width, 0.0), (-half_width, 0.0)), method)


def belt_vertices(
    w: VectorLike,
    samples: int = 256,
    half_width: float = 0.06,
    length: float = 1.0,
    method: str = "exact",
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The ruled surface x(s) +- rho b(s) (section 4.2) as float32 vertices, shape (2*samples, 3).

    Vertices 2k and 2k+1 are the edges x(s_k) + rho b(s_k) and x(s_k) - rho b(s_k) at
    s_k = k/(samples-1). The fixed end is centred at the origin with tangent +k, binormal
    +i and normal +j; ``length`` is the belt's arc length and ``half_width`` is rho (both
    from MIN_SIZE to MAX_SIZE, else ValueError; NaN never passes). ``out``, a C-contiguous float32 array of that shape, is filled and returned instead of
    a new array (for per-frame use).
    """
    return _edges(samples, half_width, length, method).vertices(w, out)


class Ribbon:
    """The belt as a thin solid ribbon, its shape checked once: ``Ribbon(...).vertices(w)``.

    The vertices are x(s) +- rho b(s) +- (thickness/2) n(s): at s_k, vertices 4k .. 4k+3 are
    (+b, +n), (-b, +n), (+b, -n), (-b, -n), the top face (+n, the side that faces j in the 1
    state) and the bottom face, so that a renderer can colour the two faces apart. Checking
    the shape once keeps the per-frame call to the arithmetic.
    """

    def __init__(
        self,
        samples: int = 256,
        half_width: float = 0.06,
        thickness: float = 0.006,
        length: float = 1.0,
        method: str = "exact",
    ) -> None:
        _, s, method = _check_belt_arguments((0.0, 0.0, 0.0), samples, length, half_width, method)
        _check_size("thickness", thickness)
        h = 0.5 * thickness
        corners = ((half_width, h), (-half_width, h), (half_width, -h), (-half_width, -h))
        self._surface = _OffsetSurface(s.size, length, corners, method)

    @property
    def samples(self) -> int:
        return self._surface.s.size

    def vertices(self, w: VectorLike, out: np.ndarray | None = None) -> np.ndarray:
        """The ribbon of state w, float32, shape (4*samples, 3)."""
        return self._surface.vertices(w, out)


def ribbon_vertices(
    w: VectorLike,
    samples: int = 256,
    half_width: float = 0.06,
    thickness: float = 0.006,
    length: float = 1.0,
    method: str = "exact",
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The ribbon of state w (see ``Ribbon``), shape (4*samples, 3)."""
    return Ribbon(samples, half_width, thickness, length, method).vertices(w, out)


def tag_pose(w: VectorLike, length: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The tag at the free end: (centre x(1), rotation matrix R(e^w)) (section 4.1)."""
    w = check_state(w)
    return spine(w, samples=2, length=length)[-1], quat.to_matrix(quat.exp(w))


_REACH_GRID = 181  # samples of the axis's tilt from k and of |w| in [0, pi]
_REACH_SLACK = 0.03  # belt lengths: how far a free end can be from the grid's nearest (|dx(1)| <= |dw|)


@lru_cache(maxsize=8)
def reach(levels: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Every place a belt of unit length reaches, whatever its state |w| <= pi: (edges (levels + 1,),
    radii (levels,)), such that each point of every spine x(s) (eq. 14) whose k lies between
    edges[n] and edges[n + 1] is within radii[n] of the k axis.

    The reach is a solid of revolution about k (a turn of w about k turns the whole belt about
    t0 = k), so it is sampled on states with axis u in the i-k half plane. The spine's point
    x(s) of state w is s times the free end of state s w (eq. 14, sigma = s tau), so the
    segments from the fixed end to the free ends hold every spine. Between two states of the
    grid the free end moves at most by the change in w (each tangent turns by at most
    2 s |dw|), which the radii and edges allow for (_REACH_SLACK). The free ends span k from
    -0.217 to 1 and reach 0.725 from the k axis.
    """
    if isinstance(levels, bool) or not isinstance(levels, int) or not 1 <= levels <= 1000:
        raise ValueError(f"levels must be an integer in [1, 1000], got {levels!r}")
    tilt, half_angle = np.meshgrid(np.linspace(0.0, np.pi, _REACH_GRID), np.linspace(0.0, np.pi, _REACH_GRID))
    axes = np.stack([np.sin(tilt), np.zeros_like(tilt), np.cos(tilt)], axis=-1).reshape(-1, 3)
    ends = free_ends(axes * half_angle.reshape(-1, 1))
    k, radius = ends[:, 2], np.hypot(ends[:, 0], ends[:, 1])
    edges = np.linspace(min(k.min(), 0.0) - _REACH_SLACK, k.max() + _REACH_SLACK, levels + 1)
    radii = np.empty(levels)
    safe = np.where(k == 0.0, 1.0, k)
    for level in range(levels):
        low, high = edges[level] - _REACH_SLACK, edges[level + 1] + _REACH_SLACK
        # the segment s x(1), s in [0, 1], has its k in [low, high] for s in [first, last]
        first = np.maximum(np.where(k > 0, low / safe, np.where(k < 0, high / safe, 0.0)), 0.0)
        last = np.minimum(np.where(k > 0, high / safe, np.where(k < 0, low / safe, 1.0)), 1.0)
        meets = np.where(k == 0.0, (low <= 0.0) & (0.0 <= high), first <= last)
        radii[level] = np.max(np.where(meets, last * radius, 0.0)) + _REACH_SLACK
    return edges, radii
