"""The geometry driver: belts follow their state every frame, and on every edit.

A persistent ``frame_change_pre`` handler rebuilds each belt's vertices from the state at
the new frame (read from the F-curves: before evaluation the properties are stale, see
``animation``), moves the tag to the belt's free end and writes the readout. The result is
a pure function of the frame, so calling it twice (a still render does) changes nothing.
"""

import bpy
import numpy as np
from bpy.app.handlers import persistent
from mathutils import Matrix

from . import animation, build, geometry
from .core import belt as core_belt
from .core import quat

_editing = False


def readout_text(w):
    """The quaternion as the paper's qd prints it, and its exponential form."""
    return f"q = {quat.format_quaternion(quat.exp(w))}\n     {quat.format_exponential(w)}"


def refresh(belt, frame=None, rebuild=False):
    """Bring a belt, its tag and its readout to the state at ``frame`` (default: the properties)."""
    settings = belt.qd
    mesh = belt.data
    if rebuild or len(mesh.vertices) != 4 * settings.samples:
        geometry.build_belt_topology(mesh, settings.samples)
    w = core_belt.as_belt_state(settings.w if frame is None else animation.geodesic_at(belt, frame))
    geometry.write_belt(mesh, settings, w)
    tag, readout = build.demonstrator_parts(belt)
    if tag is not None:
        position, rotation = core_belt.tag_pose(w, settings.length)
        matrix = np.eye(4)
        matrix[:3, :3], matrix[:3, 3] = rotation, position
        tag.matrix_basis = Matrix(matrix.tolist())
    if readout is not None:
        readout.hide_viewport = readout.hide_render = not settings.show_readout
        body = readout_text(w)
        if readout.data.body != body:
            readout.data.body = body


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


def belts(scene):
    return [obj for obj in scene.objects if obj.qd.is_belt]


@persistent
def on_frame_change(scene, depsgraph=None):
    frame = scene.frame_current + scene.frame_subframe
    for belt in belts(scene):
        refresh(belt, frame)


@persistent
def on_load(*_args):
    for scene in bpy.data.scenes:
        on_frame_change(scene)


HANDLERS = (
    (bpy.app.handlers.frame_change_pre, on_frame_change),
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_load),
    (bpy.app.handlers.redo_post, on_load),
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
