"""Global deformations of the hollow ball (section 3 of the paper, eq. 8-11, appendix eq. 32).

The hollow ball HB is the union of the spheres S(r), r0 <= r <= 1. A belt joins the inner
sphere S(r0) (the tag) to the outer sphere S(1) (the fixed end). Both deformations rotate
each spherical shell by an angle that grows from 0 on the outer sphere to 2 pi on the inner
one (eq. 8). Outside HB the angle is held at its boundary value, so the inside of the inner
sphere turns rigidly with it and everything beyond the outer sphere stays put.

Eq. 11 as printed twists by the constant R(e^{s pi k}), a rigid rotation of all of space,
which contradicts the paper's own text (B_{-1,0} leaves the belt unchanged), figure 6 and
the appendix (B_{1,0} winds [r0, 1]i twice around the origin). The consistent reading,
implemented here, grows the twist with the shell angle:
B_{s,t}(x) = R(e^{theta(x) u(t)/2}) R(e^{s theta(x) k/2}) x.
"""

from collections.abc import Sequence

import numpy as np

from . import quat
from .quat import FloatOrArray, NumberLike, VectorLike


def check_inner_radius(r0: float) -> float:
    """r0 as a float; ValueError unless 0 < r0 < 1."""
    if isinstance(r0, bool) or not isinstance(r0, (int, float, np.floating, np.integer)) or not 0.0 < r0 < 1.0:
        raise ValueError(f"the inner radius r0 must lie strictly between 0 and 1, got {r0!r}")
    return float(r0)


def finite(name: str, value: NumberLike | Sequence[float]) -> np.ndarray:
    """``value`` as a float array; ValueError naming it if any element is NaN or infinite."""
    value = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be finite, got {value.tolist()}")
    return value


def shell_angle(x: VectorLike, r0: float) -> FloatOrArray:
    """theta(x) = 2 pi (1 - |x|)/(1 - r0) (eq. 8), held at 2 pi inside and 0 outside HB."""
    r0 = check_inner_radius(r0)
    radius = np.linalg.norm(quat.as_vector(x), axis=-1)
    return 2.0 * np.pi * np.clip((1.0 - radius) / (1.0 - r0), 0.0, 1.0)


def trick_axis(t: NumberLike) -> np.ndarray:
    """u(t) = e^{pi t j} k = (sin pi t, 0, cos pi t) (eq. 9)."""
    t = finite("t", t)
    return np.stack([np.sin(np.pi * t), np.zeros_like(t), np.cos(np.pi * t)], axis=-1)


def belt_trick_rotation(x: VectorLike, t: NumberLike, r0: float) -> np.ndarray:
    """The unit quaternion e^{theta(x) u(t)/2} that B_t applies at x (eq. 10), shape (..., 4)."""
    theta = shell_angle(x, r0)
    return quat.exp(0.5 * theta[..., None] * trick_axis(t))  # type: ignore[index]


def unfurling_rotation(x: VectorLike, s: NumberLike, t: NumberLike, r0: float) -> np.ndarray:
    """The unit quaternion e^{theta(x) u(t)/2} e^{s theta(x) k/2} of B_{s,t} at x (eq. 11, consistent form)."""
    s = finite("s", s)
    theta = shell_angle(x, r0)
    twist = quat.exp(0.5 * (s * theta)[..., None] * quat.AXES["k"])
    return quat.mul(belt_trick_rotation(x, t, r0), twist)


def belt_trick_deformation(x: VectorLike, t: NumberLike, r0: float) -> np.ndarray:
    """B_t(x) = R(e^{theta(x) u(t)/2}) x (eq. 10): t = 0 twists the belt +360 degrees, t = 1 -360."""
    return quat.rotate(belt_trick_rotation(x, t, r0), x)


def unfurling_deformation(x: VectorLike, s: NumberLike, t: NumberLike, r0: float) -> np.ndarray:
    """B_{s,t}(x) (eq. 11, consistent form): identity at (-1, 0) and (1, 1), a 720-degree twist at (1, 0)."""
    return quat.rotate(unfurling_rotation(x, s, t, r0), x)


def lipschitz_bound(r0: float) -> float:
    """Eq. 32 as printed: sqrt(1 + 16 pi^2/(1 - r0)^2), how much B_{1,0} stretches a radius.

    It is not quite a bound: see ``lipschitz_constant``, about 0.2 % larger.
    """
    r0 = check_inner_radius(r0)
    return float(np.sqrt(1.0 + 16.0 * np.pi**2 / (1.0 - r0) ** 2))


def lipschitz_constant(r0: float) -> float:
    """The Lipschitz constant of B_{1,0}, a bound for every B_{s,t} and B_t (appendix, corrected).

    The Jacobian of these deformations is a rotation times a shear I + a n^T, n = x/|x|, with
    |a| <= A = 4 pi/(1 - r0), reached by B_{1,0}. Eq. 30-32 measure the column norm of the
    shear, sqrt(1 + A^2); its largest singular value is (A + sqrt(A^2 + 4))/2, larger by
    about 1/(2A): 16.815 against 16.785 at r0 = 0.25, near |x| = 1 in the i-j plane.
    """
    a = 4.0 * np.pi / (1.0 - check_inner_radius(r0))
    return float(0.5 * (a + np.sqrt(a * a + 4.0)))
