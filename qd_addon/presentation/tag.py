"""The tag of figure 1, a labelled plate at the belt's free end: its size, and the points where
the lesson's pace measures how fast it moves. One source for the add-on's mesh, the pace and the
movies' inset."""

HALF_WIDTH = 1.8  # the plate's half width across the belt, in belt half-widths
LENGTH = 3.0  # the plate's length along the belt, in belt half-widths
DEFAULT_RHO = 0.06  # the belt's default half width, in belt lengths


def speed_points(rho: float = DEFAULT_RHO) -> tuple[tuple[float, float, float], ...]:
    """The belt's free end and the plate's four far and near corners, in the tag's frame (i
    across, k along the belt), for a belt of half width ``rho`` belt lengths."""
    x, z = HALF_WIDTH * rho, LENGTH * rho
    return ((0.0, 0.0, 0.0), (x, 0.0, z), (-x, 0.0, z), (x, 0.0, 0.0), (-x, 0.0, 0.0))
