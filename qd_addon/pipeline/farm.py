"""Render farms: the join plan a folder of frames carries, the movie joined from such a folder
(``--join``), and the Open Job Description job bundle (``--farm-bundle``).

A farm renders a baked scene in chunks on many workers, into one folder, and leaves out the
holds (frames that render like the one before them). The join plan says what a movie of the
folder needs beyond the frames: the frame rate and size, which rendered frame each movie frame
shows (the holds linked), the captions' cues (and whether they are burnt into the frames or go
into the movie's own subtitle track) and the chapter marks. Every chunk writes the same plan,
the whole animation's, so any chunk's folder can be joined once every frame is in.

The bundle is a job template in Open Job Description's 2023-09 format with the TASK_CHUNKING
extension (the format of AWS Deadline Cloud, run on one machine by ``openjd run``): a Render
step over the frames to render, in chunks (``farm_chunk`` under stock Blender), and a Join step
(``render --join``) that depends on it. The bundle carries qd's Python package and an entry
script for each step (``qd/farm_chunk.py``, ``qd/render_movie.py``), so a worker needs Blender
and nothing else.
"""

import filecmp
import json
import math
import os
import re
import shutil
import sys
from pathlib import Path

import bpy

from .. import safe_write
from ..presentation import captions
from . import holds, inputs, output, presets, regions
from .cli import UsageError

PLAN_FORMAT = "qd join plan 1"
LAST_FRAME = 1_048_574  # Blender's MAXFRAME
PACKAGE = Path(__file__).resolve().parents[1]  # qd_addon, in a checkout or an installed extension
ENTRIES = {"farm_chunk.py": "farm_chunk", "render_movie.py": "render"}  # a step's script: the module it runs
ENTRY = '''"""A qd render-farm bundle's {script}: runs qd_addon.pipeline.{module}, carried beside it."""

import runpy
import sys
import warnings
from pathlib import Path

warnings.simplefilter("ignore", BytesWarning)  # a Python with the bpy module takes -b for its bytes warnings

runpy.run_path(str(Path(__file__).resolve().with_name("qd_addon") / "bootstrap.py"))  # the bundle's qd_addon, beside this

from qd_addon.pipeline import cli

with cli.quiet("--verbose" in sys.argv):  # what the bpy module prints as it loads (5.3: its colour management)
    from qd_addon.pipeline import {module}

cli.exit_with({module}.main(cli.command_line_arguments()))
'''
BUNDLE_MARK = "# qd render-farm bundle"  # the template's first line: a folder holding it is ours to replace
TEMPLATE = "template.yaml"
SOUND = "sound"  # the bundle's copy of --audio: sound.wav, sound.mp3...
BUNDLE_NAMES = {TEMPLATE, "parameter_values.yaml", "scene.blend", output.JOIN_PLAN, "qd"} | {
    SOUND + suffix for suffix in output.AUDIO_SUFFIXES
}


def longest_entry():
    """Characters in the longest path inside a bundle, relative to it: its copy of the package."""
    return max(
        len(os.path.join("qd", os.path.relpath(os.path.join(folder, name), PACKAGE.parent)))
        for folder, _, names in os.walk(PACKAGE)
        if "__pycache__" not in folder
        for name in names
    )


def join_plan(scene, animated, with_chapters, narration=None, soft=False):
    """The whole animation's join plan (see the module docstring), as a dict; its cues the
    ``narration``'s (cues, such as a teacher's WebVTT) where given, as the local movie's;
    ``soft``: the frames carry no captions and the movie's subtitle track does (``--captions
    soft``)."""
    first, last = scene.frame_start, scene.frame_end
    fps = scene.render.fps / scene.render.fps_base
    frames = list(range(first, last + 1))
    shows = []
    for frame, fresh in zip(frames, holds.distinct_frames(scene, frames)):
        shows.append(frame if fresh else shows[-1])
    cues = presets.cues_between(animated, first, last, fps, narration)
    return {
        "format": PLAN_FORMAT,
        "fps": fps,
        "size": list(output.render_size(scene)),
        "first": first,
        "shows": shows,
        "cues": [[cue.start, cue.end, cue.text] for cue in cues],
        "captions": "soft" if soft else "burnt",
        "chapters": presets.chapters(animated, first, last, fps) if with_chapters else None,
    }


def plan_text(plan):
    return json.dumps(plan, ensure_ascii=False) + "\n"


PLAN_BYTES_MAX = 64 << 20  # a plan of 36,000 frames, each with a cue of 200 characters, is under 16 MB
PLAN_FIELDS = ("format", "fps", "size", "first", "shows", "cues", "captions", "chapters")
CAPTIONS = ("burnt", "soft")  # in the frames, or in the movie's subtitle track
SIZE_RANGE = (16, 8192)  # a frame's sides, as --resolution allows
TEXT_MAX = 10_000  # characters in a cue's text or a chapter's title


def read_plan(path, max_frames, named):
    """The join plan at ``path`` (at most ``max_frames`` movie frames), every field checked for
    its type and range; UsageError "``named`` is damaged: ..." naming the field otherwise (a
    pipe or a device at ``path`` refused before it is read, its size bounded)."""
    if not path.exists() and not path.is_symlink():
        raise UsageError(f"{named}: there is none (a folder of frames written by qd holds one)")
    text = inputs.read_text(named, path, PLAN_BYTES_MAX)
    try:
        plan = json.loads(text)
    except (ValueError, RecursionError) as error:
        raise UsageError(f"{named} is damaged: it is not JSON ({str(error)[:80]})") from None
    problem = plan_problem(plan, max_frames)
    if problem:
        raise UsageError(f"{named} is damaged: {problem}")
    return plan


def _whole(value, low, high):
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


def _real(value, low, high):
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and low <= value <= high
    )


def _text(value):
    """A caption's text as a plan holds it: a string of 1 to TEXT_MAX characters, all of them
    characters a file can hold (no lone surrogate, as JSON's escapes can make)."""
    if not (isinstance(value, str) and 0 < len(value) <= TEXT_MAX and value.strip()):
        return False
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _shown(value):
    text = json.dumps(value, allow_nan=True)
    return text if len(text) <= 40 else text[:40] + "..."


def plan_problem(plan, max_frames):
    """What is wrong with a join plan, or None: each field's type and range (fps 1 to 240,
    sides 16 to 8192, frames within Blender's, a frame showing itself or the frame before's,
    cues and chapters in order within the movie, texts of 1 to TEXT_MAX characters, the
    captions burnt or soft)."""
    if not isinstance(plan, dict):
        return f"it holds {type(plan).__name__}, not a plan's fields"
    if plan.get("format") != PLAN_FORMAT:
        return f"its format is {_shown(plan.get('format'))}, not {PLAN_FORMAT!r}"
    if sorted(plan) != sorted(PLAN_FIELDS):
        unknown = sorted(set(plan) - set(PLAN_FIELDS))
        return (
            f"an unknown field {_shown(unknown[0])}"
            if unknown
            else f"no {sorted(set(PLAN_FIELDS) - set(plan))[0]!r} field"
        )
    fps, size, first, shows = plan["fps"], plan["size"], plan["first"], plan["shows"]
    if not _real(fps, 1, 240):
        return f"its fps is {_shown(fps)}, not a number from 1 to 240"
    if not (isinstance(size, list) and len(size) == 2 and all(_whole(side, *SIZE_RANGE) for side in size)):
        return f"its size is {_shown(size)}, not [width, height] of {SIZE_RANGE[0]} to {SIZE_RANGE[1]}"
    if not _whole(first, 0, LAST_FRAME):
        return f"its first frame is {_shown(first)}, not a frame number from 0 to {LAST_FRAME}"
    if not (isinstance(shows, list) and 0 < len(shows) <= min(max_frames, LAST_FRAME + 1 - first)):
        return f"its frames ('shows') are not a list of 1 to {max_frames} frames"
    for number, shown in enumerate(shows):
        if not (
            _whole(shown, first, first + number) and shown in (first + number, shows[number - 1] if number else first)
        ):
            return f"movie frame {number + 1} shows {_shown(shown)}: expected frame {first + number} or the one the frame before shows"
    if plan["captions"] not in CAPTIONS:
        return f"its captions are {_shown(plan['captions'])}, not 'burnt' or 'soft'"
    milliseconds = round(len(shows) * 1000 / fps)
    return _cues_problem(plan["cues"], milliseconds) or _chapters_problem(plan["chapters"], milliseconds / 1000)


def _cues_problem(cues, milliseconds):
    if not (isinstance(cues, list) and len(cues) <= max(1, milliseconds)):
        return "its cues are not a list of [start, end, text]"
    previous = 0
    for number, cue in enumerate(cues, 1):
        if not (isinstance(cue, list) and len(cue) == 3):
            return f"cue {number} is {_shown(cue)}, not [start, end, text]"
        start, end, text = cue
        if not (_whole(start, previous, milliseconds) and _whole(end, start + 1, milliseconds)):
            return (
                f"cue {number} runs from {_shown(start)} to {_shown(end)} ms: cues run forwards, in order, "
                f"within the movie's {milliseconds} ms"
            )
        if not _text(text):
            return f"cue {number}'s text is {_shown(text)}, not 1 to {TEXT_MAX} characters of text"
        previous = end
    return None


def _chapters_problem(chapters, seconds):
    if chapters is None:
        return None
    if not (isinstance(chapters, list) and 0 < len(chapters) <= max(1, seconds * 1000)):
        return "its chapters are not null or a list of [seconds, title]"
    previous = -1.0
    for number, chapter in enumerate(chapters, 1):
        if not (isinstance(chapter, list) and len(chapter) == 2):
            return f"chapter {number} is {_shown(chapter)}, not [seconds, title]"
        at, title = chapter
        if not (_real(at, 0.0, seconds) and at > previous and at < seconds):
            return (
                f"chapter {number} starts at {_shown(at)} s: chapters start in order within the movie's {seconds:g} s"
            )
        if not _text(title):
            return f"chapter {number}'s title is {_shown(title)}, not 1 to {TEXT_MAX} characters of text"
        previous = at
    return None


def check_same_animation(folder, text):
    """UsageError if ``folder`` holds the frames of another animation (its join plan is not
    ``text``): a chunk adds to the frames of its own animation only."""
    path = folder / output.JOIN_PLAN
    if not path.exists() and not path.is_symlink():
        return
    if inputs.read_text(f"--out {folder}: its {output.JOIN_PLAN}", path, PLAN_BYTES_MAX) != text:
        raise UsageError(
            f"--out {folder}: it holds the frames of another animation (another program, pace, size, "
            f"frame rate or captions: its {output.JOIN_PLAN} differs): give a new folder for this one's chunks"
        )


def spans(numbers):
    """Sorted integers as '1-3,7': an Open Job Description range expression."""
    runs = []
    for number in numbers:
        if runs and number == runs[-1][1] + 1:
            runs[-1][1] = number
        else:
            runs.append([number, number])
    return ",".join(str(a) if a == b else f"{a}-{b}" for a, b in runs)


def spans_within(numbers, limit):
    """``spans(numbers)`` if it has at most ``limit`` characters; else the spans of the runs
    joined across their shortest gaps (the frames in them rendered too, which a join does not
    use) until it fits: the shortest gap length that fits, found by bisection."""
    text = spans(numbers)
    if len(text) <= limit:
        return text
    gaps = sorted({b - a for a, b in zip(numbers, numbers[1:]) if b - a > 1})
    low, high = 0, len(gaps) - 1  # joining across every gap leaves "first-last", which fits
    while low < high:  # each pass halves the candidates
        middle = (low + high) // 2
        if len(spans(_filled(numbers, gaps[middle]))) <= limit:
            high = middle
        else:
            low = middle + 1
    return spans(_filled(numbers, gaps[low]))


def _filled(numbers, gap):
    """``numbers`` with every run of missing numbers shorter than ``gap`` filled in."""
    filled = [numbers[0]]
    for number in numbers[1:]:
        if number - filled[-1] <= gap:
            filled.extend(range(filled[-1] + 1, number))
        filled.append(number)
    return filled


def join(folder, out, max_frames, verbose=False, audio=None, audio_seconds=None):
    """The movie ``out`` with its subtitles from the frames in ``folder`` and its join plan, with
    the recording ``audio`` (lasting ``audio_seconds``) as its sound if given; UsageError naming
    the missing or damaged frames, a recording longer than the frames, or a subtitle track (the
    plan's captions soft) with no ffmpeg to write it, before any work.
    Frames of an odd width or height lose their last column or row (H.264 needs even sides), as
    the local movie is rendered a pixel smaller."""
    plan = read_plan(folder / output.JOIN_PLAN, max_frames, f"--join {folder}: {output.JOIN_PLAN}")
    shows, fps = plan["shows"], plan["fps"]
    cues = [captions.Cue(*cue) for cue in plan["cues"]]
    soft = cues if plan["captions"] == "soft" else None
    if soft and not output.can_add_subtitle_track():
        raise UsageError(f"--join {folder}: its captions go into the movie's subtitle track, and there is no ffmpeg")
    if audio_seconds is not None and audio_seconds > (len(shows) + 1) / fps:
        raise UsageError(
            f"--audio {audio}: the recording lasts {audio_seconds:g} s, the frames {len(shows) / fps:g} s: render "
            "the frames with the same --audio, which makes them last as long"
        )
    sources = [folder / output.frame_name(shown) for shown in shows]
    missing = sorted({shown for shown, source in zip(shows, sources) if not source.is_file()})
    if missing:
        raise UsageError(f"--join {folder}: {len(missing)} frames are missing: {spans(missing)}")
    size = tuple(plan["size"])
    for source in sorted(set(sources)):
        try:
            safe_write.check_png(source, size)
            check_rgb(source)
        except (safe_write.Damaged, OSError) as error:
            raise UsageError(
                f"--join {folder}: {source.name} is damaged: {getattr(error, 'strerror', None) or error}"
            ) from None
    even = tuple(side - side % 2 for side in size)
    frames = list(range(plan["first"], plan["first"] + len(shows)))
    scene = bpy.context.scene  # Blender's sequencer encodes at this scene's size
    scene.render.resolution_x, scene.render.resolution_y = even
    scene.render.resolution_percentage = 100
    chapters = [tuple(mark) for mark in plan["chapters"]] if plan["chapters"] else None
    with safe_write.writing(out) as partial, output.quiet(verbose):
        output.write_movie(
            lambda stills: _gather(sources, frames, stills, None if even == size else even),
            frames,
            partial,
            out,
            fps,
            even,
            chapters,
            audio,
            soft=soft,
        )
        safe_write.replace(partial, out)
    output.write_subtitles(out, cues)
    return len(frames)


def check_rgb(path):
    """safe_write.Damaged unless the PNG ``path`` (checked whole) is 8-bit RGB, as qd renders frames."""
    with open(path, "rb") as stream:
        header = stream.read(29)
    depth, colour = header[24], header[25]
    if (depth, colour) != (8, 2):
        kinds = {0: "grey", 2: "RGB", 3: "palette", 4: "grey with alpha", 6: "RGBA"}
        raise safe_write.Damaged(f"it is {depth}-bit {kinds.get(colour, 'unknown')}, not the 8-bit RGB qd renders")


def _gather(sources, frames, folder, even=None):
    """Each movie frame's source as ``folder`` (new and empty)/frame_NNNN.png: linked, or copied
    where it cannot be (``output.link_or_copy``); with ``even`` (width, height), each source cut to that size once (its
    last column or row left out) and the frames that show it linked to that copy."""
    made = {}
    for source, frame in zip(sources, frames):
        target = folder / output.frame_name(frame)
        if source in made:
            output.link_or_copy(made[source], target)
            continue
        if even is not None:
            pixels = regions.read_pixels(source)  # rows from the bottom
            regions.write_pixels(pixels[pixels.shape[0] - even[1] :, : even[0]], target)
        else:
            output.link_or_copy(source, target)
        made[source] = target


def check_bundle_folder(folder):
    """UsageError unless ``folder`` is missing, empty or a bundle qd wrote and nothing else (it is
    replaced whole: a job's output in it, or any other file, is refused)."""
    if not folder.exists():
        return
    if not folder.is_dir():
        raise UsageError(f"--farm-bundle {folder}: it is a file, not a folder")
    try:
        ours = (folder / TEMPLATE).read_text(encoding="utf-8").startswith(BUNDLE_MARK)
    except (OSError, UnicodeDecodeError):
        ours = False
    others = sorted(set(os.listdir(folder)) - (BUNDLE_NAMES if ours else set()))
    if others:
        raise UsageError(
            f"--farm-bundle {folder}: the folder holds {len(others)} files qd's bundle does not, such as "
            f"{others[0]!r}: give a new folder (or move them)"
        )


def blender_command():
    """What runs the bundle's steps by default: this Blender, or the Python with the bpy module."""
    return bpy.app.binary_path or sys.executable


def check_bundle_outside_sources(folder):
    """UsageError if the bundle ``folder`` lies inside qd's package, which the bundle copies (it
    would copy itself)."""
    if inputs.inside(folder, PACKAGE):
        raise UsageError(
            f"--farm-bundle {folder}: it lies inside qd's package {PACKAGE}, which a bundle carries a copy of: "
            "give a folder outside it"
        )


PARAMETER_TEXT_MAX = 1024  # characters in a STRING parameter's value (Open Job Description 2023-09)
JOB_NAME_MAX = 128  # characters in a job's name


def write_bundle(scene, plan, folder, movie_name, chunk_size, verbose=False, audio=None):
    """Bake ``scene`` and write the job bundle ``folder`` (replaced whole), with a copy of the
    recording ``audio`` that its Join step muxes into the movie; the frames to render. The
    template is made and checked before anything is written (UsageError)."""
    rendered = sorted(set(plan["shows"]))
    sound = SOUND + audio.suffix.lower() if audio is not None else None
    defaults = {
        "Blender": blender_command(),
        "BundleDir": ".",  # default paths are relative to the template's folder
        "OutputDir": "output",
        "Frames": spans_within(rendered, PARAMETER_TEXT_MAX),
        "ChunkSize": chunk_size,
        "MovieName": movie_name,
    }
    for name, value in defaults.items():
        if isinstance(value, str) and len(value) > PARAMETER_TEXT_MAX:
            raise UsageError(
                f"the bundle's {name} would be {len(value)} characters, past the {PARAMETER_TEXT_MAX} a job takes"
            )
    template = job_template(movie_name, defaults, sound, verbose)
    values = {"parameterValues": [{"name": name, "value": value} for name, value in defaults.items()]}
    with safe_write.writing(folder, folder=True) as partial:
        with output.quiet(verbose):
            output.save_baked(scene, partial / "scene.blend")
        output.write_join_plan(partial, plan_text(plan))
        _copy_sources(PACKAGE, partial / "qd" / "qd_addon")
        for script, module in ENTRIES.items():
            (partial / "qd" / script).write_text(
                ENTRY.format(script=script, module=module), encoding="utf-8", newline="\n"
            )
        if audio is not None:
            shutil.copyfile(audio, partial / sound)
            if not filecmp.cmp(audio, partial / sound, shallow=False):
                raise safe_write.Damaged(f"the copy of {audio} does not read back as the recording")
        (partial / TEMPLATE).write_text(
            f"{BUNDLE_MARK}: {_JSON_IS_YAML}\n{yaml_text(template)}\n", encoding="utf-8", newline="\n"
        )
        (partial / "parameter_values.yaml").write_text(
            f"# {_JSON_IS_YAML}\n{yaml_text(values)}\n", encoding="utf-8", newline="\n"
        )
        safe_write.replace(partial, folder)
    return rendered


_JSON_IS_YAML = "written as JSON, which YAML reads as it is"
_YAML_BREAKS = re.compile(r"[\x7f-\x9f\u2028\u2029\ufeff\ufffe\uffff\ud800-\udfff]")


def yaml_text(value):
    """``value`` as JSON that YAML reads as the same value: characters outside ASCII written as
    they are (JSON's surrogate-pair escapes of an emoji would read in YAML as two lone
    surrogates), except those YAML takes for a line break or refuses (C1 controls, U+2028,
    U+2029, U+FEFF, U+FFFE, U+FFFF), which stay escaped."""
    text = json.dumps(value, indent=2, ensure_ascii=False)
    return _YAML_BREAKS.sub(lambda match: f"\\u{ord(match.group()):04x}", text)


def _copy_sources(source, target):
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".qd-*"))


def job_name(title):
    """The job's name for the movie ``title``: "qd TITLE", braces (a name is a format string:
    "{{Param.X}}" would be read as a reference) and control characters replaced, cut to
    JOB_NAME_MAX characters."""
    name = "qd " + re.sub(r"[\x00-\x1f\x7f-\x9f]", "?", title).replace("{", "(").replace("}", ")")
    return name if len(name) <= JOB_NAME_MAX else name[: JOB_NAME_MAX - 3] + "..."


PARAMETERS = (
    ("Blender", "STRING", "Blender (or a Python with the bpy module) on the workers"),
    ("BundleDir", "PATH", "this bundle: the baked scene, the join plan and qd's scripts"),
    ("OutputDir", "PATH", "where the frames (OutputDir/frames) and the movie go"),
    ("Frames", "STRING", "the frames to render (the holds are joined from the frame they repeat)"),
    ("ChunkSize", "INT", "frames a Render task renders in one Blender process"),
    ("MovieName", "STRING", "the movie's name: OutputDir/MovieName.mp4, OutputDir/captions/MovieName.vtt and .srt"),
)


def _parameter(name, kind, description, default):
    definition = {"name": name, "type": kind, "description": description, "default": default}
    if name == "BundleDir":
        definition.update(objectType="DIRECTORY", dataFlow="IN")
    elif name == "OutputDir":
        definition.update(objectType="DIRECTORY", dataFlow="OUT")
    elif kind == "INT":
        definition["minValue"] = 1
    return definition


def job_template(title, defaults, sound=None, verbose=False):
    """The job template (a dict): Render in chunks, then Join (muxing the bundle's ``sound``, a
    file name, if given); every parameter defaulting to ``defaults``; its steps show Blender's own
    lines only if ``verbose`` (the bundle written with --verbose)."""
    shown = ["--verbose"] if verbose else []
    frames = "{{Param.OutputDir}}/frames"
    join = ["--join", frames, "--out", "{{Param.OutputDir}}/{{Param.MovieName}}.mp4"]
    if sound is not None:
        join += ["--audio", f"{{{{Param.BundleDir}}}}/{sound}"]
    return {
        "specificationVersion": "jobtemplate-2023-09",
        "extensions": ["TASK_CHUNKING"],
        "name": job_name(title),
        "parameterDefinitions": [_parameter(*parameter, defaults[parameter[0]]) for parameter in PARAMETERS],
        "steps": [
            {
                "name": "Render",
                "parameterSpace": {
                    "taskParameterDefinitions": [
                        {
                            "name": "Frame",
                            "type": "CHUNK[INT]",
                            "range": "{{Param.Frames}}",
                            "chunks": {"defaultTaskCount": "{{Param.ChunkSize}}", "rangeConstraint": "NONCONTIGUOUS"},
                        }
                    ]
                },
                "script": _blender_script(
                    "farm_chunk.py",
                    [
                        "{{Param.BundleDir}}/scene.blend",
                        "{{Task.Param.Frame}}",
                        frames,
                        f"{{{{Param.BundleDir}}}}/{output.JOIN_PLAN}",
                        *shown,
                    ],
                ),
            },
            {
                "name": "Join",
                "dependencies": [{"dependsOn": "Render"}],
                "script": _blender_script("render_movie.py", [*join, *shown]),
            },
        ],
    }


def _blender_script(script, arguments):
    """A step's script: Blender running one of the bundle's qd scripts in the background. A Python
    with the bpy module reads ``-b -P`` as flags of its own (bytes warnings; no script folder on
    sys.path), so one command line serves both."""
    command = ["-b", "-P", f"{{{{Param.BundleDir}}}}/qd/{script}", "--", *arguments]
    return {"actions": {"onRun": {"command": "{{Param.Blender}}", "args": command}}}
