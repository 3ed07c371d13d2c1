"""Render the README's gallery: a small still of each preset, into docs/gallery/.

Run: .venv/bin/python scripts/render_gallery.py [--engine workbench] [--resolution 480x270]
     .venv/bin/python scripts/render_gallery.py --engines-row   (only the row of the three engines)
Each still is rendered by scripts/render_movie.py itself, at the preset's most telling frame.
The engines row is one frame (ENGINES_ROW: holding k, the belt trick under way) in each engine,
Cycles and EEVEE at their final quality's samples, Workbench at the gallery's anti-aliasing, as
engine-workbench.png, engine-cycles.png and engine-eevee.png.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for its packages

from scripts import render_movie
from scripts.qd_pipeline import cli
from scripts.qd_pipeline.engines import ENGINES
from scripts.qd_pipeline.presets import PRESETS

REPO = Path(__file__).resolve().parents[1]

ENGINES_ROW = ("--program", "hold-k", "--still-frame", "130")


def engines_row(resolution, workbench_samples, folder):
    """The same frame in each engine; the first failing status, or 0."""
    for engine in ("workbench", "cycles", "eevee"):
        samples = ["--samples", workbench_samples] if engine == "workbench" else []
        status = render_movie.main(
            [
                *ENGINES_ROW,
                "--engine",
                engine,
                "--quality",
                "final",
                *samples,
                "--resolution",
                resolution,
                "--out",
                str(folder / f"engine-{engine}.png"),
            ]
        )
        if status:
            return status
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", default="workbench", choices=ENGINES)
    parser.add_argument("--resolution", default="480x270")
    parser.add_argument("--samples", default="8", help="Workbench's anti-aliasing samples (default 8)")
    parser.add_argument(
        "--engines-row", action="store_true", help="render only the engines row: the same frame in each engine"
    )
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "gallery")
    args = parser.parse_args(argv)
    if args.engines_row:
        return engines_row(args.resolution, args.samples, args.out)
    for name in PRESETS:
        status = render_movie.main(
            [
                "--program",
                name,
                "--engine",
                args.engine,
                "--resolution",
                args.resolution,
                "--samples",
                args.samples,
                "--out",
                str(args.out / f"{name}.png"),
            ]
        )
        if status:
            return status
    return 0


if __name__ == "__main__":
    cli.exit_with(main())
