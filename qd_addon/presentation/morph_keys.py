"""Fewer morph targets: the frames to keep so that linear interpolation between them redraws
every other frame within a tolerance.

A baked belt has one shape per frame; a web player blends morph targets linearly between
keyframes. Keeping frame a and frame b, frame c between them is drawn as
P(c) ~ P(a) + (c - a)/(b - a) (P(b) - P(a)); the error is measured by ``measure(c, points)``,
for example the distance in pixels on the screen between those points and the true ones.
Holds (frames equal to their neighbours) and steady motions collapse to their ends.
"""

from collections.abc import Callable, Sequence

import numpy as np


def interpolation_error(
    positions: Sequence[np.ndarray], a: int, b: int, measure: Callable[[int, np.ndarray], float]
) -> float:
    """The largest error (``measure``) over the frames strictly between keyframes a and b; 0 at
    once for a hold whose frames are one and the same array (a sampler shares it, not copies it)."""
    if b - a < 2 or all(positions[c] is positions[a] for c in range(a + 1, b + 1)):
        return 0.0
    start = np.asarray(positions[a], dtype=float)
    step = np.asarray(positions[b], dtype=float) - start
    return max(measure(c, start + (c - a) / (b - a) * step) for c in range(a + 1, b))


def keyframes(
    positions: Sequence[np.ndarray],
    tolerance: float,
    measure: Callable[[int, np.ndarray], float],
    most: int | None = None,
) -> list[int]:
    """Indices of the frames to keep (the first and the last among them) so that every frame is
    redrawn within ``tolerance`` by linear interpolation between its neighbouring keyframes.

    ``positions``: a sequence of (vertices, 3) arrays, one a frame; ``measure(c, points)``: the
    error of ``points`` drawn for frame c. Each keyframe reaches as far as a doubling then a
    bisection of the span finds (every accepted span is checked), so a long hold costs a few
    checks, not one a frame; one frame at a time is interpolated, whatever the span. With
    ``most``, the search stops as soon as more than ``most`` frames are kept: the list then ends
    at the first frame past the bound.
    """
    count = len(positions)
    if count == 0:
        raise ValueError("keyframes: no frames")
    if not tolerance > 0:
        raise ValueError(f"keyframes: tolerance must be positive, got {tolerance!r}")
    kept, a = [0], 0

    def fits(b):
        return interpolation_error(positions, a, b, measure) <= tolerance

    while a < count - 1 and (most is None or len(kept) <= most):  # each pass moves a forward a frame or more
        good, step = a + 1, 1
        while good < count - 1 and fits(min(a + 2 * step, count - 1)):
            step *= 2
            good = min(a + step, count - 1)
        bad = min(a + 2 * step, count - 1) if good < count - 1 else good
        while bad - good > 1:  # bisection: good fits, bad does not
            middle = (good + bad) // 2
            good, bad = (middle, bad) if fits(middle) else (good, middle)
        kept.append(good)
        a = good
    return kept
