"""Where a demonstrator is seen from: the paper's eyepoint, "somewhere in the positive j-k
quadrant" (section 2.2), above and in front of the belt, which lies along +k from the fixed end.

The paper's frame has i right, j up and k towards the viewer; Blender's world has z up, so a
demonstrator's root maps the paper's i, j, k onto Blender's x, z and -y (``paper_to_world``).
The movies' camera and the viewport's framing both start from here.
"""

import math

ELEVATION = 0.48  # radians above the i-k plane, towards +j
AZIMUTH = 0.28  # radians from +k towards +i: the tag's labels and the belt's two faces both read


def paper_to_world(point: tuple[float, float, float]) -> tuple[float, float, float]:
    """The paper's (i, j, k) in Blender's world for a root at the origin: i -> x, j -> z, k -> -y."""
    x, y, z = point
    return (x, -z, y)


def direction(elevation: float = ELEVATION, azimuth: float = AZIMUTH) -> tuple[float, float, float]:
    """The unit vector from what is looked at towards the eye, in the paper's frame."""
    return (
        math.cos(elevation) * math.sin(azimuth),
        math.sin(elevation),
        math.cos(elevation) * math.cos(azimuth),
    )
