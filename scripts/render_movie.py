"""Render quaternion demonstrator movies and stills: the paper's figures, programs, the tour.

    blender -b -P scripts/render_movie.py -- [options]     (a Blender 4.2 or newer)
    python scripts/render_movie.py [options]               (the bpy module)

Builds a demonstrator scene, keys a program (or a preset), and renders it with Cycles,
EEVEE or Workbench: an H.264 movie (--out x.mp4), one still (--out x.png) or numbered PNG
frames (--out a folder). --save-blend writes a baked .blend that stock Blender renders with
no add-on (for render farms); --frames A:B renders a chunk of the frames.
Bad input prints one line naming it and exits with status 2.
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: Blender's -P does not add it

from scripts.qd_pipeline import cli, output, presets, scene, web  # noqa: E402
from scripts.qd_pipeline.cli import Parser, UsageError  # noqa: E402

PROGRAM = "render_movie.py"
DEFAULTS = {"program": "default", "engine": "workbench", "resolution": "1280x720", "fps": 30,
            "quality": "final", "out": "renders/qd.mp4"}


def parse_arguments(argv):
    parser = Parser(prog=PROGRAM, description=__doc__.splitlines()[0],
                    formatter_class=argparse.RawDescriptionHelpFormatter,
                    epilog="presets: " + "; ".join(f"{p.name}: {p.description}" for p in presets.PRESETS.values()))
    parser.add_argument("--program", default=DEFAULTS["program"],
                        help="a preset name or tokens such as 'i j -k' (i, j, k, -i, -j, -k, reset); "
                             "default: the tour")
    parser.add_argument("--engine", choices=("cycles", "eevee", "workbench"), default=DEFAULTS["engine"],
                        help="render engine (default workbench: fast on a CPU)")
    parser.add_argument("--resolution", default=DEFAULTS["resolution"], help="WxH (default 1280x720)")
    parser.add_argument("--fps", type=int, default=DEFAULTS["fps"], help="frames per second (default 30)")
    parser.add_argument("--samples", type=int, help="render samples (default: set by --quality)")
    parser.add_argument("--quality", choices=tuple(scene.QUALITIES), default=DEFAULTS["quality"],
                        help="preview renders at half resolution with fewer samples")
    parser.add_argument("--frames", help="A:B, render only frames A to B of the animation (a chunk)")
    parser.add_argument("--out", default=DEFAULTS["out"],
                        help="x.mp4 (H.264 movie), x.png (one still), a folder (numbered PNG frames) or "
                             "x.html (a web twin, and x.vtt)")
    parser.add_argument("--save-blend", type=Path, help="also save the scene, baked for stock Blender")
    parser.add_argument("--axes", action=argparse.BooleanOptionalAction, default=True,
                        help="show the i, j, k axes (default: shown; --no-axes hides them)")
    parser.add_argument("--still-frame", help="with a .png --out: a frame number, or start, middle, end or "
                                              "best (default: best, the preset's most telling frame)")
    args = parser.parse_args(argv)
    args.resolution = cli.resolution(args.resolution)
    if args.fps < 1 or args.fps > 240:
        raise UsageError(f"--fps must be between 1 and 240, got {args.fps}")
    if args.samples is not None and args.samples < 1:
        raise UsageError(f"--samples must be positive, got {args.samples}")
    args.out = Path(args.out)
    args.kind = output.kind_of(args.out)
    if args.kind == "html" and args.frames:  # the web twin (qd_pipeline.web)
        raise UsageError(f"--frames {args.frames}: a web twin ({args.out}) holds the whole animation")
    output.check_writable(args.out)
    if args.save_blend:
        if args.save_blend.suffix != ".blend":
            raise UsageError(f"--save-blend {args.save_blend}: expected a .blend path")
        output.check_writable(args.save_blend)
    return args


def parse_frames(text, first, last):
    """The chunk A:B as a (start, end) pair within first..last; UsageError otherwise."""
    if text is None:
        return first, last
    try:
        start, end = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--frames must be A:B such as 1:48, got {text!r}") from None
    if not first <= start <= end <= last:
        raise UsageError(f"--frames {text}: the animation has frames {first} to {last}; need {first} <= A <= B "
                         f"<= {last}")
    return start, end


def still_frame(choice, key_frames, start, end):
    """The frame a --still-frame choice names, within start..end; UsageError otherwise."""
    if choice in key_frames:
        return min(max(key_frames[choice], start), end)
    try:
        frame = int(choice)
    except ValueError:
        raise UsageError(f"--still-frame must be a frame number or start, middle, end, best; got {choice!r}") \
            from None
    if not start <= frame <= end:
        raise UsageError(f"--still-frame {frame} is outside the frames {start} to {end}")
    return frame


def scene_options(args):
    return scene.SceneOptions(program=args.program, engine=args.engine, resolution=args.resolution, fps=args.fps,
                              quality=args.quality, samples=args.samples, axes=args.axes,
                              even_size=args.kind == "movie")


def render(argv):
    """Build, render and write what ``argv`` asks for; UsageError for bad input."""
    started = time.monotonic()
    args = parse_arguments(argv)
    try:
        built, preset = scene.build_scene(scene_options(args))
    except ValueError as error:
        raise UsageError(str(error)) from None
    start, end = parse_frames(args.frames, built.frame_start, built.frame_end)
    if args.kind == "html":  # the web twin (qd_pipeline.web)
        written = web.write_twin(built, preset, args.out)
    elif args.kind == "still":
        frame = still_frame(args.still_frame or "best", presets.key_frames(built, preset), start, end)
        written = output.render_still(built, frame, args.out)
    else:
        written = output.render_animation(built, start, end, args.out, args.kind)
    if args.save_blend:
        output.save_baked(built, args.save_blend)
    names = written if len(written) <= 3 else [f"{len(written)} frames in {args.out}"]
    saved = [args.save_blend] if args.save_blend else []
    print(f"wrote {', '.join(map(str, names + saved))} in {time.monotonic() - started:.1f}s")


def main(argv):
    """The command: its exit status (see ``cli.run``)."""
    return cli.run(PROGRAM, render, argv)


if __name__ == "__main__":
    cli.exit_with(main(cli.command_line_arguments()))
