"""Sphere tracing the deformed belt as an implicit surface (the paper's appendix, eq. 21-32).

The undeformed belt of section 3.1, B = ([-rho, rho], 0, [0, 1]) ∩ HB, given a small
thickness, is the set where a signed distance bound f is negative (eq. 21-23):
f = max(box, shell), the intersection of the box |x| <= rho, |y| <= thickness/2, 0 <= z <= 1
with the hollow ball r0 <= |p| <= 1. Both are exact distance functions, so f is 1-Lipschitz.

A deformation D takes B to D(B), implicitly defined by f∘D^-1 (appendix). The unfurling
B_{s,t} (eq. 11, the consistent form of ``deformations``) and the belt trick B_t (eq. 10)
turn each sphere |x| = r by a rotation R(q(r)) about the origin, which keeps r, so
D^-1(y) = R(conj q(|y|)) y with q evaluated at y itself.

Sphere tracing steps along a ray by the function's value divided by its Lipschitz constant
(eq. 24): Lip(f∘D^-1) <= Lip(f) Lip(D^-1) = Lip(D^-1). The Jacobian of D is a rotation times
the shear I + a n^T, n = x/|x|, a = omega × x perpendicular to n, omega the angular velocity
of q(r) per unit radius (|omega| <= 4 pi/(1 - r0), reached by B_{1,0}). That of D^-1 is its
inverse, the shear by -a, with the same singular values: Lip(D^-1) = Lip(D), which eq. 32
bounds by Lip B_{1,0} = sqrt(1 + A^2), A = 4 pi/(1 - r0).

Eq. 30-32 measure how much the radial segment stretches (a column norm of the shear). The
shear's largest singular value, (A + sqrt(A^2 + 4))/2 (``deformations.lipschitz_constant``),
is about 1/(2A) more: 16.815 against 16.785 at r0 = 0.25, approached by B_{1,0} as |x| -> 1 in
the i-j plane. The tracer steps by that corrected constant, so that no step can pass the
surface; with eq. 32 itself a step could be up to 0.2 % too long. ``lipschitz_ratio`` checks
the bound numerically along the traced rays.

``Camera`` is a pinhole camera that a Blender camera reproduces exactly; ``render`` returns an
RGB image and the hit mask (scripts/sphere_trace.py writes it as a PNG).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import quat
from .deformations import belt_trick_rotation, check_inner_radius, lipschitz_constant, unfurling_rotation
from .quat import FloatOrArray, VectorLike

FAMILIES = ("unfurling", "belt_trick")
RHO_FRACTION = 0.6  # the default half width rho = 0.6 r0 (section 3.1 asks rho < r0)
THICKNESS = 0.02
EPSILON = 1e-4  # a hit: f∘D^-1 below this (in undeformed units)
MAX_STEPS = 2000  # where D^-1 compresses 17-fold a ray needs ~2000 steps; few rays get there
NORMAL_STEP = 1e-4
MAX_PIXELS = 3840 * 2160  # 4K UHD; a render holds a few hundred bytes of arrays per pixel
TOP_COLOUR = np.array([0.95, 0.55, 0.15])  # the +j side of the undeformed belt (1 and j on the tag)
BOTTOM_COLOUR = np.array([0.2, 0.45, 0.9])  # the -j side (k and i)
BACKGROUND = np.array([0.93, 0.93, 0.93])
AMBIENT = 0.25


def _number(name, value, low, high, brackets="[]"):
    """``value`` as a float; ValueError naming it unless it lies in the interval."""
    number = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))
    above = number and (value > low if brackets[0] == "(" else value >= low)
    below = number and (value < high if brackets[1] == ")" else value <= high)
    if not (above and below):
        raise ValueError(f"{name} must be a number in {brackets[0]}{low}, {high}{brackets[1]}, got {value!r}")
    return float(value)


def _size(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def box_sdf(points: VectorLike, half_extents: VectorLike, centre: VectorLike = (0.0, 0.0, 0.0)) -> FloatOrArray:
    """The exact signed distance to an axis-aligned box."""
    q = np.abs(points - np.asarray(centre)) - np.asarray(half_extents)
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def shell_sdf(points: VectorLike, r0: float) -> FloatOrArray:
    """The exact signed distance to the hollow ball HB = {r0 <= |p| <= 1} (section 3.1)."""
    radius = np.linalg.norm(points, axis=-1)
    return np.maximum(radius - 1.0, r0 - radius)


@dataclass(frozen=True)
class DeformedBelt:
    """The belt B (section 3.1) of half width rho (default 0.6 r0) and the given thickness,
    deformed by the unfurling B_{s,t} (eq. 11) or, with family="belt_trick", by B_t (eq. 10;
    s is then unused). Points are arrays of shape (..., 3)."""

    s: float
    t: float
    r0: float
    family: str = "unfurling"
    rho: float | None = None
    thickness: float = THICKNESS

    def __post_init__(self):
        r0 = check_inner_radius(self.r0)
        if self.family not in FAMILIES:
            raise ValueError(f"family must be one of {', '.join(FAMILIES)}, got {self.family!r}")
        values = {
            "s": _number("s", self.s, -1.0, 1.0),
            "t": _number("t", self.t, 0.0, 1.0),
            "r0": r0,
            "rho": RHO_FRACTION * r0 if self.rho is None else _number("rho", self.rho, 0.0, r0, "()"),
            "thickness": _number("thickness", self.thickness, 0.0, 1.0, "()"),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def lipschitz(self) -> float:
        """Eq. 32: the paper's bound for Lip D^-1, hence for Lip f∘D^-1."""
        return lipschitz_constant(self.r0)

    def rotation(self, points: VectorLike) -> np.ndarray:
        """The unit quaternion q(|x|) that D applies on the sphere through each point."""
        if self.family == "belt_trick":
            return belt_trick_rotation(points, self.t, self.r0)
        return unfurling_rotation(points, self.s, self.t, self.r0)

    def deform(self, points: VectorLike) -> np.ndarray:
        """D(x) = R(q(|x|)) x (eq. 10 or 11)."""
        return quat.rotate(self.rotation(points), points)

    def undeform(self, points: VectorLike) -> np.ndarray:
        """D^-1(y) = R(conj q(|y|)) y: rotations about the origin keep |y| = |x|."""
        return quat.rotate(quat.conj(self.rotation(points)), points)

    def undeformed_sdf(self, points: VectorLike) -> FloatOrArray:
        """f = max(box, shell): 1-Lipschitz, negative exactly inside B (eq. 21-23)."""
        # __post_init__ has replaced a None rho by its default
        box = box_sdf(points, (self.rho, 0.5 * self.thickness, 0.5), centre=(0.0, 0.0, 0.5))  # type: ignore[arg-type]
        return np.maximum(box, shell_sdf(points, self.r0))

    def sdf(self, points: VectorLike) -> FloatOrArray:
        """f∘D^-1: negative exactly inside D(B) (appendix), Lipschitz constant at most Lip D^-1."""
        return self.undeformed_sdf(self.undeform(points))

    def normals(self, points: np.ndarray, h: float = NORMAL_STEP) -> np.ndarray:
        """Unit gradients of f∘D^-1 by central differences."""
        return _unit(np.stack([self.sdf(points + e) - self.sdf(points - e) for e in h * np.eye(3)], axis=-1))

    def top_side(self, points: VectorLike) -> np.ndarray | np.bool_:
        """True where D^-1(p) lies on the +j side of the undeformed belt."""
        return self.undeform(points)[..., 1] >= 0.0


@dataclass(frozen=True)
class Camera:
    """A pinhole camera with one ray through the centre of each pixel.

    forward = unit(target - position), right = unit(forward x up), true_up = right x forward.
    Pixel (row i, column j) of a width x height image, row 0 at the top, looks along
        forward + (2 (j + 1/2)/width - 1) tan(fov_y/2) (width/height) right
                + (1 - 2 (i + 1/2)/height) tan(fov_y/2) true_up,
    fov_y being the full vertical field of view in degrees.

    A Blender camera reproduces it with matrix_world = ``matrix_world()`` (rotation columns
    right, true_up, -forward: Blender cameras look down local -Z with +Y up), type 'PERSP',
    sensor_fit 'VERTICAL', angle_y = radians(fov_y), zero shift, resolution width x height at
    100 % and pixel aspect 1.
    """

    position: VectorLike = (1.2, 2.0, 2.2)
    target: VectorLike = (0.0, 0.0, 0.0)
    up: VectorLike = (0.0, 1.0, 0.0)
    fov_y: float = 38.0

    def __post_init__(self):
        for name in ("position", "target", "up"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"camera {name} must be 3 finite numbers, got {getattr(self, name)!r}")
        _number("fov_y", self.fov_y, 0.0, 180.0, "()")
        forward = np.subtract(self.target, self.position).astype(float)
        if not np.any(forward):
            raise ValueError(f"camera position and target must differ, got {self.position!r} for both")
        up = np.asarray(self.up, dtype=float)
        if np.linalg.norm(np.cross(_unit(forward), up)) <= 1e-9 * np.linalg.norm(up):
            raise ValueError(
                f"camera up {self.up!r} must be non-zero and not along the view direction {forward.tolist()}"
            )

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, true_up, forward), unit world vectors: Blender's camera +X, +Y and -Z."""
        forward = _unit(np.subtract(self.target, self.position).astype(float))
        right = _unit(np.cross(forward, self.up))
        return right, np.cross(right, forward), forward

    def matrix_world(self) -> np.ndarray:
        """The 4x4 camera-to-world matrix of the equivalent Blender camera."""
        right, up, forward = self.basis()
        matrix = np.eye(4)
        matrix[:3, :3] = np.stack([right, up, -forward], axis=1)
        matrix[:3, 3] = self.position
        return matrix

    def rays(self, width: int, height: int) -> np.ndarray:
        """Unit ray directions, shape (height, width, 3), row 0 at the top of the image."""
        width, height = _size("width", width), _size("height", height)
        if width * height > MAX_PIXELS:
            raise ValueError(f"an image may have at most {MAX_PIXELS} pixels (3840x2160), got {width}x{height}")
        right, up, forward = self.basis()
        half = np.tan(np.radians(self.fov_y) / 2.0)
        u = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * half * width / height
        v = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * half
        return _unit(forward + u[None, :, None] * right + v[:, None, None] * up)


def clip_to_ball(origin: VectorLike, directions: np.ndarray, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(near, far): where unit rays from ``origin`` run inside |p| <= radius, near >= 0;
    far < near for a ray that misses the ball."""
    b = directions @ np.asarray(origin, dtype=float)
    disc = b * b - (float(np.dot(origin, origin)) - radius * radius)
    root = np.sqrt(np.maximum(disc, 0.0))
    return np.maximum(-b - root, 0.0), np.where(disc > 0.0, -b + root, -1.0)


def sphere_trace(
    sdf: Callable[[np.ndarray], FloatOrArray],
    origin: VectorLike,
    directions: np.ndarray,
    lipschitz: float,
    epsilon: float = EPSILON,
    max_steps: int = MAX_STEPS,
    radius: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """March all rays at once by t += sdf(p)/lipschitz from each ray's entry into the ball.

    ``directions`` (n, 3) are unit vectors. A ray stops with a hit once sdf < epsilon, and
    without one when it leaves the ball (or after max_steps: a ray grazing the surface). Only
    the rays still marching are evaluated. Returns (hit (n,) bool, distance (n,)).
    """
    value: float | FloatOrArray
    for name, value in (("lipschitz", lipschitz), ("epsilon", epsilon), ("radius", radius)):
        _number(name, value, 0.0, np.inf, "()")
    max_steps = _size("max_steps", max_steps)
    origin = np.asarray(origin, dtype=float)
    if origin.shape != (3,) or not np.all(np.isfinite(origin)):
        raise ValueError(f"the rays' origin must be 3 finite numbers, got {origin.tolist()}")
    near, far = clip_to_ball(origin, directions, radius)
    distance, hit = near.copy(), np.zeros(len(directions), dtype=bool)
    active = np.flatnonzero(far > near)
    for _ in range(max_steps):
        if active.size == 0:
            break
        value = sdf(origin + distance[active, None] * directions[active])
        landed = value < epsilon
        hit[active[landed]] = True
        active, value = active[~landed], value[~landed]  # type: ignore[index]  # (m, 3) points: (m,) values
        distance[active] += value / lipschitz
        active = active[distance[active] <= far[active]]
    return hit, distance


def trace(belt: DeformedBelt, camera: Camera, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sphere trace ``belt`` through every pixel: (directions (n, 3), hit (n,), distance (n,)),
    pixels in row-major order from the top left."""
    directions = camera.rays(width, height).reshape(-1, 3)
    return (directions, *sphere_trace(belt.sdf, camera.position, directions, belt.lipschitz))


def shade(belt: DeformedBelt, points: np.ndarray, directions: np.ndarray, camera: Camera) -> np.ndarray:
    """Lambert + ambient under a light from the camera's upper right, the two sides of the belt
    in two colours (the sign of the undeformed j coordinate of D^-1(p))."""
    right, up, forward = camera.basis()
    lambert = np.clip(belt.normals(points) @ _unit(0.3 * right + 0.5 * up - forward), 0.0, 1.0)
    colour = np.where(belt.top_side(points)[:, None], TOP_COLOUR, BOTTOM_COLOUR)  # type: ignore[index]
    return colour * (AMBIENT + (1.0 - AMBIENT) * lambert)[:, None]


def render(
    s: float,
    t: float,
    r0: float,
    width: int = 320,
    height: int = 240,
    camera: Camera = Camera(),
    family: str = "unfurling",
    rho: float | None = None,
    thickness: float = THICKNESS,
) -> tuple[np.ndarray, np.ndarray]:
    """Sphere trace the deformed belt: (rgb float (height, width, 3) in [0, 1], hit (height, width))."""
    belt = DeformedBelt(s, t, r0, family, rho, thickness)
    directions, hit, distance = trace(belt, camera, width, height)
    rgb = np.tile(BACKGROUND, (len(directions), 1))
    points = np.asarray(camera.position) + distance[hit, None] * directions[hit]
    rgb[hit] = shade(belt, points, directions[hit], camera)
    return rgb.reshape(height, width, 3), hit.reshape(height, width)


def lipschitz_ratio(
    s: float,
    t: float,
    r0: float,
    width: int = 64,
    height: int = 48,
    camera: Camera = Camera(),
    family: str = "unfurling",
    rho: float | None = None,
    thickness: float = THICKNESS,
    pairs: int = 8,
    seed: int = 0,
) -> float:
    """The worst |g(a) - g(b)| / (L |a - b|) over point pairs on the traced rays, g = f∘D^-1 and
    L = eq. 32: at most 1 where the bound holds.

    Each ray through the ball gives ``pairs`` pairs on its traced segment (entry to hit, or to
    exit): every other pair far apart, the others at most 1e-3 apart (the local slope).
    """
    belt, pairs = DeformedBelt(s, t, r0, family, rho, thickness), _size("pairs", pairs)
    directions, hit, distance = trace(belt, camera, width, height)
    near, far = clip_to_ball(camera.position, directions)
    inside = far > near
    near, end, directions = near[inside, None], np.where(hit, distance, far)[inside, None], directions[inside]
    rng = np.random.default_rng(seed)
    shape = (len(directions), pairs)
    ta = near + (end - near) * rng.random(shape)
    far_b = near + (end - near) * rng.random(shape)
    close_b = np.clip(ta + 1e-3 * rng.uniform(-1.0, 1.0, shape), near, end)
    tb = np.where(np.arange(pairs) % 2 == 0, far_b, close_b)
    gap = np.abs(ta - tb)
    on_ray = np.asarray(camera.position) + directions[:, None, :] * np.stack([ta, tb])[..., None]
    change = np.abs(belt.sdf(on_ray[0]) - belt.sdf(on_ray[1]))
    return float(np.max(change[gap > 0] / (belt.lipschitz * gap[gap > 0])))
