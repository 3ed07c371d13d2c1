"""The double cover: a path of rotations lifted to a path of unit quaternions, and its belt.

A rotation is a unit quaternion up to sign (q and -q turn every vector alike, eq. 3). A path
of rotations R(t) has exactly two continuous lifts q(t) and -q(t) to S^3; sampled a frame at a
time, the lift is the one whose consecutive quaternions lie on the same side of each other
(q_n . q_{n-1} >= 0), since a frame's turn is far below 180 degrees. Along the lift a full
turn of 360 degrees ends on -q(0) and the next one back on q(0): the belt of the demonstrator
fed with that path (section 5.1) has a full twist after 360 degrees and none after 720.

``belt_states`` feeds the lift to the regulated demonstrator frame by frame, so the belt
carries the geodesic w (|w| <= pi, e^w = q) and passes -1 by the automatic belt trick.
"""

import math
from collections.abc import Sequence

import numpy as np

from . import quat
from .demonstrator import Demonstrator, State, check_total_steps
from .quat import QuaternionLike

SMALLEST = 1e-12  # a quaternion shorter than this is no rotation


def _scaled(q):
    """The rows scaled by their largest component (no overflow near the largest floats, zero
    rows kept zero) and the rows' lengths (inf past the largest float, NaN for a row that is
    not finite)."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        scale = np.max(np.abs(q), axis=1)
        scaled = q / np.where(scale > 0, scale, 1.0)[:, None]
        lengths = scale * np.sqrt(np.einsum("ij,ij->i", scaled, scaled))
    return scaled, np.where(np.all(np.isfinite(q), axis=1), lengths, np.nan)


def rotations(quaternions: Sequence[QuaternionLike] | np.ndarray) -> np.ndarray:
    """Which of the quaternions (n, 4) are rotations: finite, and not zero (the components
    interpolated from q to -q pass through zero half-way, eq. 3)."""
    _, lengths = _scaled(np.array(quaternions, dtype=float).reshape(-1, 4))
    return np.nan_to_num(lengths, nan=0.0) > SMALLEST


def unit_quaternions(quaternions: Sequence[QuaternionLike] | np.ndarray, tolerance: float | None = None) -> np.ndarray:
    """The quaternions (n, 4) as unit quaternions; ValueError naming the first that is zero,
    infinite or NaN, or off unit length by more than ``tolerance`` if one is given, or for
    anything but numbers of shape (n, 4) with n >= 1."""
    try:
        q = np.array(quaternions, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"expected a sequence of quaternions (n, 4), got {quaternions!r}") from None
    if q.ndim != 2 or q.shape[1] != 4 or len(q) == 0:
        raise ValueError(f"expected a sequence of quaternions (n, 4), got shape {q.shape}")
    scaled, lengths = _scaled(q)
    bad = ~(np.nan_to_num(lengths, nan=0.0) > SMALLEST)
    if bad.any():
        first = int(np.argmax(bad))
        raise ValueError(f"quaternion {first} is no rotation: {q[first].tolist()}")
    if tolerance is not None:
        off = np.abs(lengths - 1.0) > tolerance
        if off.any():
            first = int(np.argmax(off))
            raise ValueError(
                f"quaternion {first} is not a unit quaternion: {q[first].tolist()} (length {lengths[first]:.6g})"
            )
    return scaled / np.linalg.norm(scaled, axis=1)[:, None]


def continuous_signs(quaternions: Sequence[QuaternionLike] | np.ndarray) -> np.ndarray:
    """The signs s_n (+1 or -1) that make s_n q_n a continuous lift: each on the side of the one
    before, s_n q_n . s_{n-1} q_{n-1} >= 0, and s_0 = +1 (the first kept as it is)."""
    q = unit_quaternions(quaternions)
    against = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0
    return np.concatenate([[1.0], np.where(np.cumsum(against) % 2 == 1, -1.0, 1.0)])


def continuous(quaternions: Sequence[QuaternionLike] | np.ndarray, start_positive: bool = True) -> np.ndarray:
    """The continuous lift of a sampled path of rotations: the unit quaternions, each negated where
    needed to lie on the side of the one before. With ``start_positive`` the first has a
    non-negative real part (the shortest belt to it); otherwise it is kept as given."""
    q = unit_quaternions(quaternions) * continuous_signs(quaternions)[:, None]
    if start_positive and q[0, 0] < 0.0:
        q = -q
    return q


def flips(quaternions: Sequence[QuaternionLike] | np.ndarray) -> list[int]:
    """The indices n >= 1 of the quaternions on the far side of the one before, q_n . q_{n-1} < 0:
    the keys of an animation where interpolating the components turns the long way round."""
    q = unit_quaternions(quaternions)
    return [int(n) + 1 for n in np.flatnonzero(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0)]


def turn_between(a: QuaternionLike, b: QuaternionLike) -> float:
    """The angle in radians of the rotation that takes rotation a to rotation b (quaternions of
    either sign): 2 atan2(|vec(a* b)|, |re(a* b)|), in [0, pi]."""
    relative = quat.hamilton_product(quat.conj(quat.normalize(a)), quat.normalize(b))
    return 2.0 * math.atan2(float(np.linalg.norm(relative[1:])), abs(float(relative[0])))


def path_turn(quaternions: Sequence[QuaternionLike] | np.ndarray) -> float:
    """The angle a sampled path of quaternions turns through: the sum of the turns between
    consecutive samples along the path on S^3, 2 atan2(|vec(q_{n-1}* q_n)|, re(q_{n-1}* q_n)).

    Unlike ``turn_between`` the sign counts: from q to -q the path on S^3 is a full 360-degree
    turn. Dense samples measure the length of the path of rotations they sample.
    """
    q = unit_quaternions(quaternions)
    relative = quat.mul(quat.conj(q[:-1]), q[1:])
    return float(np.sum(2.0 * np.arctan2(np.linalg.norm(relative[:, 1:], axis=1), relative[:, 0])))


def belt_states(
    quaternions: Sequence[QuaternionLike] | np.ndarray, epsilon: float = 0.02, s_max: float = 0.1
) -> list[State]:
    """The demonstrator's states, one per sample, for a sampled path of rotations.

    The first state is the shortest belt to the lift's first quaternion (w = log q_0); from
    each sample to the next the regulated demonstrator multiplies by g = q_{n-1}* q_n
    (``Demonstrator.multiply_by``), which ends on q_n exactly, and the state after it is that
    sample's. ValueError (before any step) for a path longer than the demonstrator's MAX_STEPS.
    """
    lift = continuous(quaternions)
    demonstrator = Demonstrator.from_geodesic(quat.log(lift[0]), epsilon=epsilon, s_max=s_max)
    steps = _steps(lift, demonstrator)
    states = [demonstrator.state]
    for g in steps:
        demonstrator.multiply_by(g)
        states.append(demonstrator.state)
    return states


def _steps(lift, demonstrator):
    """The turns g = q_{n-1}* q_n between the lift's samples; ValueError when the demonstrator's
    stated bounds for them add up past MAX_STEPS."""
    steps = quat.mul(quat.conj(lift[:-1]), lift[1:])
    check_total_steps(sum(demonstrator.max_steps_for_multiplication(g) for g in steps), "the rotation path")
    return steps


def check_path(quaternions: Sequence[QuaternionLike] | np.ndarray, epsilon: float = 0.02, s_max: float = 0.1) -> None:
    """ValueError, before any step, for a path ``belt_states`` would refuse (see there). The bound
    is the same for the path relative to any rotation, on either side: q_{n-1}* q_n only changes by
    a conjugation, which keeps its angle."""
    _steps(continuous(quaternions), Demonstrator(epsilon=epsilon, s_max=s_max))
