"""Render the README's gallery: a small still of each preset, into docs/gallery/.

Run: .venv/bin/python scripts/render_gallery.py [--engine workbench] [--resolution 480x270]
Each still is rendered by scripts/render_movie.py itself, at the preset's most telling frame.
"""

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the repository, for its packages

from scripts import render_movie  # noqa: E402
from scripts.qd_pipeline import cli  # noqa: E402
from scripts.qd_pipeline.presets import PRESETS  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", default="workbench", choices=("cycles", "eevee", "workbench"))
    parser.add_argument("--resolution", default="480x270")
    parser.add_argument("--samples", default="8", help="Workbench's anti-aliasing samples (default 8)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "gallery")
    args = parser.parse_args(argv)
    for name in PRESETS:
        status = render_movie.main(["--program", name, "--engine", args.engine, "--resolution", args.resolution,
                                    "--samples", args.samples, "--out", str(args.out / f"{name}.png")])
        if status:
            return status
    return 0


if __name__ == "__main__":
    cli.exit_with(main())
