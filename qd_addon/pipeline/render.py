"""Render quaternion demonstrator movies and stills: the paper's figures, programs, the tour.

    blender -b -P scripts/render_movie.py -- [options]     (a Blender 4.2 or newer)
    python scripts/render_movie.py [options]               (the bpy module)

Builds a demonstrator scene, keys a program (or a preset), and renders it with Cycles,
EEVEE or Workbench: an H.264 movie (--out x.mp4), one still (--out x.png) or numbered PNG
frames (--out a folder). --save-blend writes a baked .blend that stock Blender renders with
no add-on; --frames A:B renders a chunk of the frames. For render farms (docs/farm.md),
--farm-bundle DIR writes an Open Job Description job bundle (`openjd run DIR/template.yaml` runs
it here, `deadline bundle submit DIR` on AWS Deadline Cloud) and --join FRAMES_DIR --out x.mp4
makes the movie, with its subtitles and chapter marks, from a folder of frames that chunks or a
farm's workers rendered.

Outputs never lie: each is rendered under a temporary name (.qd-tmp.*, marked with its machine
and process) beside its final one, checked (a movie decoded for its frame count and size, PNGs
read back whole, a .blend's structure and scenes), and only then renamed over the previous
output, together with the run's other output (--save-blend) once both are checked: a failure
keeps both previous outputs. A whole run into a folder replaces the folder (it must be new or
hold numbered frames only); a chunk (--frames A:B) replaces only its own frame files, so chunks
of one animation fill one folder, at the same time too. A run holds a lock on its outputs
(.qd-lock.*): a second run to the same output is refused, except that chunks share a folder.
Exit status: 0 done; 2 bad input or an output in use (one line naming it, before any work);
1 a failure (one line naming the path and the cause; the previous output is kept); 130 and 143
for SIGINT (Ctrl-C) and SIGTERM (stopped within a frame, the previous output kept; a still
is one frame).
"""

import argparse
import contextlib
import functools
import time
from pathlib import Path

from .. import safe_write, timeline
from ..presentation import captions, pacing, program
from . import cli, farm, output, presets, scene, web
from .cli import Parser, UsageError

PROGRAM = "render_movie.py"
PROGRAM_TOKENS_MAX = program.MAX_TOKENS  # tokens in a --program
ANIMATION_FRAMES_MAX = 36_000  # 20 minutes at 30 frames per second
SAMPLES_MAX = 65_536
SUBTITLES = {"movie": [".vtt", ".srt"], "html": [".vtt"]}  # written beside an output of each kind
BLENDER_WRITES = (".png", ".mp4", ".blend")  # outputs whose temporaries Blender is given
DEFAULTS = {
    "program": "default",
    "engine": "workbench",
    "resolution": "1280x720",
    "fps": 30,
    "quality": "final",
    "out": "renders/qd.mp4",
}


def parse_arguments(argv, prog=PROGRAM):
    """The options of ``argv`` checked before any work (UsageError naming the problem);
    ``prog`` names the command in its usage and help."""
    parser = Parser(
        prog=prog,
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__[__doc__.index("Outputs never lie") :]
        + "\npresets: "
        + "; ".join(f"{p.name}: {p.description}" for p in presets.PRESETS.values()),
    )
    parser.add_argument(
        "--program",
        default=DEFAULTS["program"],
        help="a preset name or a program such as 'i j -k': tokens i, j, k, -i, -j, -k, reset, "
        'trick, pause or pause:SECONDS, hold:AXIS:DEGREES, "caption" (replaces the next '
        'move\'s captions), +"caption" (adds to them) or ="caption" after a move (the state it '
        "reaches, while held); a caption wraps to at most two lines, "
        f"at most {PROGRAM_TOKENS_MAX} tokens "
        f"and {ANIMATION_FRAMES_MAX} frames of animation; default: the tour",
    )
    parser.add_argument(
        "--engine",
        choices=("cycles", "eevee", "workbench"),
        default=DEFAULTS["engine"],
        help="render engine (default workbench: fast on a CPU)",
    )
    parser.add_argument("--resolution", default=DEFAULTS["resolution"], help="WxH (default 1280x720)")
    parser.add_argument("--fps", type=int, default=DEFAULTS["fps"], help="frames per second (default 30)")
    parser.add_argument("--samples", type=int, help=f"render samples, 1 to {SAMPLES_MAX} (default: set by --quality)")
    parser.add_argument(
        "--quality",
        choices=tuple(scene.QUALITIES),
        default=DEFAULTS["quality"],
        help="preview renders at half resolution with fewer samples",
    )
    parser.add_argument(
        "--frames",
        help="A:B, render only frames A to B of the animation (a chunk: into a "
        "folder, it replaces only its own frames)",
    )
    parser.add_argument(
        "--out",
        default=DEFAULTS["out"],
        help="x.mp4 (H.264 movie, x.vtt and x.srt beside it), x.png (one still), a folder "
        "(numbered PNG frames; a whole run replaces the folder) or x.html (a web twin, and x.vtt)",
    )
    parser.add_argument(
        "--live",
        action="store_true",
        help="with an x.html --out: the live page, the demonstrator computed in the browser (keys and "
        "buttons i, j, k, -i, -j, -k, reset, belt trick, hold; a program field), the --program in its field",
    )
    parser.add_argument("--save-blend", type=Path, help="also save the scene, baked for stock Blender")
    farms = parser.add_argument_group("render farms", "see docs/farm.md")
    farms.add_argument(
        "--farm-bundle",
        type=Path,
        metavar="DIR",
        help="instead of rendering, write an Open Job Description job bundle into this folder: the "
        "baked scene, a Render step in chunks and a Join step making --out's NAME.mp4 in DIR/output",
    )
    farms.add_argument(
        "--farm-chunk-size",
        type=int,
        default=10,
        metavar="N",
        help="frames a farm task renders (the bundle's default: 10)",
    )
    farms.add_argument(
        "--join",
        type=Path,
        metavar="FRAMES_DIR",
        help="make the --out movie (.mp4, with .vtt and .srt) from a folder of frames written by chunks "
        "or a farm; the scene options are not used",
    )
    parser.add_argument(
        "--camera",
        choices=("fixed", "orbit"),
        default="fixed",
        help="orbit: the camera swings slowly about the demonstrator while a state is held, "
        "and stands still while it moves (default fixed)",
    )
    parser.add_argument(
        "--axes",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show the i, j, k axes (default: shown; --no-axes hides them)",
    )
    parser.add_argument(
        "--show-frame",
        action="store_true",
        help="draw each belt's frame along its spine (figure 8): tangent, binormal and normal arrows",
    )
    pace = parser.add_argument_group("pace", "seconds (the preset's own pace unless given)")
    default = pacing.Pace()
    for name, text in {
        "multiply": f"each half turn of the tag (a multiplication), eased in and out (default {default.multiply_seconds:g})",
        "hold": f"the state reached, held after each move (default {default.hold_seconds:g})",
        "trick": f"the shortest belt trick (default {default.trick_seconds:g}; never faster than "
        f"{default.trick_speed_ratio:g} times the tag's speed in a turn)",
        "reset": f"the shortest reset (default {default.reset_seconds:g}; never turning faster than a multiplication)",
        "pause": f"a 'pause' token without a duration (default {default.pause_seconds:g})",
    }.items():
        pace.add_argument(f"--{name}-seconds", type=float, help=text)
    lesson = parser.add_argument_group("narration", "a teacher's voice over the lesson")
    lesson.add_argument(
        "--narration",
        type=Path,
        help="a WebVTT file of cues, one a step of the program in order: each step starts at its "
        "cue and lasts at least as long (the state reached is held until the next cue); the "
        "subtitles then carry the narration's text",
    )
    lesson.add_argument(
        "--audio",
        type=Path,
        help=f"a recording ({', '.join(output.AUDIO_SUFFIXES)}) muxed into the movie as AAC from its "
        "first frame; the movie lasts at least as long",
    )
    parser.add_argument(
        "--chapters",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="chapter marks in the movie, one a step (default: on)",
    )
    parser.add_argument("--verbose", action="store_true", help="show Blender's own log lines while rendering")
    parser.add_argument(
        "--still-frame",
        help="with a .png --out: a frame number, or start, middle, end or "
        "best (default: best, the preset's most telling frame)",
    )
    args = parser.parse_args(argv)
    args.resolution = cli.resolution(args.resolution)
    if args.fps < 1 or args.fps > 240:
        raise UsageError(f"--fps must be between 1 and 240, got {args.fps}")
    if args.samples is not None and not 1 <= args.samples <= SAMPLES_MAX:
        raise UsageError(f"--samples must be between 1 and {SAMPLES_MAX}, got {args.samples}")
    tokens = 0 if args.program in presets.PRESETS else len(args.program.split())
    if tokens > PROGRAM_TOKENS_MAX:
        raise UsageError(f"--program has {tokens} tokens, more than the {PROGRAM_TOKENS_MAX} allowed")
    check_captions(args.program, args.resolution)
    if not args.out.strip():
        raise UsageError("--out is empty: give a .mp4 or .png file, or a folder for the frames")
    args.out = Path(args.out)
    args.kind = output.kind_of(args.out)
    _check_farm_arguments(args)
    if args.live and args.kind != "html":
        raise UsageError(f"--live writes a web page: --out {args.out} must be an .html file")
    if args.live and (args.frames or args.save_blend):
        raise UsageError("--live computes the animation in the browser: --frames and --save-blend do not apply")
    args.narration_cues = read_narration(args.narration)
    args.audio_seconds = None
    if args.audio is not None:
        if args.kind != "movie":
            raise UsageError(f"--audio {args.audio}: only a movie (--out x.mp4) carries sound")
        if not output.can_mux_audio():
            raise UsageError(f"--audio {args.audio}: this Blender has no audio library and no ffmpeg to add sound with")
        args.audio_seconds = output.audio_seconds(args.audio)
    if args.kind == "html" and args.frames:  # the web twin (pipeline.web)
        raise UsageError(f"--frames {args.frames}: a web twin ({args.out}) holds the whole animation")
    output.check_writable(args.out)
    if args.save_blend:
        if args.save_blend.suffix != ".blend":
            raise UsageError(f"--save-blend {args.save_blend}: expected a .blend path")
        output.check_writable(args.save_blend)
        if args.kind == "frames" and args.out.resolve() in args.save_blend.resolve().parents:
            raise UsageError(f"--save-blend {args.save_blend}: put it beside the --out folder of frames, not in it")
    args.subtitles = [] if args.live else [args.out.with_suffix(suffix) for suffix in SUBTITLES.get(args.kind, [])]
    check_outputs(args)
    return args


def _check_farm_arguments(args):
    """UsageError unless --join and --farm-bundle come with a movie --out and without --frames."""
    for option, given in (("--join", args.join), ("--farm-bundle", args.farm_bundle)):
        if given is None:
            continue
        if args.kind != "movie":
            raise UsageError(f"{option}: --out must name the movie (x.mp4), got {args.out}")
        if args.frames or args.save_blend or (args.join and args.farm_bundle):
            raise UsageError(f"{option} goes without --frames, --save-blend and the other of --join, --farm-bundle")
    if args.join is not None and not args.join.is_dir():
        raise UsageError(f"--join {args.join}: not a folder of frames")
    if args.farm_bundle is not None:
        if not 1 <= args.farm_chunk_size <= ANIMATION_FRAMES_MAX:
            raise UsageError(
                f"--farm-chunk-size must be between 1 and {ANIMATION_FRAMES_MAX}, got {args.farm_chunk_size}"
            )
        farm.check_bundle_folder(args.farm_bundle)
        output.check_writable(args.farm_bundle)


def check_outputs(args):
    """Before any work: nothing at an output's path that the run would not write there
    (safe_write.NotOurs), a folder of frames that is a link followed to its folder, and every
    path Blender is given within its limit (UsageError)."""
    files = [path for path in (args.out, *args.subtitles, args.save_blend) if path and path.suffix]
    for path in files:
        safe_write.check_in_the_way(path)
    folders = {}
    if args.kind == "frames":
        chunk = frames_asked(args.frames)
        args.out = output.folder_output(args.out, chunk)
        folders[args.out] = args.out if chunk and args.out.is_dir() else args.out.parent
    elif args.kind == "movie":
        folders[args.out.with_suffix("")] = args.out.parent  # its frames, before they are encoded
    output.check_path_lengths([path for path in files if path.suffix in BLENDER_WRITES], folders)


def frames_asked(text):
    """--frames A:B as (A, B), None without it; UsageError for other text."""
    if text is None:
        return None
    try:
        start, end = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--frames must be A:B such as 1:48, got {text!r}") from None
    return start, end


def check_captions(text, resolution):
    """UsageError for a caption of the program ``text`` that cannot wrap to two lines at
    ``resolution`` (a preset's own captions fit; a program that does not parse is reported when
    the scene is built)."""
    if text in presets.PRESETS:
        return
    try:
        moves = program.parse(text)
    except ValueError:
        return
    try:
        timeline.check_captions_fit(moves, resolution)
    except ValueError as error:
        raise UsageError(f"--program: {error}") from None


def read_narration(path):
    """The cues of the --narration WebVTT file (None without one); UsageError naming the problem."""
    if path is None:
        return None
    try:
        cues = captions.parse_webvtt(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise UsageError(f"--narration {path}: cannot read it ({getattr(error, 'strerror', None) or error})") from None
    except ValueError as error:
        raise UsageError(f"--narration {path}: {error}") from None
    if not cues:
        raise UsageError(f"--narration {path}: no cues")
    return cues


def parse_frames(text, first, last):
    """The chunk A:B as a (start, end) pair within first..last; UsageError otherwise."""
    if text is None:
        return first, last
    start, end = frames_asked(text)
    if not first <= start <= end <= last:
        raise UsageError(
            f"--frames {text}: the animation has frames {first} to {last}; need {first} <= A <= B <= {last}"
        )
    return start, end


def still_frame(choice, key_frames, start, end):
    """The frame a --still-frame choice names, within start..end; UsageError otherwise."""
    if choice in key_frames:
        return min(max(key_frames[choice], start), end)
    try:
        frame = int(choice)
    except ValueError:
        raise UsageError(f"--still-frame must be a frame number or start, middle, end, best; got {choice!r}") from None
    if not start <= frame <= end:
        raise UsageError(f"--still-frame {frame} is outside the frames {start} to {end}")
    return frame


def scene_options(args):
    return scene.SceneOptions(
        program=args.program,
        engine=args.engine,
        resolution=args.resolution,
        fps=args.fps,
        quality=args.quality,
        samples=args.samples,
        axes=args.axes,
        camera=args.camera,
        show_frame=args.show_frame,
        even_size=args.kind == "movie",
        multiply_seconds=args.multiply_seconds,
        hold_seconds=args.hold_seconds,
        trick_seconds=args.trick_seconds,
        pause_seconds=args.pause_seconds,
        reset_seconds=args.reset_seconds,
        max_frames=ANIMATION_FRAMES_MAX,
        narration=tuple((cue.start, cue.end) for cue in args.narration_cues or ()),
        at_least_seconds=args.audio_seconds or 0.0,
    )


def outputs(args):
    """The paths a run of the parsed ``args`` writes (each claimed for the run)."""
    return [args.farm_bundle] if args.farm_bundle else [p for p in (args.out, *args.subtitles, args.save_blend) if p]


def check_arguments(argv, prog=PROGRAM):
    """``parse_arguments``, then the program and its pace as the scene's build will take them:
    every bad input found before any work (UsageError); the parsed arguments."""
    args = parse_arguments(argv, prog)
    if args.join is None:
        try:
            scene.preset_and_pace(scene_options(args))
        except ValueError as error:
            raise UsageError(str(error)) from None
    return args


def render(argv, prog=PROGRAM):
    """Build, render and write what ``argv`` asks for, holding the outputs' locks; UsageError for
    bad input, safe_write.OutputInUse if another run holds an output."""
    started = time.monotonic()
    args = parse_arguments(argv, prog)
    subtitles = args.subtitles
    with contextlib.ExitStack() as claims:
        for path in outputs(args):
            claims.enter_context(safe_write.claimed(path, shared=args.kind == "frames" and args.frames is not None))
        claims.enter_context(safe_write.together())
        if args.join:
            claims.enter_context(safe_write.claimed(args.join, shared=True))  # no whole run replaces it meanwhile
            count = farm.join(args.join, args.out, ANIMATION_FRAMES_MAX, verbose=args.verbose)
            print(f"wrote the movie {args.out} ({count} frames from {args.join}) in {time.monotonic() - started:.1f}s")
            return
        try:
            built, preset, animated = scene.build_scene(scene_options(args))
        except ValueError as error:
            raise UsageError(str(error)) from None
        frames = built.frame_end - built.frame_start + 1
        if frames > ANIMATION_FRAMES_MAX:
            raise UsageError(
                f"--program {args.program!r} makes {frames} frames of animation, more than the "
                f"{ANIMATION_FRAMES_MAX} allowed"
            )
        start, end = parse_frames(args.frames, built.frame_start, built.frame_end)
        fps = built.render.fps / built.render.fps_base
        if args.farm_bundle:
            plan = farm.join_plan(built, animated, args.chapters)
            rendered = farm.write_bundle(
                built, plan, args.farm_bundle, args.out.stem, args.farm_chunk_size, args.verbose
            )
            wrote = [f"the job bundle {args.farm_bundle} ({len(rendered)} of {frames} frames to render)"]
        elif args.live:
            web.write_live(built, animated, args.out, "" if args.program in presets.PRESETS else args.program)
            wrote = [f"the live page {args.out}"]
        elif args.kind == "html":  # the web twin (pipeline.web)
            web.write_twin(built, preset, animated, args.out, verbose=args.verbose)
            wrote = [f"the web twin {args.out} with its captions {subtitles[0].name}"]
        elif args.kind == "still":
            frame = still_frame(args.still_frame or "best", presets.key_frames(built, animated, preset), start, end)
            output.render_still(built, frame, args.out, verbose=args.verbose)
            wrote = [f"the still {args.out} (frame {frame})"]
        elif args.kind == "movie":
            chapters = presets.chapters(animated, start, end, fps) if args.chapters else None
            output.render_animation(
                built, start, end, args.out, args.kind, verbose=args.verbose, chapters=chapters, audio=args.audio
            )
            output.write_subtitles(args.out, presets.cues_between(animated, start, end, fps, args.narration_cues))
            wrote = [
                f"the movie {args.out} ({end - start + 1} frames) with its captions "
                f"{' and '.join(path.name for path in subtitles)}"
            ]
        else:
            plan = farm.plan_text(farm.join_plan(built, animated, args.chapters))
            if args.frames is not None:
                farm.check_same_animation(args.out, plan)
            written = output.render_animation(
                built, start, end, args.out, args.kind, whole=args.frames is None, verbose=args.verbose, join_plan=plan
            )
            wrote = [f"{len(written)} frames in {args.out} ({written[0].name} to {written[-1].name})"]
        if args.save_blend:
            output.save_baked(built, args.save_blend)
            wrote.append(f"the baked scene {args.save_blend}")
    print(cli.one_line(f"wrote {' and '.join(wrote)} in {time.monotonic() - started:.1f}s"))


def main(argv, program=PROGRAM):
    """The command: its exit status (see ``cli.run``); ``program`` names it in its messages."""
    return cli.run(program, functools.partial(render, prog=program), argv)
