"""Writing a web twin (--out x.html) with the movie's captions and readout.

The twin itself is made by the add-on's ``qd_addon.exports.web_twin`` (the add-on's Export Web Twin
operator writes the same page, with the three.js vendored in the extension); this module turns
bad input into usage errors.
"""

from qd_addon.exports import web_twin

from . import presets, readout_glyphs
from .cli import UsageError


def write_twin(scene, preset, animated, out):
    """The twin of a built scene at ``out`` (.html, and .vtt beside it); the paths written.

    The captions are the animated lesson's (the movie's own cues) and the page's readout prints
    what the movie's readout objects show: both lines for one belt, q alone for several."""
    fps = scene.render.fps / scene.render.fps_base
    lines = 2 if len(animated.belts) == 1 else 1
    try:
        return web_twin.write(
            scene,
            out,
            title=f"qd: {preset.description}",
            caption=preset.title,
            cues=presets.cues_between(animated, scene.frame_start, scene.frame_end, fps),
            readout=lambda w: readout_glyphs.text(w, lines),
        )
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None
