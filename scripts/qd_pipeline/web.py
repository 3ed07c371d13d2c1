"""Writing a web twin (--out x.html): fetch three.js if the cache lacks it, then write the page.

The twin itself is made by the add-on's ``qd_addon.exports.web_twin`` (the add-on's Export Web Twin
operator writes the same page); this module fetches three.js through
``scripts/setup_web.sh`` (npm, the pinned version) and turns bad input into usage errors.
"""

import contextlib
import io
import subprocess
import sys
from pathlib import Path

from qd_addon.exports import web_twin

from . import output, presets, readout_glyphs
from .cli import UsageError
from .progress import Progress

SETUP = Path(__file__).resolve().parents[1] / "setup_web.sh"


def ensure_three():
    """three.js in the cache, fetched by scripts/setup_web.sh when missing; UsageError if it fails."""
    if web_twin.three_missing() is None:
        return
    result = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, timeout=600)
    if result.returncode != 0 or web_twin.three_missing() is not None:
        last = (result.stderr.strip().splitlines() or ["no message"])[-1]
        raise UsageError(f"cannot fetch three.js {web_twin.THREE_VERSION} for the web twin: {last}")


def write_twin(scene, preset, animated, out, verbose=False):
    """The twin of a built scene at ``out`` (.html, and .vtt beside it); the paths written.

    The captions are the animated lesson's (the movie's own cues) and the page's readout prints
    what the movie's readout objects show: both lines for one belt, q alone for several. The
    glTF exporter's log lines are kept out of the terminal unless ``verbose``."""
    ensure_three()
    fps = scene.render.fps / scene.render.fps_base
    lines = 2 if len(animated.belts) == 1 else 1
    try:
        with output.quiet(verbose):  # Blender's own lines; its Python stdout still reaches the terminal
            baking = Progress(scene.frame_end - scene.frame_start + 1, stream=sys.stdout, phase="baking the web twin:")
            with _python_log_hidden(verbose):
                written = web_twin.write(
                    scene,
                    out,
                    title=f"qd: {preset.description}",
                    caption=preset.title,
                    cues=presets.cues_between(animated, scene.frame_start, scene.frame_end, fps),
                    readout=lambda w: readout_glyphs.text(w, lines),
                    frame_done=baking.frame_done,
                )
            baking.finish()
            return written
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None


@contextlib.contextmanager
def _python_log_hidden(verbose):
    """What the glTF exporter prints from Python ("INFO: ...") hidden unless ``verbose``."""
    if verbose:
        yield
        return
    log = io.StringIO()
    with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        yield
