"""The readout burnt into renders: the render stamp's note, one readout a demonstrator.

Written only while a render runs and only when it changes: a scene setting written every
frame would cost a scene update each time, and a text object re-evaluates its whole curve.
"""

from ..presentation.readout import readout_text


def note(states):
    """The render stamp's note for (belt, w) pairs: each shown readout on one line."""
    return "   |   ".join(
        " ".join(readout_text(w, belt.qd.readout_angles).split())
        for belt, w in states
        if belt.qd.show_readout and not belt.hide_render
    )


def write(scene, states):
    """Burn the readouts of (belt, w) pairs into the scene's renders."""
    text = note(states)
    render = scene.render
    if render.stamp_note_text != text:
        render.stamp_note_text = text


def enable(scene):
    """Burn the readout into renders: the stamp with its note only, dark on a clear band."""
    render = scene.render
    for name in dir(render):
        if name.startswith("use_stamp_") and name not in ("use_stamp_note", "use_stamp_labels"):
            setattr(render, name, False)
    render.use_stamp = render.use_stamp_note = True
    render.use_stamp_labels = False
    render.stamp_font_size = 22
    render.stamp_foreground = (0.02, 0.02, 0.02, 1.0)
    render.stamp_background = (1.0, 1.0, 1.0, 0.0)
