"""Where a demonstrator is seen from: the paper's eyepoint, "somewhere in the positive j-k
quadrant" (section 2.2), above and in front of the belt, which lies along +k from the fixed end.

The paper's frame has i right, j up and k towards the viewer; Blender's world has z up, so a
demonstrator's root maps the paper's i, j, k onto Blender's x, z and -y (``paper_to_world``).
The movies' camera and the viewport's framing both start from here.
"""

import math

ELEVATION = 0.48  # radians above the i-k plane, towards +j
AZIMUTH = 0.28  # radians from +k towards +i: the tag's labels and the belt's two faces both read
# The rotation ball's own eyepoint (beside the belt in the movies and the pages), in the positive
# j-k quadrant as the paper's is, turned further towards +i and lower: its axes stand apart in the
# picture (i to the right, j up, k down to the left, each at least three quarters of its length).
BALL_ELEVATION, BALL_AZIMUTH = 0.45, 0.75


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


def view_axes(
    elevation: float = ELEVATION, azimuth: float = AZIMUTH
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """The view from the eyepoint at (elevation, azimuth) as unit vectors in the paper's frame:
    the picture's right, its up (the paper's j, square to the line of sight) and the direction
    towards the eye (``direction``). A point p is seen at (right . p, up . p)."""
    towards = direction(elevation, azimuth)
    raw = (-towards[1] * towards[0], 1.0 - towards[1] * towards[1], -towards[1] * towards[2])
    size = math.sqrt(sum(c * c for c in raw))
    up = (raw[0] / size, raw[1] / size, raw[2] / size)
    right = (
        up[1] * towards[2] - up[2] * towards[1],
        up[2] * towards[0] - up[0] * towards[2],
        up[0] * towards[1] - up[1] * towards[0],
    )
    return right, up, towards
