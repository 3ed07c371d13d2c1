"""Render one chunk of a qd render-farm bundle's frames with stock Blender, no add-on needed:

    blender -b -P qd/farm_chunk.py -- SCENE.blend FRAMES FOLDER PLAN [--verbose]
    python  -b -P qd/farm_chunk.py -- SCENE.blend FRAMES FOLDER PLAN   (a Python with the bpy module)

FRAMES is an Open Job Description range expression such as 1-9,12,20-30:2 (the bundle's Render
step passes its chunk). Each frame is rendered under a temporary name in FOLDER, read back whole
and renamed into place, so chunks rendering into one folder at the same time never leave a
broken frame; after the chunk's first frame, each renders only where it changed
(``pipeline.regions``); PLAN (what render_movie.py --join needs) is copied beside them the same way. The
folder is claimed shared: chunks coexist, a whole run into it is refused while they render.
Blender's own lines (the file read, each frame saved, OpenGL's warnings) are shown only with
--verbose. Exit status as render_movie.py's: 0 done, 2 bad input, 1 a failure, 130 and 143 for
signals.
"""

import collections
import re
import shutil
from pathlib import Path

import bpy

from .. import safe_write
from . import cli, farm, output, regions
from .cli import UsageError

PROGRAM = "farm_chunk.py"
RANGE_PART = re.compile(r"(\d+)(?:-(\d+)(?::(\d+))?)?")


def frames_of(expression, first, last):
    """The frames of a range expression, each within first..last; UsageError otherwise."""
    frames = []
    for part in expression.split(","):
        match = RANGE_PART.fullmatch(part.strip())
        if not match:
            raise UsageError(
                f"FRAMES must be a range expression such as 1-9,12, got {expression[:40]!r}{'...' if len(expression) > 40 else ''}"
            )
        start, end, step = (int(group) if group else None for group in match.groups())
        end = start if end is None else end
        if not first <= start <= end <= last or step == 0:
            raise UsageError(f"FRAMES {part}: the scene has frames {first} to {last}")
        frames += range(start, end + 1, step or 1)
    return frames


def render_whole(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)


def render_chunk(argv):
    verbose = argv[4:] == ["--verbose"]
    if len(argv) - verbose != 4:
        raise UsageError("expected SCENE.blend FRAMES FOLDER PLAN [--verbose]")
    blend, expression, folder, plan = argv[0], argv[1], Path(argv[2]), Path(argv[3])
    if not Path(blend).is_file():
        raise UsageError(f"no such file: {blend}")
    with cli.quiet(verbose):
        bpy.ops.wm.open_mainfile(filepath=str(Path(blend).resolve()))
    scene = bpy.context.scene
    frames = frames_of(expression, scene.frame_start, scene.frame_end)
    shown = collections.Counter(farm.read_plan(plan, farm.LAST_FRAME + 1, str(plan))["shows"])
    smoothing = scene.display.render_aa
    fractions = []  # of each frame, rendered
    claim = safe_write.claimed(folder, shared=True)
    with claim, cli.quiet(verbose), regions.Regions(scene, output.render_size(scene)) as renderer:
        folder.mkdir(exist_ok=True)
        for frame in frames:
            scene.frame_set(frame)
            scene.display.render_aa = output.anti_aliasing(scene, smoothing, held=shown[frame] > 1)  # as a local run
            final = folder / f"frame_{frame:04d}.png"
            with safe_write.writing(final) as partial:
                renderer.render(partial.resolve(), render_whole)
                safe_write.check_png(partial, output.render_size(scene))
                safe_write.replace(partial, final)
            fractions.append(renderer.fraction)
        final = folder / output.JOIN_PLAN
        with safe_write.writing(final) as partial:
            shutil.copyfile(plan, partial)
            safe_write.replace(partial, final)
    print(cli.one_line(f"{PROGRAM}: rendered frames {expression} into {folder}{_share_rendered(fractions)}"))


def _share_rendered(fractions):
    """How much of the picture the frames after the first rendered, where only what changed is
    rendered (Cycles, EEVEE: ``regions``); nothing for an engine that renders whole frames."""
    after_first = [fraction for fraction in fractions[1:] if fraction is not None]
    if not after_first:
        return ""
    return f", the frames after the first {100 * sum(after_first) / len(after_first):.0f}% of the picture on average"


def main(argv, program=PROGRAM):
    """The command: its exit status (see ``cli.run``)."""
    return cli.run(program, render_chunk, argv)
