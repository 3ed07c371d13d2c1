"""The movies' quaternion readout: q and its exponential form, typeset, changing every frame.

The readout is a glyph text (``glyphs``) laid out by ``presentation.typeset.readout``, whose fields
keep one width whatever the state and whose glyph count never changes, so a frame rewrites
the glyphs' points only. Each
readout names its belt (custom property ``qd_belt``); a frame-change handler keeps it current.
"""

import contextlib
import functools

import bpy

from ..blender import animation, roles
from ..core.belt import as_belt_state
from ..kinds import follower
from ..presentation import typeset
from . import glyphs


def lines_of(w, lines, angles="radians"):
    """The typeset readout of the belt state w: its first ``lines`` lines (1: q alone), the
    exponent's angle in ``angles`` (``typeset.readout``)."""
    return _typeset(w, lines, angles)[0]


def _typeset(w, lines, angles):
    """(glyphs, their text) of ``lines_of``."""
    return _typeset_state(tuple(float(c) for c in w), lines, angles)


@functools.lru_cache(maxsize=4096)
def _typeset_state(w, lines, angles):
    """``_typeset`` of a state as a tuple of floats, kept for the states seen lately, since a held
    state is shown for many frames and every frame of a pass over the animation asks again."""
    placed = typeset.readout(w, angles=angles)
    if lines != 2:
        placed = tuple(glyph for glyph in placed if glyph.y > -0.5 * typeset.LINE_SPACING)
    return placed, typeset.text_of(placed)


def text(w, lines, angles="radians"):
    """The readout of the belt state w as plain text (its first ``lines`` lines, the angle in
    ``angles``), as a readout object shows it."""
    return _typeset(w, lines, angles)[1]


def text_of(obj):
    """What a readout object shows, as plain text."""
    return glyphs.text_of(obj)


def attach(belt, scene, material, lines=2):
    """A readout in ``scene`` that shows ``belt``'s quaternion every frame (its first ``lines``
    lines: q, then its exponential form, its angle as the belt's Readout Angles say). One em is
    one unit of the object."""
    obj = glyphs.make_text(f"{belt.name} Readout", lines_of((0.0, 0.0, 0.0), lines, belt.qd.readout_angles), material)
    scene.collection.objects.link(obj)
    obj["qd_belt"] = belt
    obj["qd_lines"] = lines
    if update not in bpy.app.handlers.frame_change_pre:
        bpy.app.handlers.frame_change_pre.append(update)
    update(scene)
    return obj


def readouts(scene):
    """(readout, belt) pairs of the scene's live readouts (a demonstrator's or a follower's)."""
    return [
        (obj, obj["qd_belt"])
        for obj in scene.objects
        if obj.get("qd_belt") is not None and obj["qd_belt"].qd.role in (roles.BELT, follower.ROLE)
    ]


def geodesic_at(belt, frame):
    """The belt's state w at ``frame``: from its keys, or for a follower the state its source's
    rotation path has fed it (``follower.state_at``)."""
    if belt.qd.role == follower.ROLE:
        state = follower.state_at(belt, frame)
        return state.w if state is not None else belt.qd.w
    return animation.geodesic_at(belt, frame)


_paused = False


@contextlib.contextmanager
def paused(scene):
    """The readouts left as they are while frames are set (a web twin prints its own), then
    brought to the scene's frame."""
    global _paused
    _paused = True
    try:
        yield
    finally:
        _paused = False
        update(scene)


def update(scene, depsgraph=None):
    if _paused:
        return
    frame = scene.frame_current + scene.frame_subframe
    for obj, belt in readouts(scene):
        state = as_belt_state(geodesic_at(belt, frame))
        glyphs.write(obj, *_typeset(state, obj["qd_lines"], belt.qd.readout_angles))
