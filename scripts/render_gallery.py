"""Render the README's gallery: a still of each preset, into docs/gallery/.

Run: .venv/bin/python scripts/render_gallery.py [--engine workbench] [--resolution 1280x720]
     [--shown 640x360]
     .venv/bin/python scripts/render_gallery.py --engines-row   (only the row of the three engines)
Each still is rendered by scripts/render_movie.py itself, at the preset's most telling frame
(``follow``: two, for docs/animators.md), at the movies' resolution (the texts and the inset
sized as a movie shows them), then scaled down to --shown (each pixel the mean of the block it
covers) so the repository stays small.
The engines row is one frame (ENGINES_ROW: holding k, halfway through the belt trick) in each engine,
Cycles and EEVEE at their final quality's samples, Workbench at the gallery's anti-aliasing, as
engine-workbench.png, engine-cycles.png and engine-eevee.png.
     .venv/bin/python scripts/render_gallery.py --web   (only the web pages' screenshots)
The web pages, written by render_movie.py and shown in headless Chromium (the browser tests'
client, tests/web/browser.py): the tour's lesson page at its belt trick (web-twin.png) and at
600x900 taken over after j (web-narrow.png), the live page after pressing i (live.png), each
screenshot at 1280x720 (600x900) scaled down by --shown's factor.
"""

import runpy
import sys
import tempfile
from pathlib import Path

import numpy as np

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.pipeline import cli, presets, regions
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.engines import ENGINES
from qd_addon.pipeline.presets import PRESETS

REPO = Path(__file__).resolve().parents[1]

ENGINES_ROW = ("--program", "hold-k", "--still-frame", "trick")


def follow_after():
    """The frame in the middle of the follow preset's hold after the short way round."""
    pace = presets.pace_for(PRESETS["follow"], 30)
    (start, end), *_ = [(a, b) for _, caption, a, b in presets.follow_timing(pace) if "shows 60" in caption]
    return str((start + end) // 2)


# Presets shown by other stills than the one at their best frame: (file name, frame)
STILLS = {
    "follow": (("follow-before", "best"), ("follow-after", follow_after())),  # the flip's hold, the short way's
    "ball": (("ball", "best"), ("ball-end", "end")),  # one jump at q = -1; two at q = 1
}


def scaled_down(rgb, factor):
    """An (h, w, 3) image ``factor`` times smaller each way, each pixel the mean of its block."""
    height, width, _ = rgb.shape
    return rgb.reshape(height // factor, factor, width // factor, factor, 3).mean(axis=(1, 3))


def read_rgb(path):
    """A PNG's RGB (row 0 at the top) through Blender's own reader."""
    return regions.read_pixels(path)[::-1, :, :3].astype(np.float64)


def render_still(arguments, out, factor):
    """``render_movie.py`` with ``arguments`` into a temporary still, scaled down by ``factor``
    into ``out``; its status."""
    with tempfile.TemporaryDirectory() as folder:
        full = Path(folder) / out.name
        status = render_movie.main([*arguments, "--out", str(full)])
        if not status:
            shown = scaled_down(read_rgb(full), factor)
            cli.write_png_atomically(out, shown)
            print(f"wrote {out} ({shown.shape[1]}x{shown.shape[0]})")
        return status


def engines_row(resolution, factor, workbench_samples, folder):
    """The same frame in each engine; the first failing status, or 0."""
    for engine in ("workbench", "cycles", "eevee"):
        samples = ["--samples", workbench_samples] if engine == "workbench" else []
        arguments = [*ENGINES_ROW, "--engine", engine, "--quality", "final", *samples, "--resolution", resolution]
        status = render_still(arguments, folder / f"engine-{engine}.png", factor)
        if status:
            return status
    return 0


WEB_LIVE_PROGRAM = "i j k reset hold:k:720"


def cue_start(page, words):
    """When the first caption of the lesson page ``page`` that holds ``words`` starts, in seconds."""
    from qd_addon.exports import web_twin
    from qd_addon.presentation import captions

    cues = captions.parse_subtitles(web_twin.read_page(page.read_text(encoding="utf-8"))[3])
    return next(cue.start for cue in cues if words in cue.text) / 1000


def web_screenshots(folder, factor):
    """The web pages' screenshots (see the module docstring); 0, or the first failing status."""
    from tests.web.browser import Browser  # the browser tests' DevTools client: the standard library only

    with tempfile.TemporaryDirectory() as work:
        lesson, live = Path(work) / "lesson.html", Path(work) / "live.html"
        for arguments in (["--out", str(lesson)], ["--live", "--program", WEB_LIVE_PROGRAM, "--out", str(live)]):
            status = render_movie.main(arguments)
            if status:
                return status
        shots = (  # (page, size, name, the caption to show the lesson at, a program to take over with)
            (lesson, (1280, 720), "web-twin", "belt trick:", None),
            (lesson, (600, 900), "web-narrow", "carry no sign", None),
            (live, (1280, 720), "live", None, "i"),
        )
        for page, size, name, caption, program in shots:
            browser = Browser(*size)
            try:
                browser.open(page.as_uri())
                if caption is not None:
                    browser.evaluate(f"window.qd.lesson.seek({cue_start(lesson, caption) + 0.4})")
                if program is not None:
                    browser.evaluate(f"window.qd.live.run({program!r})")
                browser.evaluate("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
                shot = Path(work) / f"{name}.png"
                browser.screenshot(str(shot))
            finally:
                browser.close()
            shown = scaled_down(read_rgb(shot), factor)
            cli.write_png_atomically(folder / f"{name}.png", shown)
            print(f"wrote {folder / name}.png ({shown.shape[1]}x{shown.shape[0]})")
    return 0


def parse_arguments(argv):
    parser = cli.Parser(prog="render_gallery.py", description=__doc__.splitlines()[0])
    parser.add_argument("--engine", default="workbench", choices=ENGINES)
    parser.add_argument("--resolution", default="1280x720", help="rendered at (default 1280x720, the movies')")
    parser.add_argument("--shown", default="640x360", help="written at: --resolution divided evenly (default 640x360)")
    parser.add_argument("--samples", default="8", help="Workbench's anti-aliasing samples (default 8)")
    parser.add_argument(
        "--engines-row", action="store_true", help="render only the engines row: the same frame in each engine"
    )
    parser.add_argument(
        "--web", action="store_true", help="only the web pages' screenshots, in headless Chromium (tests/web's client)"
    )
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "gallery")
    args = parser.parse_args(argv)
    rendered, shown = cli.resolution(args.resolution), cli.resolution(args.shown, example="640x360")
    factors = {a / b for a, b in zip(rendered, shown)}
    if len(factors) != 1 or not factors.pop().is_integer():
        raise cli.UsageError(f"--shown {args.shown} must divide --resolution {args.resolution} evenly, such as 640x360")
    args.factor = rendered[0] // shown[0]
    return args


def gallery(argv):
    args = parse_arguments(argv)
    if args.engines_row:
        return engines_row(args.resolution, args.factor, args.samples, args.out)
    if args.web:
        return web_screenshots(args.out, args.factor)
    for name in PRESETS:
        arguments = [
            "--program",
            name,
            "--engine",
            args.engine,
            "--resolution",
            args.resolution,
            "--samples",
            args.samples,
        ]
        for still, frame in STILLS.get(name, ((name, "best"),)):
            status = render_still([*arguments, "--still-frame", frame], args.out / f"{still}.png", args.factor)
            if status:
                return status
    return 0


def main(argv=None):
    """The command: its exit status (see ``cli.run``)."""
    return cli.run("render_gallery.py", gallery, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    cli.exit_with(main())
