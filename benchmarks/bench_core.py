"""Cost of the per-frame and per-tick core calls: belt_vertices and Demonstrator.step.

Run: .venv/bin/python -m benchmarks.bench_core
Prints medians of repeated timings, measured side by side in this one run. Targets
(issue 2): belt_vertices at most 40 us at 256 samples, growing linearly beyond.
"""

import statistics
import timeit

import numpy as np

from qd_addon.core import Demonstrator, belt_vertices
from qd_addon.presentation.program import run_program


def median_us(function, number, repeat=15):
    return statistics.median(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


def bench_belt():
    w = np.array([0.3, -1.2, 2.0])
    print("belt_vertices (exact spine), median per call")
    print(f"{'samples':>8} {'new array':>12} {'out=':>12} {'per sample':>12} {'vs 256':>8}")
    base = None
    for samples in (256, 1024, 4096, 16384):
        out = np.empty((2 * samples, 3), dtype=np.float32)
        number = max(20, 200_000 // samples)
        fresh = median_us(lambda samples=samples: belt_vertices(w, samples), number)
        reused = median_us(lambda samples=samples, out=out: belt_vertices(w, samples, out=out), number)
        base = base or fresh
        print(
            f"{samples:>8} {fresh:>10.1f}us {reused:>10.1f}us {1000 * fresh / samples:>10.1f}ns {fresh / base:>7.2f}x"
        )
    euler = median_us(lambda: belt_vertices(w, 256, method="euler"), 2000)
    print(f"euler spine at 256 samples: {euler:.1f}us")


def bench_step():
    def hold(axis, start):
        demonstrator = Demonstrator()
        run_program(demonstrator, start)
        return lambda: demonstrator.step(axis)

    def regulated():
        """A step from 1e-3 off the k axis near -1: the swing needs the bisection on lambda."""
        return Demonstrator.from_geodesic([1e-3, 0.0, np.pi - 0.01]).step("k")

    def slide():
        """A step of the belt trick at -1 (k k, then k held): the geodesic slides, the tag stays."""
        return Demonstrator.from_geodesic([0.0, 0.0, np.pi]).step("k")

    print("\nDemonstrator.step, median per tick")
    cases = {
        "holding k from 1 (no regulation)": hold("k", ""),
        "holding j from i (mostly unregulated)": hold("j", "i"),
        "one regulated step near -1 (bisection)": regulated,
        "one belt-trick step at -1 (slide)": slide,
        "Demonstrator.from_geodesic alone (overhead of the two above)": lambda: Demonstrator.from_geodesic(
            [0.0, 0.0, np.pi]
        ),
    }
    for name, tick in cases.items():
        print(f"  {name:<62} {median_us(tick, 300):8.1f}us")


if __name__ == "__main__":
    bench_belt()
    bench_step()
