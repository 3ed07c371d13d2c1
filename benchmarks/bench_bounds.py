"""Worst cases of the stated bounds: the demonstrator's time and memory at the smallest settings,
and a web twin at the pipeline's 36,000-frame limit.

Run: .venv/bin/python -m benchmarks.bench_bounds [--twin]
For each operation: its stated bound, the steps it took, the wall time of one run and, in a
second run under tracemalloc (which slows it), the peak memory its states hold. The worst multiplication has the smallest epsilon
and s_max, runs by nearly -1 (the longest geodesic) past a point that misses -1 by 1e-4,
where every step near -1 needs the bisection on lambda. The worst holds are the longest
that MAX_STEPS allows: at the largest epsilon and smallest s_max (the most passages by -1
per step, each mostly regulated steps) and at the default settings.
"""

import math
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from qd_addon.core import demonstrator as dm
from qd_addon.core import quat
from qd_addon.presentation.program import run_program

REPOSITORY = Path(__file__).resolve().parents[1]


def near_miss(delta, before, **settings):
    """A demonstrator whose tag, turned about k by the exponent ``before``, passes delta from -1."""
    q0 = quat.mul(-quat.exp([delta, 0.0, 0.0]), quat.exp([0.0, 0.0, -before]))
    return dm.Demonstrator.from_geodesic(quat.log(q0), **settings)


def measure(label, prepare):
    """``prepare()`` returns (stated bound, the operation) on a fresh demonstrator."""
    bound, operation = prepare()
    start = time.perf_counter()
    steps = len(operation())
    seconds = time.perf_counter() - start
    _, operation = prepare()
    tracemalloc.start()
    operation()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"{label:<58} {bound:>7} {steps:>7} {seconds:>8.2f}s {peak / 2**20:>7.1f}MB")


def longest_turn(demonstrator):
    """The largest turn whose stated bound is within MAX_STEPS (bisection on the bound)."""
    low, high = 1e-6, 2.0 * demonstrator.epsilon * dm.MAX_STEPS
    while high - low > 1e-6:
        middle = 0.5 * (low + high)
        fits = demonstrator.max_steps_for_turn(middle) <= dm.MAX_STEPS
        low, high = (middle, high) if fits else (low, middle)
    return low


TWIN_PROGRAM = "i pause:599 pause:595"  # one move, then held: 35,989 frames at 30 fps, within the morph-target bound
TWIN_SECONDS, TWIN_MEGABYTES = 600, 2048  # the stated bound for a twin at the frame limit


def twin_at_the_frame_limit():
    """A web twin of TWIN_PROGRAM through the command line, in a process of its own: its wall
    time and peak resident memory against the stated bound."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "scripts/render_movie.py", "--resolution", "64x36", "--program", TWIN_PROGRAM]
        start = time.perf_counter()
        subprocess.run([*command, "--out", f"{folder}/twin.html"], check=True, capture_output=True, cwd=REPOSITORY)
        seconds = time.perf_counter() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    megabytes, processor = usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime
    met = "met" if seconds <= TWIN_SECONDS and megabytes <= TWIN_MEGABYTES else "missed"
    print(
        f"web twin of {TWIN_PROGRAM!r}: {seconds:.0f}s wall, {processor:.0f}s of processor "
        f"(bound {TWIN_SECONDS}s wall), {megabytes:.0f}MB peak (bound {TWIN_MEGABYTES}MB): {met}"
    )


def main():
    if "--twin" in sys.argv[1:]:
        twin_at_the_frame_limit()
        return
    print(
        f"MIN_EPSILON {dm.MIN_EPSILON}, MAX_EPSILON {dm.MAX_EPSILON}, MIN_S_MAX {dm.MIN_S_MAX}, "
        f"MAX_STEPS {dm.MAX_STEPS}"
    )
    print(f"{'operation':<58} {'bound':>7} {'steps':>7} {'time':>9} {'states':>9}")
    smallest = dict(epsilon=dm.MIN_EPSILON, s_max=dm.MIN_S_MAX)
    g = quat.exp([0.0, 0.0, math.pi - 1e-9])

    def multiplication(mode):
        demonstrator = near_miss(1e-4, 0.3, belt_trick=mode, **smallest)
        return demonstrator.max_steps_for_multiplication(g), lambda: demonstrator.multiply_by(g)

    def belt_trick():
        demonstrator = dm.Demonstrator(**smallest)
        run_program(demonstrator, "k k")
        return demonstrator.belt_trick_steps(), demonstrator.belt_trick

    def turning(settings):
        demonstrator = dm.Demonstrator.from_geodesic([0.4, -1.1, 0.9], **settings)
        turn = longest_turn(demonstrator)
        return demonstrator.max_steps_for_turn(turn), lambda: demonstrator.turn("j", turn)

    for mode in dm.BELT_TRICK_MODES:
        measure(f"multiply_by(nearly -1), smallest settings, {mode}", lambda mode=mode: multiplication(mode))
    measure("belt_trick() at the smallest s_max", belt_trick)
    for settings in (dict(epsilon=dm.MAX_EPSILON, s_max=dm.MIN_S_MAX), smallest, {}):
        name = ", ".join(f"{key} {value}" for key, value in settings.items()) or "default settings"
        turn = longest_turn(dm.Demonstrator(**settings))
        measure(f"turn('j', {turn:.1f}), {name}", lambda settings=settings: turning(settings))


if __name__ == "__main__":
    main()
