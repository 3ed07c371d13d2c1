"""What the pacing costs: frames, distinct frames (a hold repeats the frame before), the belt
trick's length and the tag's speeds, for programs at the default Pace (or --fps, --multiply).

Run: .venv/bin/python -m benchmarks.bench_pacing [--fps 30] [--multiply 1.3] [program ...]
Issue 13's targets: each trick >= 2 s; the tag's fastest trick frame <= 3x its fastest turning
frame; a hold of >= 0.5 s at each state reached; the tour within the render budget (distinct
frames times the seconds a frame takes to render).
"""

import argparse

import numpy as np

from qd_addon.presentation.pacing import Pace, reference_speeds, schedule, tag_speeds
from qd_addon.presentation.program import parse

PROGRAMS = (
    "hold:k:720",
    "i j -k",
    "k k trick",
    "i reset j reset k reset i j k hold:k:360",
    "i reset j reset k reset i j k reset hold:k:720",
)


def report(program, pace):
    result = schedule(parse(program), pace)
    speeds = tag_speeds(result.w, pace.tag_points)
    trick = np.zeros(len(speeds), dtype=bool)
    tricks = [(a, b) for segment in result.segments for a, b in segment.tricks]
    for a, b in tricks:
        trick[a - 1 : b - 1] = True
    holds = [(segment.end - segment.still) / pace.fps for segment in result.segments]
    turning = speeds[~trick].max() if (~trick).any() else 0.0
    line = (
        f"{program!r}: {result.frames} frames ({result.seconds:.1f} s), {int(result.distinct().sum())} distinct; "
        f"shortest hold {min(holds):.2f} s"
    )
    if tricks:
        line += (
            f"; tricks {', '.join(f'{(b - a) / pace.fps:.2f} s' for a, b in tricks)}, fastest trick frame "
            f"{speeds[trick].max():.4f} = {speeds[trick].max() / turning:.2f}x the fastest turning frame"
        )
    print(line)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--multiply", type=float, default=Pace().multiply_seconds)
    parser.add_argument("programs", nargs="*", default=PROGRAMS)
    args = parser.parse_args()
    pace = Pace(fps=args.fps, multiply_seconds=args.multiply)
    slower, faster = reference_speeds(pace)
    print(f"{pace}\nfastest multiplication frame: 1 k {slower:.4f}, 1 i {faster:.4f} belt lengths")
    for program in args.programs:
        report(program, pace)


if __name__ == "__main__":
    main()
