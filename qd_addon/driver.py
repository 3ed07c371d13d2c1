"""The geometry driver: belts follow their state every frame, and on every edit.

A persistent ``frame_change_pre`` handler rebuilds each belt's vertices from the state at
the new frame (read from the F-curves: before evaluation the properties are stale, see
``animation``) and moves the tag to the belt's free end. The result is a pure function of
the frame, so calling it twice (a still render does) changes nothing.

It runs every frame, so it does only what it must: the shape's checks are cached and the
state is handled in plain floats. The quaternion readout costs nothing here: the viewport
draws it (``overlay``), and renders burn it in as the render stamp's note, written only
while a render runs (a text object would re-evaluate its curve, about 2 ms a frame, and a
scene setting written every frame costs a scene update, about 0.1 ms).
"""

import math
from functools import lru_cache

import bpy
import numpy as np
from bpy.app.handlers import persistent
from mathutils import Matrix, Quaternion

from . import animation, build, geometry
from .core import belt as core_belt
from .core import quat

_editing = False
_rendering = set()  # names of the scenes being rendered


@lru_cache(maxsize=64)
def _ribbon(samples, half_width, thickness, length, method):
    return core_belt.Ribbon(samples, half_width, thickness, length, method)


def ribbon_of(settings):
    """The core Ribbon for a belt's shape settings (checked once per distinct shape)."""
    return _ribbon(settings.samples, settings.half_width, settings.thickness, settings.length,
                   settings.spine_method)


def belt_state(w):
    """A stored geodesic as a belt state, a tuple of floats (see ``core.belt.as_belt_state``)."""
    w = tuple(float(c) for c in w)
    return w if math.hypot(*w) <= math.pi else tuple(float(c) for c in core_belt.as_belt_state(w))


def readout_text(w):
    """The quaternion as the paper's qd prints it, and its exponential form."""
    return f"q = {quat.format_quaternion(quat.exp_of_floats(w))}\n    {quat.format_exponential(w)}"


def refresh(belt, frame=None, rebuild=False):
    """Bring a belt and its tag to the state at ``frame`` (default: the properties); the state."""
    settings = belt.qd
    mesh = belt.data
    ribbon = ribbon_of(settings)
    if rebuild or len(mesh.vertices) != 4 * ribbon.samples:
        geometry.build_belt_topology(mesh, ribbon.samples)
    w = belt_state(settings.w if frame is None else animation.geodesic_at(belt, frame))
    vertices = ribbon.vertices(w)
    geometry.write_positions(mesh, vertices)
    tag = build.tag_of(belt)
    if tag is not None:  # at the spine's end x(1), the centre of the last corners
        free_end = [0.5 * (a + b) for a, b in zip(vertices[-4].tolist(), vertices[-1].tolist())]
        tag.matrix_basis = Matrix.LocRotScale(free_end, Quaternion(quat.exp_of_floats(w)), None)
    return w


def stamp_note(states):
    """The render stamp's note for (belt, w) pairs: each shown readout on one line."""
    return "   |   ".join(" ".join(readout_text(w).split()) for belt, w in states
                          if belt.qd.show_readout and not belt.hide_render)


def write_stamp(scene, states):
    """Burn the readouts into renders as the stamp's note (only written when it changes)."""
    note = stamp_note(states)
    render = scene.render
    if render.stamp_note_text != note:
        render.stamp_note_text = note


def state_edited(belt, changed):
    """An edit of w or q in the interface: keep q = e^w, the belt the shortest for an edited q."""
    global _editing
    if _editing or not belt.qd.is_belt:
        return
    _editing = True
    try:
        settings = belt.qd
        if changed == "w":
            w = core_belt.as_belt_state(settings.w)
        else:
            q = np.array(settings.q)
            q = q / np.linalg.norm(q) if np.linalg.norm(q) > 0 else quat.ONE
            w = quat.log(q, axis_at_minus_one=settings.w if np.any(settings.w) else (0, 0, 1))
        settings.w = w
        settings.q = quat.exp(w)
    finally:
        _editing = False
    refresh(belt)


def enable_stamp(scene):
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


def driven(scene):
    """{role: objects} of what the driver moves in a scene (one pass over its objects)."""
    found = {"BELT": [], "DIRAC_RIG": [], "PATHS": []}
    for obj in scene.objects:
        settings = obj.qd
        role = settings.role
        if role in found and (role != "BELT" or settings.is_belt):
            found[role].append(obj)
    return found


def belts(scene):
    return driven(scene)["BELT"]


@persistent
def on_frame_change(scene, depsgraph=None):
    frame = scene.frame_current + scene.frame_subframe
    objects = driven(scene)
    states = []
    for belt in objects["BELT"]:
        w = _guarded(belt, refresh, belt, frame)
        if w is not None:
            states.append((belt, w))
    if objects["DIRAC_RIG"] or objects["PATHS"]:
        _refresh_rigs_and_paths(objects, frame)
    if _rendering and scene.name in _rendering:
        write_stamp(scene, states)


def _refresh_rigs_and_paths(objects, frame):
    from . import dirac_rig, paths_display

    for rig in objects["DIRAC_RIG"]:
        _guarded(rig, dirac_rig.refresh, rig, frame, meshes_of_children=True)
    for display in objects["PATHS"]:
        if display.qd.paths_source is not None:
            _guarded(display, paths_display.refresh, display, frame, meshes_of_children=True)


_reported = set()


def _guarded(obj, update, *arguments, meshes_of_children=False):
    """Run one object's per-frame update. An object whose mesh it writes is left alone while
    in Edit Mode (its mesh is the edit copy): the object's own, and its children's if
    ``meshes_of_children``. An error in one object is reported once and does not stop the others.
    """
    if obj.mode == "EDIT" or (meshes_of_children and any(child.mode == "EDIT" for child in obj.children)):
        return None
    try:
        return update(*arguments)
    except Exception as error:  # noqa: BLE001 - a handler must not raise every frame
        if obj.name not in _reported:
            _reported.add(obj.name)
            print(f"qd: could not update {obj.name!r}: {error}")
        return None


@persistent
def on_render_init(scene, *_args):
    _rendering.add(scene.name)
    frame = scene.frame_current + scene.frame_subframe
    write_stamp(scene, [(belt, belt_state(animation.geodesic_at(belt, frame))) for belt in belts(scene)])


@persistent
def on_render_end(scene, *_args):
    _rendering.discard(scene.name)


@persistent
def on_load(*_args):
    _reported.clear()
    for scene in bpy.data.scenes:
        found = driven(scene)
        if any(found.values()):
            scene.render.use_lock_interface = True  # the driver writes meshes while rendering
        on_frame_change(scene)


HANDLERS = (
    (bpy.app.handlers.frame_change_pre, on_frame_change),
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_load),
    (bpy.app.handlers.redo_post, on_load),
    (bpy.app.handlers.render_init, on_render_init),
    (bpy.app.handlers.render_complete, on_render_end),
    (bpy.app.handlers.render_cancel, on_render_end),
)


def register():
    for handlers, function in HANDLERS:
        if function not in handlers:
            handlers.append(function)


def unregister():
    """Remove our handlers, also copies left by an earlier import of this module."""
    for handlers, function in HANDLERS:
        for handler in [h for h in handlers if getattr(h, "__qualname__", None) == function.__qualname__
                        and getattr(h, "__module__", None) == function.__module__]:
            handlers.remove(handler)
