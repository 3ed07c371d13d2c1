"""Writing a web twin (--out x.html) with the movie's captions and readout, and the live page (--live).

The twin itself is made by the add-on's ``qd_addon.exports.web_twin`` (the add-on's Export Web Twin
operator writes the same page, with the three.js vendored in the extension); this module shows
its progress and turns bad input into usage errors.
"""

import contextlib
import io
import sys

from .. import safe_write
from ..exports import live_page, web_twin
from ..presentation import pacing
from . import output, presets, readout_glyphs
from .cli import UsageError
from .progress import Progress


def write_twin(scene, preset, animated, out, verbose=False):
    """The twin of a built scene at ``out`` (.html, and .vtt beside it); the paths written.

    The captions are the animated lesson's (the movie's own cues) and the page's readout prints
    what the movie's readout objects show: both lines for one belt, q alone for several. The
    glTF exporter's log lines are kept out of the terminal unless ``verbose``."""
    fps = scene.render.fps / scene.render.fps_base
    lines = 2 if len(animated.belts) == 1 else 1
    angles = animated.belts[0].qd.readout_angles if animated.belts else "radians"
    try:
        with output.quiet(verbose):  # Blender's own lines; its Python stdout still reaches the terminal
            terminal = sys.stdout  # the progress goes here while the exporter's Python lines are hidden
            baking = _Sampling(scene.frame_end - scene.frame_start + 1, terminal)

            def phase(text):
                print(text, file=terminal, flush=True)

            with _python_log_hidden(verbose), readout_glyphs.paused(scene):
                written = web_twin.write(
                    scene,
                    out,
                    title=f"qd: {preset.description}",
                    caption=preset.title,
                    cues=presets.cues_between(animated, scene.frame_start, scene.frame_end, fps),
                    readout=lambda w: readout_glyphs.text(w, lines, angles),
                    frame_done=baking.frame_done,
                    phase=phase,
                )
            return written
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None


class _Sampling:
    """The twin's sampling of its frames as a progress line, timed from the first frame sampled
    (not from the bounds checked before it)."""

    def __init__(self, frames, stream):
        self.frames, self.stream, self.progress = frames, stream, None

    def frame_done(self):
        if self.progress is None:
            self.progress = Progress(self.frames, stream=self.stream, phase="baking the web twin:")
        self.progress.frame_done()
        if self.progress.done == self.frames:
            self.progress.finish()


@contextlib.contextmanager
def _python_log_hidden(verbose):
    """What the glTF exporter prints from Python ("INFO: ...") hidden unless ``verbose``."""
    if verbose:
        yield
        return
    log = io.StringIO()
    with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        yield


def write_live(scene, animated, out, program=""):
    """The live page of a built scene at ``out`` (one .html file), written under a temporary
    name, read back, then renamed; UsageError for a scene the page cannot show."""
    try:
        pace = animated.lesson.pace if animated.lesson is not None else pacing.Pace()
        data = live_page.scene_data(scene, pace, program)
        html = live_page.page(data, "qd: the quaternion demonstrator, live")
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None
    with safe_write.writing(out) as partial:
        partial.write_text(html, encoding="utf-8", newline="\n")
        partial.chmod(0o644)
        try:
            live_page.verify(partial)
        except ValueError as error:
            raise safe_write.Damaged(str(error)) from None
        safe_write.replace(partial, out)
    return [out]
