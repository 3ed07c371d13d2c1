"""Belts in the hollow ball, as in the animation "Air on the Dirac Strings" (section 3).

Belts run from the inner sphere S(r0) (the tag) to the outer sphere S(1) (the fixed end),
spread evenly over the directions (orientation entanglement). Each is the paper's belt
B = ([-rho, rho], 0, [0, 1]) intersected with the hollow ball (section 3.1), turned to its
direction: the strip p(r, a) = a e + sqrt(r^2 - a^2) d, r0 <= r <= 1, |a| <= rho, so that its
ends lie exactly on the two spheres. The deformations of ``deformations`` move them:

* "trick": the belt trick B_t (eq. 10), a 360-degree twist turned into the opposite one;
* "unfurl": the unfurling B_{s,t} (eq. 11, consistent form); s from -1 to 1 at t = 0 turns
  the inner sphere through 720 degrees, then t from 0 to 1 at s = 1 untwists the belts;
* "spin": B_{s,t} with s = 2 tau - 1 and t = tau: the inner sphere turns continuously through
  720 degrees while the belts go from untwisted back to untwisted, never tangling
  (tau = (s + 1)/2 is the time; the family is the identity at both ends, so spins chain).
"""

import numpy as np

from . import quat
from .deformations import belt_trick_rotation, check_inner_radius, unfurling_rotation
from .quat import VectorLike

MODES = ("trick", "unfurl", "spin")
#: The most grid points along and across a belt (64 belts of 512 x 32 points are 1 M points,
#: 24 MB in double precision, each deformed every frame).
MAX_RADIAL, MAX_ACROSS = 512, 32


def belt_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread evenly over the sphere (a Fibonacci lattice); 1 gives k."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= 64:
        raise ValueError(f"the number of belts must be an integer from 1 to 64, got {count!r}")
    if count == 1:
        return np.array([[0.0, 0.0, 1.0]])
    n = np.arange(count) + 0.5
    z = 1.0 - 2.0 * n / count
    azimuth = np.pi * (1.0 + 5.0**0.5) * n
    radius = np.sqrt(1.0 - z * z)
    return np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth), z], axis=1)


def _across(direction):
    """A unit vector perpendicular to ``direction``: the belt's width (i for the paper's k)."""
    helper = np.where(np.abs(direction[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    across = helper - np.sum(helper * direction, axis=1, keepdims=True) * direction
    return across / np.linalg.norm(across, axis=1, keepdims=True)


def belt_normals(count: int) -> np.ndarray:
    """Each belt's normal n = d x e, perpendicular to its direction d and its width e (j for the paper's belt)."""
    d = belt_directions(count)
    return np.cross(d, _across(d))


def belt_points(
    count: int, half_width: float, r0: float, radial: int = 48, across: int = 4, offset: float = 0.0
) -> np.ndarray:
    """The undeformed belts' grid points, shape (count, radial, across, 3).

    Row 0 lies on the inner sphere S(r0) and row radial-1 on the outer sphere S(1). ``offset``
    moves the strip along the belts' normals (``belt_normals``), its ends still on the spheres:
    p(r, a) = a e + offset n + sqrt(r^2 - a^2 - offset^2) d.
    """
    r0 = check_inner_radius(r0)
    if not (_is_number(half_width) and 0 < half_width < r0):
        raise ValueError(f"the belts' half width must be positive and below r0 = {r0}, got {half_width!r}")
    if not (_is_number(offset) and half_width**2 + offset**2 < r0**2):
        raise ValueError(f"the offset must be a number with half_width^2 + offset^2 < r0^2, got {offset!r}")
    for name, value, most in (("radial", radial, MAX_RADIAL), ("across", across, MAX_ACROSS)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 2 <= value <= most:
            raise ValueError(f"{name} must be an integer from 2 to {most}, got {value!r}")
    d = belt_directions(count)
    e = _across(d)
    n = np.cross(d, e)
    r = np.linspace(r0, 1.0, radial)[None, :, None, None]
    a = np.linspace(-half_width, half_width, across)[None, None, :, None]
    return (
        a * e[:, None, None, :]
        + offset * n[:, None, None, :]
        + np.sqrt(r * r - a * a - offset**2) * d[:, None, None, :]
    )


def slab_points(
    count: int, half_width: float, half_thickness: float, r0: float, radial: int = 48, across: int = 4
) -> np.ndarray:
    """The belts as thin solids: their top (+n) and bottom (-n) surfaces, half_thickness from the
    paper's strip, shape (2, count, radial, across, 3) (``belt_points`` at offset +-half_thickness)."""
    if not (_is_number(half_thickness) and half_thickness > 0):
        raise ValueError(f"the belts' half thickness must be positive, got {half_thickness!r}")
    return np.stack([belt_points(count, half_width, r0, radial, across, side * half_thickness) for side in (1, -1)])


def _is_number(value):
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def _parameters(mode, s, t):
    if mode not in MODES:
        raise ValueError(f"unknown deformation {mode!r}: expected one of {', '.join(MODES)}")
    for name, value, low, high in (("s", s, -1.0, 1.0), ("t", t, 0.0, 1.0)):
        if not (_is_number(value) and low - 1e-9 <= value <= high + 1e-9):
            raise ValueError(f"{name} must lie in [{low:g}, {high:g}], got {value!r}")
    if mode == "spin":
        return 2.0 * t - 1.0, t
    return s, t


def rotation(points: VectorLike, mode: str, s: float, t: float, r0: float) -> np.ndarray:
    """The unit quaternion each point's shell is turned by (eq. 10 or 11), shape (..., 4)."""
    s, t = _parameters(mode, s, t)
    if mode == "trick":
        return belt_trick_rotation(points, t, r0)
    return unfurling_rotation(points, s, t, r0)


def deform(points: VectorLike, mode: str, s: float, t: float, r0: float) -> np.ndarray:
    """The deformed points: R(q(|x|)) x for the mode's deformation at (s, t)."""
    return quat.rotate(rotation(points, mode, s, t, r0), points)


def inner_rotation(mode: str, s: float, t: float, r0: float) -> np.ndarray:
    """The rotation of the inner sphere (the tag, the inner object), a unit quaternion."""
    return rotation(np.array([0.0, 0.0, r0]), mode, s, t, r0)
