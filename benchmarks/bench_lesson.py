"""What the tour costs at final quality, each frame rendered whole against only where it changed
(``qd_addon/pipeline/regions.py``), in each engine.

Run: .venv/bin/python -m benchmarks.bench_lesson [--engines cycles,eevee] [--resolution 1280x720]
     [--frames cycles=16,eevee=3]

For each engine: a chunk of consecutive moving frames of the tour (each unlike the one before)
is rendered twice, whole and as a farm chunk or a local run renders it (the first frame whole,
then regions); the medians of the frames rendered whole and of the frames rendered as regions,
the chunk's cost against the whole frames' (the goal: at most 0.5), and the tour projected: its
count of rendered frames times the whole frame's median, against each rendered frame's planned
fraction (every frame of the tour planned, none rendered) through a line fitted to the chunk's
seconds against the fraction each rendered. Cycles also renders two frames as qd rendered them
before (denoised on the CPU too), for the denoiser's share.
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from qd_addon.pipeline import holds, output, regions, scene


def build(engine, resolution):
    built, _, _ = scene.build_scene(scene.SceneOptions(engine=engine, resolution=resolution, quality="final"))
    output._still_settings(built)
    return built


def moving_stretch(built, count):
    """The rendered frames of the tour, and ``count`` consecutive frames, each unlike the one before
    it, from the tour's first such stretch after its first quarter."""
    frames = list(range(built.frame_start, built.frame_end + 1))
    fresh = holds.distinct_frames(built, frames)
    rendered = [frame for frame, new in zip(frames, fresh) if new]
    for at in range(len(frames) // 4, len(frames) - count):
        if all(fresh[at : at + count]):
            return rendered, frames[at : at + count]
    raise SystemExit(f"the tour has no {count} moving frames in a row")


def planned_fractions(built, rendered):
    """The fraction of each rendered frame of the tour that region rendering renders (planned, not
    rendered), and how many of them render whole."""
    size, previous, fractions = output.render_size(built), None, []
    margin = regions.margin_pixels(size, regions.filter_width(built))
    for frame in rendered:
        built.frame_set(frame)
        state = regions.frame_state(built, bpy.context.evaluated_depsgraph_get(), size)
        decision = regions.plan(previous, state, size, margin, regions.overhead(built))
        fractions.append(1.0 if decision == "whole" else regions.covered(decision, size))
        previous = state
    return fractions


def timed(render, *arguments):
    started = time.perf_counter()
    render(*arguments)
    return time.perf_counter() - started


def whole_seconds(built, frames, folder):
    seconds = []
    for frame in frames:
        built.frame_set(frame)
        seconds.append(timed(output._render_to, built, folder / f"whole_{frame}.png"))
    return seconds


def region_seconds(built, frames, folder):
    """Seconds and the fraction rendered of each frame rendered as a chunk renders them."""
    seconds, fractions = [], []
    with regions.Regions(built, output.render_size(built)) as renderer:
        for frame in frames:
            built.frame_set(frame)
            seconds.append(timed(renderer.render, folder / f"region_{frame}.png", output._render_to))
            fractions.append(renderer.fraction)
    return seconds, fractions


def worst_differences(frames, folder):
    """The largest mean and 99.9th percentile, in 255ths, of the difference between each frame
    rendered as regions and rendered whole (the test suite's bounds: 1 and 16)."""
    found = []
    for frame in frames:
        region, whole = (regions.read_pixels(folder / f"{kind}_{frame}.png")[..., :3] for kind in ("region", "whole"))
        difference = np.abs(region - whole).max(axis=2) * 255
        found.append((difference.mean(), np.percentile(difference, 99.9)))
    return tuple(max(values) for values in zip(*found))


def hours(seconds):
    return f"{seconds / 3600:5.2f} h"


def measure(engine, resolution, count, folder):
    built = build(engine, resolution)
    rendered, stretch = moving_stretch(built, count)
    tour = planned_fractions(built, rendered)
    whole = whole_seconds(built, stretch, folder)
    chunk, fractions = region_seconds(built, stretch, folder)
    slope, intercept = np.polyfit(fractions, chunk, 1) if len(set(fractions)) > 1 else (0.0, chunk[0])
    whole_median = statistics.median(whole)
    region_median = statistics.median(chunk[1:]) if len(chunk) > 1 else float("nan")
    tour_whole = whole_median * len(rendered)
    tour_region = sum(max(intercept + slope * fraction, 0.0) for fraction in tour)
    print(
        f"{engine:7s} {resolution[0]}x{resolution[1]} frames {stretch[0]}-{stretch[-1]}: whole median "
        f"{whole_median:6.1f} s, region median {region_median:6.1f} s (rendered fraction median "
        f"{statistics.median(fractions[1:] or [1.0]):.2f}); the chunk of {count} {sum(chunk):7.1f} s against "
        f"{sum(whole):7.1f} s whole: {sum(chunk) / sum(whole):.2f} (target: at most 0.50)",
        flush=True,
    )
    print(
        f"{engine:7s} the tour: {len(rendered)} rendered frames, {sum(f == 1.0 for f in tour)} of them whole "
        f"under regions, mean fraction {statistics.fmean(tour):.2f}; whole {hours(tour_whole)}, regions "
        f"{hours(tour_region)}, ratio {tour_region / tour_whole:.2f}"
        + (" (target for Cycles: under 2 h)" if engine == "cycles" else ""),
        flush=True,
    )
    mean, high = worst_differences(stretch, folder)
    print(
        f"{engine:7s} regions against whole frames: mean difference at most {mean:.2f}/255, 99.9th percentile {high:.0f}/255"
    )
    if engine == "cycles":
        built.cycles.use_denoising = True  # as qd rendered on the CPU before
        before = whole_seconds(built, stretch[:2], folder)
        print(f"{engine:7s} denoised whole (the old CPU default) median {statistics.median(before):6.1f} s", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", default="cycles,eevee")
    parser.add_argument("--resolution", default="1280x720")
    parser.add_argument("--frames", default="cycles=16,eevee=3", help="the chunk's length in each engine")
    args = parser.parse_args(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:])
    resolution = tuple(int(side) for side in args.resolution.split("x"))
    counts = dict((name, int(count)) for name, count in (item.split("=") for item in args.frames.split(",")))
    with tempfile.TemporaryDirectory() as folder:
        for engine in args.engines.split(","):
            measure(engine, resolution, counts[engine], Path(folder))


if __name__ == "__main__":
    main()
