"""Writing a web twin (--out x.html): fetch three.js if the cache lacks it, then write the page.

The twin itself is made by the add-on's ``qd_addon.web_twin`` (the add-on's Export Web Twin
operator writes the same page); this module fetches three.js through
``scripts/setup_web.sh`` (npm, the pinned version) and turns bad input into usage errors.
"""

import subprocess
from pathlib import Path

from qd_addon import web_twin
from qd_addon.core.readout import readout_text

from .cli import UsageError

SETUP = Path(__file__).resolve().parents[1] / "setup_web.sh"


def ensure_three():
    """three.js in the cache, fetched by scripts/setup_web.sh when missing; UsageError if it fails."""
    if web_twin.three_missing() is None:
        return
    result = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, timeout=600)
    if result.returncode != 0 or web_twin.three_missing() is not None:
        last = (result.stderr.strip().splitlines() or ["no message"])[-1]
        raise UsageError(f"cannot fetch three.js {web_twin.THREE_VERSION} for the web twin: {last}")


def write_twin(scene, preset, out, cues=None, readout=readout_text):
    """The twin of a built scene at ``out`` (.html, and .vtt beside it); the paths written.

    ``cues``: the lesson's captions when the scene was keyed from a pacing timeline
    (``core.captions.cues(timeline)``); without them the captions come from the preset's
    caption and the states reached. ``readout(w)``: the text the movie's readout shows for a
    belt state w (the page prints it as it is)."""
    ensure_three()
    try:
        return web_twin.write(scene, out, title=f"qd: {preset.description}", caption=preset.caption, cues=cues,
                              readout=readout)
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None
