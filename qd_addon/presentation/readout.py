"""The readout: the demonstrator's state as text, as the paper's qd printed it (section 4.1).

The first line is the tag's quaternion q = e^w, the second its exponential form (eq. 5-6).
"""

from ..core import quat
from ..core.quat import VectorLike


def readout_text(w: VectorLike, angles: str = "radians") -> str:
    """'q = r + xi + yj + zk' and, indented below it, e^{(theta/2)u} (its angle in ``angles``:
    ``quat.format_exponential``), for the belt state w."""
    return f"q = {quat.format_quaternion(quat.exp_of_floats(w))}\n    {quat.format_exponential(w, angles=angles)}"
