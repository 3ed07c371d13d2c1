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
Inputs are never outputs: a --narration, --audio or join plan that is one of the run's outputs
(by any name), or lies in a folder the run writes, is refused; each is a regular file within
its bound. Without --out, the movie is renders/NAME.mp4, named after the preset or program.
Exit status: 0 done; 2 bad input or an output in use (one line naming it, before any work);
1 a failure (one line naming the path and the cause; the previous output is kept); 130 and 143
for SIGINT (Ctrl-C) and SIGTERM, 149 for Ctrl+Break on Windows (stopped within a frame, the
previous output kept; a still is one frame). Names that Windows cannot hold (CON, NUL, COM1...
with any extension; <>:"|?* and control characters; a final dot or space) are refused on every
system, and paths past the system's limit (on Windows 259 characters unless long paths are on).
"""

import argparse
import contextlib
import functools
import hashlib
import re
import time
from pathlib import Path

from .. import safe_write, timeline
from ..presentation import captions, pacing, program
from . import cli, espeak, farm, inputs, output, presets, scene, voice, web
from .cli import Parser, UsageError

PROGRAM = "render_movie.py"
PROGRAM_TOKENS_MAX = program.MAX_TOKENS  # tokens in a --program
ANIMATION_FRAMES_MAX = 36_000  # 20 minutes at 30 frames per second
SAMPLES_MAX = 65_536
SUBTITLES = {"movie": [".vtt", ".srt"], "html": [".vtt"]}  # written for an output of each form, in captions/
BLENDER_WRITES = (".png", ".mp4", ".blend")  # outputs whose temporaries Blender is given
DEFAULTS = {
    "program": "default",
    "engine": "workbench",
    "resolution": "1280x720",
    "fps": 30,
    "quality": "final",
}
DEFAULT_FOLDER = "renders"  # the movie of a run without --out: renders/NAME.mp4 (``default_out``)
NARRATION_BYTES_MAX = 4 * captions.MAX_NARRATION_CHARACTERS  # UTF-8: at most 4 bytes a character
AUDIO_BYTES_MAX = 4 << 30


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
        help="x.mp4 (H.264 movie, its subtitles in captions/x.vtt and captions/x.srt beside it), x.png "
        "(one still), a folder (numbered PNG frames; a whole run replaces the folder) or x.html (the "
        "lesson page, and captions/x.vtt); default: renders/NAME.mp4, NAME the preset's (qd for the "
        "tour), the program's or the --join folder's",
    )
    parser.add_argument(
        "--captions",
        choices=("burnt", "soft"),
        default="burnt",
        help="burnt: the captions in the picture (the default); soft: a movie without them, its "
        "captions a subtitle track of the MP4 (mov_text) that viewers size or turn off themselves",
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
        "--rotation-ball",
        action="store_true",
        help="draw the rotation ball beside the belt: the tag's rotations as points of the ball of radius "
        "180 degrees, the path so far jumping to the opposite point where it leaves through the surface, "
        "the jumps counted (an odd count: a loop that cannot shrink)",
    )
    parser.add_argument(
        "--readout-angles",
        choices=("radians", "degrees"),
        default="radians",
        help="the readout's exponent: radians as a class writes them, e^((pi/2)k) for k (the default), "
        "or degrees, e^((180.0°/2)(+0.000i + 0.000j + 1.000k))",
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
        help="a WebVTT file of cues, one per step of the program in order: each step starts at its "
        "cue and lasts at least as long (the state reached is held until the next cue); the "
        "subtitles then carry the narration's text",
    )
    lesson.add_argument(
        "--audio",
        type=Path,
        help=f"a recording ({', '.join(output.AUDIO_SUFFIXES)}) muxed into the movie as AAC from its "
        "first frame (a lesson page, --out x.html, carries it as MP3); the movie lasts at least as long",
    )
    lesson.add_argument(
        "--voice",
        nargs="?",
        const=espeak.DEFAULT_VOICE,
        metavar="VOICE",
        help=f"a drafted narration instead of a recording: each step's captions (or, with --narration, its "
        f"cue's words) spoken offline by {espeak.ENGINE}'s VOICE (default {espeak.DEFAULT_VOICE}; en-gb, fr, "
        f"en-us+f3...), each step lasting until its speech ends and a breath after; the movie carries the "
        f"voice, and x{voice.NARRATION_SUFFIX} beside its subtitles the narration (a cue per step)",
    )
    lesson.add_argument(
        "--voice-draft",
        type=Path,
        metavar="DRAFT.vtt",
        help="instead of rendering, write the voice's narration as DRAFT.vtt (a cue per step: the words and "
        "their times) and its sound as DRAFT.wav, to edit or record over; then render with --narration "
        "DRAFT.vtt and --audio DRAFT.wav (or your recording), or --narration DRAFT.vtt --voice to speak the "
        "edited words",
    )
    parser.add_argument(
        "--chapters",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="chapter marks in the movie, one per step (default: on)",
    )
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="show Blender's own log lines (renders, saves, the GPU and OpenGL's warnings) while it works",
    )
    parser.add_argument(
        "--still-frame",
        help="with a .png --out: a frame number, or start, middle, end, best (the default: the "
        "preset's most telling frame) or trick (the middle of its first belt trick)",
    )
    args = parser.parse_args(argv)
    args.resolution = cli.resolution(args.resolution)
    if args.fps < 1 or args.fps > 240:
        raise UsageError(f"--fps must be between 1 and 240, got {args.fps}")
    if args.samples is not None and not 1 <= args.samples <= SAMPLES_MAX:
        raise UsageError(f"--samples must be between 1 and {SAMPLES_MAX}, got {args.samples}")
    args.preset = check_program(args.program, args.resolution)
    if args.out is None:
        args.out = default_out(args)
    if not args.out.strip():
        raise UsageError("--out is empty: give a .mp4 or .png file, or a folder for the frames")
    for option in ("out", "save_blend", "farm_bundle", "join", "narration", "audio", "voice_draft"):
        if getattr(args, option) is not None:
            inputs.check_text_path(f"--{option.replace('_', '-')}", getattr(args, option))
    args.out = Path(args.out)
    args.form = output.form_of(args.out)
    _check_farm_arguments(args)
    if args.live and args.form != "html":
        raise UsageError(f"--live writes a web page: --out {args.out} must be an .html file")
    if args.live and (args.frames or args.save_blend):
        raise UsageError("--live computes the animation in the browser: --frames and --save-blend do not apply")
    if args.audio is not None and (args.form not in ("movie", "frames", "html") or args.live):
        raise UsageError(
            f"--audio {args.audio}: only a movie (--out x.mp4) or a lesson page (--out x.html) carries sound, "
            "or frames lasting as long for --join"
        )
    _check_voice_arguments(args)
    if args.form == "html" and args.frames:  # the web twin (pipeline.web)
        raise UsageError(f"--frames {args.frames}: a web twin ({args.out}) holds the whole animation")
    if args.captions == "soft" and args.form == "html":
        raise UsageError(f"--captions soft: a web page ({args.out}) shows its captions as text already")
    if args.captions == "soft" and args.form == "movie" and not output.can_add_subtitle_track():
        raise UsageError("--captions soft: no ffmpeg to write the movie's subtitle track with (install one on PATH)")
    output.check_writable(args.out)
    if args.save_blend:
        if args.save_blend.suffix != ".blend":
            raise UsageError(f"--save-blend {args.save_blend}: expected a .blend path")
        output.check_writable(args.save_blend)
        if args.form == "frames" and args.out.resolve() in args.save_blend.resolve().parents:
            raise UsageError(f"--save-blend {args.save_blend}: put it beside the --out folder of frames, not in it")
    args.subtitles = [] if args.live else subtitle_paths(args.out, args.form)
    for path in args.subtitles:
        output.check_writable(path)
    args.narration_out = voice.narration_path(args.subtitles[0]) if args.voice and not args.voice_draft else None
    check_inputs_are_not_outputs(args)
    args.narration_cues = read_narration(args.narration, args.fps)
    args.audio_seconds = read_audio(args.audio, None if args.join else args.fps)  # a join checks its plan's length
    check_outputs(args)
    if args.voice:
        _check_voice(args)
    return args


def subtitle_paths(out, form):
    """The subtitle files a run writes for ``out`` of ``form``, in the captions folder beside it
    (a page's: ``web_twin.captions_path``)."""
    return [captions.subtitle_file(out, suffix) for suffix in SUBTITLES.get(form, [])]


def _check_voice_arguments(args):
    """UsageError for --voice and --voice-draft where they do not apply (--voice-draft brings
    the default voice)."""
    if args.voice_draft is not None:
        args.voice = args.voice or espeak.DEFAULT_VOICE
        if args.voice_draft.suffix != ".vtt":
            raise UsageError(f"--voice-draft {args.voice_draft}: expected a .vtt path (its .wav beside it)")
        for path in voice_draft_paths(args):
            output.check_writable(path)
            safe_write.check_in_the_way(path)
    if args.voice is None:
        return
    if args.audio is not None:
        raise UsageError(f"--voice speaks the narration itself: give --voice or --audio {args.audio}, not both")
    if args.voice_draft is None and (args.form not in ("movie", "html") or args.live):
        raise UsageError(
            f"--voice: only a movie (--out x.mp4) or a lesson page (--out x.html) carries sound, not {args.out}; "
            "or write --voice-draft"
        )
    if args.voice_draft is None and not output.can_mux_audio():
        raise UsageError("--voice: this Blender has no audio library and no ffmpeg to add sound with")
    if args.join or args.farm_bundle or args.frames or args.live:
        raise UsageError("--voice times the whole lesson: it goes without --frames, --join, --farm-bundle and --live")


def _check_voice(args):
    """UsageError unless a speech engine is installed, --voice names one of its voices and it
    can say the words of the narration, or the captions written in the program."""
    if args.narration_cues is not None:
        texts, label = [cue.text for cue in args.narration_cues], "the narration's cue"
    else:
        texts, label = program.written_captions(args.preset.moves), "the program's caption"
    try:
        voice.check(args.voice, texts, label)
    except ValueError as error:
        raise UsageError(f"--voice {args.voice}: {error}") from None


def voice_draft_paths(args):
    """The narration and the recording --voice-draft writes."""
    return [args.voice_draft, args.voice_draft.with_suffix(".wav")]


def default_out(args):
    """The movie a run writes without --out: renders/NAME.mp4, NAME the preset's ("qd" for the
    tour), the --join folder's, or the program's (its moves, with a digest of the whole text
    where they do not say it all), so that trying one program never replaces another's movie."""
    if args.join is not None:
        name = args.join.resolve().name or "joined"
    elif args.program == DEFAULTS["program"]:
        name = "qd"
    elif args.program in presets.PRESETS:
        name = args.program
    else:
        name = program_file_name(args.program)
    return f"{DEFAULT_FOLDER}/{name}.mp4"


PLAIN_PROGRAM = re.compile(r"[A-Za-z0-9:.+\- ]+")  # moves only: written out in the name
NAME_WORDS_MAX = 40


def program_file_name(text):
    """A file name for the program ``text``: its tokens joined by "_" (':' as '-', a character no
    file system refuses) when they are moves only and short; otherwise its tokens that are plain
    words (not captions), cut short, and a digest of the whole text ("i_j-3f2a1b4c")."""
    try:
        tokens = [token for _, token in program.tokenize(text)]
    except ValueError:
        tokens = text.split()
    words = "_".join(token.replace(":", "-") for token in tokens if PLAIN_PROGRAM.fullmatch(token))
    if PLAIN_PROGRAM.fullmatch(text) and len(words) <= NAME_WORDS_MAX:
        return words
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{words[:NAME_WORDS_MAX].rstrip('_') or 'program'}-{digest}"


def _check_farm_arguments(args):
    """UsageError unless --join and --farm-bundle come with a movie --out and without --frames,
    and --join without --narration (the narration paces the frames: their join plan carries it)."""
    for option, given in (("--join", args.join), ("--farm-bundle", args.farm_bundle)):
        if given is None:
            continue
        if args.form != "movie":
            raise UsageError(f"{option}: --out must name the movie (x.mp4), got {args.out}")
        if args.frames or args.save_blend or (args.join and args.farm_bundle):
            raise UsageError(f"{option} goes without --frames, --save-blend and the other of --join, --farm-bundle")
    if args.join is not None:
        if not args.join.is_dir():
            raise UsageError(f"--join {args.join}: not a folder of frames")
        if args.narration is not None:
            raise UsageError(
                f"--narration {args.narration}: a narration paces the frames, so give it to the runs that "
                f"render them (--frames or --farm-bundle); the join plan in {args.join} carries its cues"
            )
    if args.farm_bundle is not None:
        if not 1 <= args.farm_chunk_size <= ANIMATION_FRAMES_MAX:
            raise UsageError(
                f"--farm-chunk-size must be between 1 and {ANIMATION_FRAMES_MAX}, got {args.farm_chunk_size}"
            )
        farm.check_bundle_outside_sources(args.farm_bundle)
        farm.check_bundle_folder(args.farm_bundle)
        output.check_writable(args.farm_bundle)
        try:
            safe_write.check_lengths(args.farm_bundle, folder=True, inner=farm.longest_entry())
        except ValueError as error:
            raise UsageError(f"--farm-bundle {error}") from None


def check_inputs_are_not_outputs(args):
    """UsageError, before anything is read or written, for an input (--narration, --audio, the
    --join folder's plan) that is one of the run's ``outputs`` or lies in a folder the run writes
    (a bundle, a folder of frames)."""
    written = outputs(args)
    folders = [path for path in written if path == args.farm_bundle or (args.form == "frames" and path == args.out)]
    files = [path for path in written if path not in folders]
    given = {"--narration": args.narration, "--audio": args.audio}
    if args.join is not None:
        given[f"--join {args.join}:"] = args.join / output.JOIN_PLAN
    for option, path in given.items():
        if path is not None:
            inputs.check_not_an_output(option, path, files, folders)


def check_outputs(args):
    """Before any work: nothing at an output's path that the run would not write there
    (safe_write.NotOurs), a folder of frames that is a link followed to its folder, and every
    path Blender is given within its limit (UsageError)."""
    files = [path for path in (args.out, *args.subtitles, args.narration_out, args.save_blend) if path and path.suffix]
    for path in files:
        safe_write.check_in_the_way(path)
    folders = {}
    if args.form == "frames":
        chunk = frames_asked(args.frames)
        args.out = output.folder_output(args.out, chunk)
        folders[args.out] = args.out if chunk and args.out.is_dir() else args.out.parent
    elif args.form == "movie":
        folders[args.out.with_suffix("")] = args.out.parent  # its frames, before they are encoded
    output.check_path_lengths(files, folders, BLENDER_WRITES)


def frames_asked(text):
    """--frames A:B as (A, B), None without it; UsageError for other text."""
    if text is None:
        return None
    try:
        start, end = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--frames must be A:B such as 1:48, got {program.shown(text)}") from None
    return start, end


def check_program(text, resolution):
    """The preset --program names or runs (``scene.preset_for``: the program parsed, once a run);
    UsageError, before any work, for a program ``text`` that does not parse (the language's own
    message, as the web pages give it) or with a caption that cannot wrap to two lines at
    ``resolution`` (a preset's own captions fit)."""
    try:
        preset = scene.preset_for(text)
    except ValueError as error:
        raise UsageError(str(error)) from None
    try:
        timeline.check_captions_fit(preset.moves, resolution)
    except ValueError as error:
        raise UsageError(f"--program: {error}") from None
    return preset


def read_narration(path, fps):
    """The cues of the --narration WebVTT file (None without one): a regular file of at most
    NARRATION_BYTES_MAX bytes, its cues ending within the longest animation at ``fps``;
    UsageError naming the file, and the line or the cue."""
    if path is None:
        return None
    text = inputs.read_text(f"--narration {path}", path, NARRATION_BYTES_MAX)
    try:
        cues = captions.parse_webvtt(text)
    except ValueError as error:
        raise UsageError(f"--narration {path}: {error}") from None
    if not cues:
        raise UsageError(f"--narration {path}: no cues")
    longest = ANIMATION_FRAMES_MAX * 1000 // fps
    for number, cue in enumerate(cues, 1):
        if cue.end > longest:
            raise UsageError(
                f"--narration {path}: cue {number} ends at {cue.end / 1000:g} s, past the {longest / 1000:g} s "
                f"a movie may last ({ANIMATION_FRAMES_MAX} frames at {fps} fps)"
            )
    return cues


def read_audio(path, fps):
    """How long the --audio recording lasts (None without one): a regular file of at most
    AUDIO_BYTES_MAX bytes that a movie can carry, no longer than the longest animation at
    ``fps`` (None: not checked here); UsageError naming it."""
    if path is None:
        return None
    inputs.check_file(f"--audio {path}", path, AUDIO_BYTES_MAX)
    if not output.can_mux_audio():
        raise UsageError(f"--audio {path}: this Blender has no audio library and no ffmpeg to add sound with")
    seconds = output.audio_seconds(path)
    if fps is not None and seconds * fps > ANIMATION_FRAMES_MAX:
        raise UsageError(
            f"--audio {path}: the recording lasts {seconds:g} s, longer than the {ANIMATION_FRAMES_MAX / fps:g} s "
            f"a movie may last ({ANIMATION_FRAMES_MAX} frames at {fps} fps)"
        )
    return seconds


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
        raise UsageError(
            "--still-frame must be a frame number or start, middle, end, best, trick (one with a belt trick); "
            f"got {program.shown(choice)}"
        ) from None
    if not start <= frame <= end:
        raise UsageError(f"--still-frame {frame} is outside the frames {start} to {end}")
    return frame


def scene_options(args):
    return scene.SceneOptions(
        program=args.program,
        preset=args.preset,
        engine=args.engine,
        resolution=args.resolution,
        fps=args.fps,
        quality=args.quality,
        samples=args.samples,
        axes=args.axes,
        camera=args.camera,
        show_frame=args.show_frame,
        rotation_ball=args.rotation_ball,
        readout_angles=args.readout_angles,
        burnt_captions=args.captions == "burnt",
        verbose=args.verbose,
        even_size=args.form == "movie",
        multiply_seconds=args.multiply_seconds,
        hold_seconds=args.hold_seconds,
        trick_seconds=args.trick_seconds,
        pause_seconds=args.pause_seconds,
        reset_seconds=args.reset_seconds,
        max_frames=ANIMATION_FRAMES_MAX,
        narration=tuple((cue.start, cue.end) for cue in args.narration_cues or ()),
        at_least_seconds=args.audio_seconds or 0.0,
    )


def voiced(args):
    """The lesson's narration drafted by --voice (``voice.draft``): its captions spoken, or the
    --narration's words; UsageError for what the voice cannot do."""
    texts = None if args.narration_cues is None else [cue.text for cue in args.narration_cues]
    try:
        return voice.draft(scene_options(args), args.voice, texts)
    except ValueError as error:
        raise UsageError(f"--voice {args.voice}: {error}") from None


def _voiced(args, drafted):
    """The voice's narration written beside the subtitles; what the final line adds for it."""
    output.write_cues(args.narration_out, drafted.cues)
    shown = args.narration_out.relative_to(args.out.parent)
    return f", its voice ({drafted.engine} {drafted.voice}) and narration {shown}"


def write_voice_draft(args):
    """--voice-draft: the narration and its recording written; what was written."""
    drafted = voiced(args)
    narration, recording = voice_draft_paths(args)
    voice.write_wav(recording, drafted)
    output.write_cues(narration, drafted.cues)
    return (
        f"the narration {narration} ({len(drafted.cues)} cues) and its voice {recording} "
        f"({drafted.seconds:.1f} s, {drafted.engine} {drafted.voice})"
    )


def outputs(args):
    """The paths a run of the parsed ``args`` writes (each claimed for the run)."""
    if args.voice_draft:
        return voice_draft_paths(args)
    written = (args.out, *args.subtitles, args.narration_out, args.save_blend)
    return [args.farm_bundle] if args.farm_bundle else [path for path in written if path]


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
            claims.enter_context(safe_write.claimed(path, shared=args.form == "frames" and args.frames is not None))
        claims.enter_context(safe_write.together())
        if args.join:
            claims.enter_context(safe_write.claimed(args.join, shared=True))  # no whole run replaces it meanwhile
            count = farm.join(
                args.join,
                args.out,
                ANIMATION_FRAMES_MAX,
                verbose=args.verbose,
                audio=args.audio,
                audio_seconds=args.audio_seconds,
            )
            print(
                cli.one_line(
                    f"wrote the movie {args.out} ({count} frames from {args.join}) in {time.monotonic() - started:.1f}s"
                )
            )
            return
        if args.voice_draft:
            print(cli.one_line(f"wrote {write_voice_draft(args)} in {time.monotonic() - started:.1f}s"))
            return
        options, drafted = scene_options(args), None
        if args.voice:
            drafted = voiced(args)
            options = drafted.narrated(options)
            args.narration_cues = list(drafted.cues) if args.narration_cues is not None else None
        try:
            built, preset, animated = scene.build_scene(options)
        except ValueError as error:
            raise UsageError(str(error)) from None
        frames = built.frame_end - built.frame_start + 1
        if frames > ANIMATION_FRAMES_MAX:
            raise UsageError(
                f"--program {program.shown(args.program)} makes {frames} frames of animation, more than the "
                f"{ANIMATION_FRAMES_MAX} allowed"
            )
        start, end = parse_frames(args.frames, built.frame_start, built.frame_end)
        fps = built.render.fps / built.render.fps_base
        if args.farm_bundle:
            plan = farm.join_plan(built, animated, args.chapters, args.narration_cues, soft=args.captions == "soft")
            rendered = farm.write_bundle(
                built, plan, args.farm_bundle, args.out.stem, args.farm_chunk_size, args.verbose, audio=args.audio
            )
            wrote = [f"the job bundle {args.farm_bundle} ({len(rendered)} of {frames} frames to render)"]
        elif args.live:
            web.write_live(built, animated, args.out, "" if args.program in presets.PRESETS else args.program)
            wrote = [f"the live page {args.out}"]
        elif args.form == "html":  # the web twin (pipeline.web)
            with voice.recording(drafted, args.out) as sound:
                web.write_twin(
                    built,
                    preset,
                    animated,
                    args.out,
                    verbose=args.verbose,
                    narration=args.narration_cues,
                    audio=sound or args.audio,
                    audio_seconds=drafted.seconds if drafted is not None else args.audio_seconds,
                )
            wrote = [f"the web twin {args.out} with its captions {subtitles[0].relative_to(args.out.parent)}"]
            if drafted is not None:
                wrote[0] += _voiced(args, drafted)
        elif args.form == "still":
            frame = still_frame(args.still_frame or "best", presets.key_frames(built, animated, preset), start, end)
            output.render_still(built, frame, args.out, verbose=args.verbose)
            wrote = [f"the still {args.out} (frame {frame})"]
        elif args.form == "movie":
            chapters = presets.chapters(animated, start, end, fps) if args.chapters else None
            cues = presets.cues_between(animated, start, end, fps, args.narration_cues)
            soft = cues if args.captions == "soft" else None
            with voice.recording(drafted, args.out) as sound:
                output.render_animation(
                    built,
                    start,
                    end,
                    args.out,
                    args.form,
                    verbose=args.verbose,
                    chapters=chapters,
                    audio=sound or args.audio,
                    soft=soft,
                )
            output.write_subtitles(args.out, cues)
            wrote = [
                f"the movie {args.out} ({end - start + 1} frames{', its captions a subtitle track' if soft else ''}) "
                f"with its captions {' and '.join(str(path.relative_to(args.out.parent)) for path in subtitles)}"
            ]
            if drafted is not None:
                wrote[0] += _voiced(args, drafted)
        else:
            plan = farm.plan_text(
                farm.join_plan(built, animated, args.chapters, args.narration_cues, soft=args.captions == "soft")
            )
            if args.frames is not None:
                farm.check_same_animation(args.out, plan)
            written = output.render_animation(
                built, start, end, args.out, args.form, whole=args.frames is None, verbose=args.verbose, join_plan=plan
            )
            wrote = [f"{len(written)} frames in {args.out} ({written[0].name} to {written[-1].name})"]
        if args.save_blend:
            output.save_baked(built, args.save_blend, verbose=args.verbose)
            wrote.append(f"the baked scene {args.save_blend}")
    print(cli.one_line(f"wrote {' and '.join(wrote)} in {time.monotonic() - started:.1f}s"))


def main(argv, program=PROGRAM):
    """The command: its exit status (see ``cli.run``); ``program`` names it in its messages."""
    return cli.run(program, functools.partial(render, prog=program), argv)
