"""The rotation ball: the space of rotations SO(3) as a ball, and the double cover seen in it.

The model. A rotation by theta in [0, pi] about the unit axis n is the point p = theta n of the
ball |p| <= pi, the identity its centre. The turns by pi are its surface, where antipodal points
are identified: pi n and -pi n are one rotation (half a turn about n is half a turn about -n).
A unit quaternion q = e^{(theta/2) n} (section 2.1) turns space by R(q) (eq. 7), and q and -q turn
it alike: the correspondence of S^3 with SO(3) is two to one. The ball's point of q is that of
its representative with a non-negative real part, q0 >= 0, where theta = 2 arccos|q0| <= pi:
p = 2 log(+-q).

The double cover. A path of rotations from the identity lifts to a path q(t) of unit quaternions
from 1, continuous on S^3 (the tag's q, which the demonstrator carries with the belt, section 5.1).
Its representative with q0 >= 0 is q(t) while q0 > 0 and -q(t) while q0 < 0: each time the lift
crosses the great sphere q0 = 0 of S^3, the representative switches to -q and the ball's point
leaves through the surface and comes back in at the antipode, a jump. A loop of rotations from the
identity (a path that ends where it began) ends its lift at q = 1 or q = -1: after an even number
of jumps at 1, after an odd number at -1. It can be shrunk to the identity within SO(3) (it is
contractible) exactly when its lift ends at 1, that is when it jumps an even number of times: the
turn by 360 degrees of k k (one jump, q = -1: the belt keeps its full twist) cannot be shrunk,
the turn by 720 degrees of k k k k (two jumps, q = 1: the belt trick undoes the twist, section 3)
can.

Sampled paths. ``path`` takes the rotations as unit quaternions of either sign, consecutive ones
closer than half a turn apart (the steps between them are the shortest turns), and finds the
representatives without a lift: off the surface by the sign of q0, on it by continuity. Floating
point puts samples exactly on the surface (trap of IEEE arithmetic: i j = k has q0 = 0.0 exactly,
or -0.0; single precision keys of pi/2 give q0 = -4e-8), where the sign of q0 says nothing; a
sample within SURFACE of it (in q0) keeps the side of the sample before, so a path that touches
the surface or runs along it does not jump, and one that crosses it jumps once, where it leaves
the surface on the other side. Such a sample's point is within 4 SURFACE radians of its rotation,
on the side it keeps; the parity of the jumps is that of the lift whatever the band.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import lift
from .quat import QuaternionLike

#: Samples within this of the surface in q0 (turns within 2e-6 rad of pi) are on it: well above the
#: rounding of single precision, as Blender keys and mathutils give quaternions.
SURFACE = 1e-6
#: How far from unit length a quaternion may be (single precision's rounding, and room to spare).
UNIT_TOLERANCE = 1e-5


@dataclass(frozen=True)
class BallPath:
    """A sampled path of rotations in the rotation ball.

    ``points`` (n, 3): each sample's point, axis times angle, |p| <= pi. ``crossings`` (m,):
    the indices n >= 1 where the path jumps to the antipode between samples n - 1 and n.
    ``exits`` (m, 3): where the path leaves through the surface at each crossing, on the great
    arc of the shortest turn between the two samples; it comes back in at the antipode,
    -exit. ``representatives`` (n, 4): each sample's quaternion with the sign that the point
    stands for (q0 >= 0, or q0 near 0 on the side of the sample before).
    """

    points: np.ndarray
    crossings: np.ndarray
    exits: np.ndarray
    representatives: np.ndarray

    def pieces(self) -> list[np.ndarray]:
        """The path as polylines to draw, split at the crossings: each ends at its exit and the
        next begins at the antipode, [(k, 3) arrays] (one more than the crossings)."""
        starts = [0, *self.crossings.tolist()]
        ends = [*self.crossings.tolist(), len(self.points)]
        pieces = []
        for n, (start, end) in enumerate(zip(starts, ends)):
            parts = [self.points[start:end]]
            if n > 0:
                parts.insert(0, -self.exits[n - 1 : n])
            if n < len(self.crossings):
                parts.append(self.exits[n : n + 1])
            pieces.append(np.concatenate(parts))
        return pieces

    @property
    def contractible(self) -> bool:
        """Whether the path, if it is a loop from the identity, can be shrunk to it: an even
        number of jumps."""
        return len(self.crossings) % 2 == 0


def _signs(q):
    """The sign s_n making s_n q_n each sample's representative: that of q0 off the surface; on
    it (|q0| <= SURFACE) continuity, s_n q_n . s_{n-1} q_{n-1} >= 0, from the last sample off the
    surface before it, or for a path that starts on the surface back from the first after it (a
    path entirely on the surface keeps its first sample as given)."""
    count = len(q)
    off = np.abs(q[:, 0]) > SURFACE
    steps = np.concatenate([[1.0], np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0, -1.0, 1.0)])
    lift = np.cumprod(steps)  # the signs of a continuous lift: lift_n q_n . lift_{n-1} q_{n-1} >= 0
    own = np.where(q[:, 0] > 0.0, 1.0, -1.0)
    indices = np.arange(count)
    if not off.any():
        return lift
    before = np.maximum.accumulate(np.where(off, indices, -1))  # the last sample off the surface, or -1
    after = np.minimum.accumulate(np.where(off, indices, count)[::-1])[::-1]  # the first, or count
    anchor = np.where(before >= 0, before, after)
    return own[anchor] * lift[anchor] * lift


def _points(representatives):
    """p = theta n of each representative r (r0 of either sign within SURFACE): theta =
    2 atan2(|v|, |r0|) <= pi along v = vec(r); the centre for v = 0."""
    vector = representatives[:, 1:]
    sine = np.sqrt(np.einsum("ij,ij->i", vector, vector))
    angle = 2.0 * np.arctan2(sine, np.abs(representatives[:, 0]))
    scale = np.divide(angle, sine, out=np.zeros_like(angle), where=sine > 0.0)
    return scale[:, None] * vector


def _exits(before, after):
    """Where the shortest turn from each representative ``before`` (b0 >= -SURFACE) to the next,
    whose representative ``after`` is on the far side (after . before < 0, a0 > SURFACE), leaves
    the ball: the point with x0 = 0 on the great arc from ``before`` to -``after``, pi times the
    direction of its vector part (a sample on the surface is its own exit)."""
    onward = -after
    x = np.abs(onward[:, :1]) * before + np.maximum(before[:, :1], 0.0) * onward
    vector = x[:, 1:]
    return np.pi * vector / np.sqrt(np.einsum("ij,ij->i", vector, vector))[:, None]


def path(quaternions: Sequence[QuaternionLike] | np.ndarray) -> BallPath:
    """The rotation ball's path of a sampled path of rotations (see the module's docstring): the
    points, the crossings where it jumps to the antipode and their exits.

    ``quaternions`` (n, 4): unit quaternions (w, x, y, z) of either sign, consecutive samples
    less than half a turn apart; ValueError naming the first that is not a unit quaternion (off
    by more than UNIT_TOLERANCE), NaN or infinite, or for anything but numbers of shape (n, 4),
    n >= 1 (``lift.unit_quaternions``). For
    a lift from 1 that ends at the identity rotation the number of crossings is odd exactly when
    it ends at q = -1.
    """
    q = lift.unit_quaternions(quaternions, tolerance=UNIT_TOLERANCE)
    representatives = _signs(q)[:, None] * q
    crossings = np.flatnonzero(np.einsum("ij,ij->i", representatives[1:], representatives[:-1]) < 0.0) + 1
    exits = _exits(representatives[crossings - 1], representatives[crossings]) if len(crossings) else np.zeros((0, 3))
    return BallPath(_points(representatives), crossings, exits, representatives)
