"""Render farms: the join plan a folder of frames carries, the movie joined from such a folder
(``--join``), and the Open Job Description job bundle (``--farm-bundle``).

A farm renders a baked scene in chunks on many workers, into one folder, and leaves out the
holds (frames that render like the one before them). The join plan says what a movie of the
folder needs beyond the frames: the frame rate and size, which rendered frame each movie frame
shows (the holds linked), the captions' cues and the chapter marks. Every chunk writes the same plan,
the whole animation's, so any chunk's folder can be joined once every frame is in.

The bundle is a job template in Open Job Description's 2023-09 format with the TASK_CHUNKING
extension (the format of AWS Deadline Cloud, run on one machine by ``openjd run``): a Render
step over the frames to render, in chunks (``farm_chunk`` under stock Blender), and a Join step
(``render --join``) that depends on it. The bundle carries qd's Python package and an entry
script for each step (``qd/farm_chunk.py``, ``qd/render_movie.py``), so a worker needs Blender
and nothing else.
"""

import json
import os
import shutil
import sys
from pathlib import Path

import bpy

from .. import safe_write
from ..presentation import captions
from . import holds, output, presets
from .cli import UsageError

PLAN_FORMAT = "qd join plan 1"
PACKAGE = Path(__file__).resolve().parents[1]  # qd_addon, in a checkout or an installed extension
ENTRIES = {"farm_chunk.py": "farm_chunk", "render_movie.py": "render"}  # a step's script: the module it runs
ENTRY = '''"""A qd render-farm bundle's {script}: runs qd_addon.pipeline.{module}, carried beside it."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the bundle's qd_addon: Blender's -P does not add it

from qd_addon.pipeline import cli, {module}

cli.exit_with({module}.main(cli.command_line_arguments()))
'''
BUNDLE_MARK = "# qd render-farm bundle"  # the template's first line: a folder holding it is ours to replace
TEMPLATE = "template.yaml"
BUNDLE_NAMES = {TEMPLATE, "parameter_values.yaml", "scene.blend", output.JOIN_PLAN, "qd"}


def join_plan(scene, animated, with_chapters):
    """The whole animation's join plan (see the module docstring), as a dict."""
    first, last = scene.frame_start, scene.frame_end
    fps = scene.render.fps / scene.render.fps_base
    frames = list(range(first, last + 1))
    shows = []
    for frame, fresh in zip(frames, holds.distinct_frames(scene, frames)):
        shows.append(frame if fresh else shows[-1])
    cues = presets.cues_between(animated, first, last, fps)
    return {
        "format": PLAN_FORMAT,
        "fps": fps,
        "size": list(output.render_size(scene)),
        "first": first,
        "shows": shows,
        "cues": [[cue.start, cue.end, cue.text] for cue in cues],
        "chapters": presets.chapters(animated, first, last, fps) if with_chapters else None,
    }


def plan_text(plan):
    return json.dumps(plan, ensure_ascii=False) + "\n"


def read_plan(folder, max_frames):
    """The join plan in ``folder`` (at most ``max_frames`` movie frames); UsageError naming what is wrong."""
    path = folder / output.JOIN_PLAN
    try:
        plan = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(
            f"--join {folder}: no {output.JOIN_PLAN} (a folder of frames written by qd holds one)"
        ) from None
    except (OSError, ValueError) as error:
        raise UsageError(f"--join {folder}: cannot read {output.JOIN_PLAN}: {error}") from None
    if not isinstance(plan, dict) or plan.get("format") != PLAN_FORMAT:
        raise UsageError(f"--join {folder}: {output.JOIN_PLAN} is not a {PLAN_FORMAT!r}")
    problem = _plan_problem(plan, max_frames)
    if problem:
        raise UsageError(f"--join {folder}: {output.JOIN_PLAN} is damaged: {problem}")
    return plan


def _plan_problem(plan, max_frames):
    """What is wrong with a join plan's fields, or None."""

    def counts(value):
        return isinstance(value, int) and not isinstance(value, bool) and value >= 0

    shows, cues, chapters = plan.get("shows"), plan.get("cues"), plan.get("chapters")
    if not (isinstance(plan.get("fps"), (int, float)) and 0 < plan["fps"] <= 240):
        return f"its fps is {plan.get('fps')!r}"
    if not (isinstance(plan.get("size"), list) and len(plan["size"]) == 2 and all(map(counts, plan["size"]))):
        return f"its size is {plan.get('size')!r}"
    if not counts(plan.get("first")):
        return f"its first frame is {plan.get('first')!r}"
    if not (isinstance(shows, list) and 0 < len(shows) <= max_frames and all(map(counts, shows))):
        return f"its frames ('shows') are not a list of 1 to {max_frames} frame numbers"
    cue_shape = (counts, counts, lambda text: isinstance(text, str))
    if not (isinstance(cues, list) and all(_shaped(cue, cue_shape) for cue in cues)):
        return "its cues are not [start, end, text] lists"
    chapter_shape = (lambda at: isinstance(at, (int, float)), lambda title: isinstance(title, str))
    if chapters is not None and not (isinstance(chapters, list) and all(_shaped(c, chapter_shape) for c in chapters)):
        return "its chapters are not [seconds, title] lists"
    return None


def _shaped(item, checks):
    return isinstance(item, list) and len(item) == len(checks) and all(check(v) for check, v in zip(checks, item))


def check_same_animation(folder, text):
    """UsageError if ``folder`` holds the frames of another animation (its join plan is not
    ``text``): a chunk adds to the frames of its own animation only."""
    try:
        found = (folder / output.JOIN_PLAN).read_text(encoding="utf-8")
    except FileNotFoundError:
        return
    except (OSError, UnicodeDecodeError) as error:
        raise UsageError(f"--out {folder}: cannot read its {output.JOIN_PLAN}: {error}") from None
    if found != text:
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


def join(folder, out, max_frames, verbose=False):
    """The movie ``out`` with its subtitles from the frames in ``folder`` and its join plan; UsageError
    naming the missing or damaged frames before any work."""
    plan = read_plan(folder, max_frames)
    shows = plan["shows"]
    sources = [folder / f"frame_{shown:04d}.png" for shown in shows]
    missing = sorted({shown for shown, source in zip(shows, sources) if not source.is_file()})
    if missing:
        raise UsageError(f"--join {folder}: {len(missing)} frames are missing: {spans(missing)}")
    size = tuple(plan["size"])
    for source in sorted(set(sources)):
        try:
            safe_write.check_png(source, size)
        except safe_write.Damaged as error:
            raise UsageError(f"--join {folder}: {source.name} is damaged: {error}") from None
    frames = list(range(plan["first"], plan["first"] + len(shows)))
    scene = bpy.context.scene  # Blender's sequencer encodes at this scene's size
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    chapters = [tuple(mark) for mark in plan["chapters"]] if plan["chapters"] else None
    with safe_write.writing(out) as partial, output.quiet(verbose):
        output.write_movie(
            lambda stills: _gather(sources, frames, stills), frames, partial, out, plan["fps"], size, chapters
        )
        safe_write.replace(partial, out)
    output.write_subtitles(out, [captions.Cue(*cue) for cue in plan["cues"]])
    return len(frames)


def _gather(sources, frames, folder):
    """Each movie frame's source as ``folder`` (new and empty)/frame_NNNN.png: linked, or copied
    across file systems."""
    for source, frame in zip(sources, frames):
        target = folder / f"frame_{frame:04d}.png"
        try:
            os.link(source, target)
        except OSError:
            shutil.copyfile(source, target)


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


def write_bundle(scene, plan, folder, movie_name, chunk_size, verbose=False):
    """Bake ``scene`` and write the job bundle ``folder`` (replaced whole); the frames to render."""
    rendered = sorted(set(plan["shows"]))
    with safe_write.writing(folder, folder=True) as partial:
        with output.quiet(verbose):
            output.save_baked(scene, partial / "scene.blend")
        output.write_join_plan(partial, plan_text(plan))
        _copy_sources(PACKAGE, partial / "qd" / "qd_addon")
        for script, module in ENTRIES.items():
            (partial / "qd" / script).write_text(ENTRY.format(script=script, module=module), encoding="utf-8")
        defaults = {
            "Blender": blender_command(),
            "BundleDir": ".",  # default paths are relative to the template's folder
            "OutputDir": "output",
            "Frames": spans(rendered),
            "ChunkSize": chunk_size,
            "MovieName": movie_name,
        }
        template = job_template(movie_name, defaults)
        (partial / TEMPLATE).write_text(f"{BUNDLE_MARK}: {_JSON_IS_YAML}\n{json.dumps(template, indent=2)}\n")
        values = {"parameterValues": [{"name": name, "value": value} for name, value in defaults.items()]}
        (partial / "parameter_values.yaml").write_text(f"# {_JSON_IS_YAML}\n{json.dumps(values, indent=2)}\n")
        safe_write.replace(partial, folder)
    return rendered


_JSON_IS_YAML = "written as JSON, which YAML reads as it is"


def _copy_sources(source, target):
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


PARAMETERS = (
    ("Blender", "STRING", "Blender (or a Python with the bpy module) on the workers"),
    ("BundleDir", "PATH", "this bundle: the baked scene, the join plan and qd's scripts"),
    ("OutputDir", "PATH", "where the frames (OutputDir/frames) and the movie go"),
    ("Frames", "STRING", "the frames to render (the holds are joined from the frame they repeat)"),
    ("ChunkSize", "INT", "frames a Render task renders in one Blender process"),
    ("MovieName", "STRING", "the movie's name: OutputDir/MovieName.mp4, .vtt and .srt"),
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


def job_template(title, defaults):
    """The job template (a dict): Render in chunks, then Join; every parameter defaulting to ``defaults``."""
    frames = "{{Param.OutputDir}}/frames"
    return {
        "specificationVersion": "jobtemplate-2023-09",
        "extensions": ["TASK_CHUNKING"],
        "name": f"qd {title}",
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
                    ],
                ),
            },
            {
                "name": "Join",
                "dependencies": [{"dependsOn": "Render"}],
                "script": _blender_script(
                    "render_movie.py", ["--join", frames, "--out", "{{Param.OutputDir}}/{{Param.MovieName}}.mp4"]
                ),
            },
        ],
    }


def _blender_script(script, arguments):
    """A step's script: Blender running one of the bundle's qd scripts in the background. A Python
    with the bpy module reads ``-b -P`` as flags of its own (bytes warnings; no script folder on
    sys.path), so one command line serves both."""
    command = ["-b", "-P", f"{{{{Param.BundleDir}}}}/qd/{script}", "--", *arguments]
    return {"actions": {"onRun": {"command": "{{Param.Blender}}", "args": command}}}
