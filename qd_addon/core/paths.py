"""Unit-quaternion paths drawn on the S^2 slice of S^3 (figures 4, 6 and 7 of the paper).

The paper plots the unit quaternions whose j part is zero: the sphere r^2 + x^2 + z^2 = 1.
``to_slice`` maps a quaternion r + xi + zk to drawing coordinates in the demonstrator's own
frame (section 2.2: i right, j up, k towards the viewer), with the real part standing where j
stands: (x, r, z). So i points right and k towards the viewer, as on the demonstrator's
stand, and 1 is the north pole, -1 the south pole. Paths of the belt trick (and of a belt's geodesic in the i-k plane) lie on the
slice exactly; the unfurling's paths leave it between t = 0 and t = 1 and are drawn by
their projection (the j part dropped), inside the sphere.
"""

import numpy as np

from . import quat
from .belt import geodesic, sample_parameters
from .deformations import finite, trick_axis
from .quat import QuaternionLike, VectorLike


def to_slice(q: QuaternionLike) -> np.ndarray:
    """Drawing coordinates (x, r, z) of quaternions r + xi + yj + zk (..., 4) on the j = 0 slice, in
    the demonstrator's frame (i right, the real part up, k towards the viewer), shape (..., 3)."""
    q = quat.as_quaternion(q)
    return np.stack([q[..., 1], q[..., 0], q[..., 3]], axis=-1)


def _shell_angles(samples):
    """theta from 0 (the outer sphere, the fixed end) to 2 pi (the inner sphere, the tag)."""
    return 2.0 * np.pi * sample_parameters(samples)


def belt_trick_path(t: float, samples: int = 129) -> np.ndarray:
    """The quaternions e^{theta u(t)/2}, theta in [0, 2 pi], that B_t applies shell by shell (figure 4)."""
    return quat.exp(0.5 * _shell_angles(samples)[:, None] * trick_axis(t))


def unfurling_path(s: float, t: float, samples: int = 129) -> np.ndarray:
    """The quaternions e^{theta u(t)/2} e^{s theta k/2} of B_{s,t}, theta in [0, 2 pi] (figure 6)."""
    theta = _shell_angles(samples)[:, None]
    twist = quat.exp(0.5 * finite("s", s) * theta * quat.AXES["k"])
    return quat.mul(quat.exp(0.5 * theta * trick_axis(t)), twist)


def belt_path(w: VectorLike, samples: int = 129) -> np.ndarray:
    """The geodesic gamma(s) = e^{s w} from 1 to q of a belt state (eq. 13, figure 7 right)."""
    return geodesic(w, sample_parameters(samples))
