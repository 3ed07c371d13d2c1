"""Time of one sphere-traced frame of the unfurling (appendix, eq. 21-32) at 320x240.

Run: .venv/bin/python -m benchmarks.bench_sphere_tracing
Target (the sphere tracing issue): at most 60 s for a 320x240 frame on 2 cores. Prints the
best of three runs for each of a few states, with the number of pixels on the belt.
"""

import functools
import time

import numpy as np

from qd_addon.core import sphere_tracing as st
from qd_addon.core.deformations import lipschitz_bound, lipschitz_constant

WIDTH, HEIGHT, R0, TARGET = 320, 240, 0.25, 60.0


def best_time(function, repeat=3):
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - started)
    return min(times), result


def main():
    print(
        f"sphere tracing {WIDTH}x{HEIGHT}, r0 = {R0}, L = {lipschitz_constant(R0):.3f} "
        f"(eq. 32: {lipschitz_bound(R0):.3f})"
    )
    worst = 0.0
    for s, t in [(1.0, 0.5), (0.3, 0.0), (1.0, 0.0), (-1.0, 0.0)]:
        seconds, (_, hit) = best_time(functools.partial(st.render, s, t, R0, WIDTH, HEIGHT))
        worst = max(worst, seconds)
        print(f"(s, t) = ({s:4.1f}, {t:3.1f}): {seconds:6.2f} s, {np.count_nonzero(hit):5d} pixels on the belt")
    print(f"slowest frame {worst:.2f} s: {'within' if worst <= TARGET else 'OVER'} the {TARGET:.0f} s target")


if __name__ == "__main__":
    main()
