"""The handlers: every driven object follows its keyed state on every frame, load, undo and render.

The driven objects are of the kinds ``kinds.all_kinds()``, each a module with the interface of
``kinds.Kind``, and the handlers treat them alike. A persistent ``frame_change_pre`` handler
refreshes every driven object of the scene from the state at the new frame, read from the
F-curves: before Blender evaluates a frame, the properties still hold the previous frame's values.
"""

import bpy
from bpy.app.handlers import persistent

from . import follow_updates, kinds
from .blender import lookup, objects, roles, stamp

KINDS = kinds.all_kinds()
ROLES = tuple(kind.ROLE for kind in KINDS)

_rendering = set()  # names of the scenes being rendered
_reported = set()  # names of the objects whose refresh failed (reported once)


def driven(scene):
    """{role: objects} of what the handlers drive in a scene."""
    return lookup.by_role(scene, ROLES)


def refresh_found(found, frame):
    """Refresh the driven objects ``found`` (``driven(scene)``) at ``frame``; the (object, state)
    of each whose kind is ``STAMPED`` (read out in renders)."""
    states = []
    for kind in KINDS:
        for obj in found[kind.ROLE]:
            state = _guarded(kind, obj, frame)
            if kind.STAMPED and state is not None:
                states.append((obj, state))
    return states


def _guarded(kind, obj, frame):
    """One object's refresh, none while it is being edited (``kinds.being_edited``, the Edit Mode
    rule). An error in one object is reported once and does not stop the others."""
    if kinds.being_edited(kind, obj):
        return None
    try:
        return kind.refresh(obj, frame)
    except Exception as error:
        if obj.name not in _reported:
            _reported.add(obj.name)
            print(f"qd: could not update {obj.name!r}: {error}")
        return None


def _frame(scene):
    return scene.frame_current + scene.frame_subframe


@persistent
def on_frame_change(scene, depsgraph=None):
    found = driven(scene)  # the one scan of the scene in a frame change
    follow_updates.found_driven(scene, found)
    states = refresh_found(found, _frame(scene))
    if _rendering and scene.name in _rendering:  # the scene's name is read only while a render runs
        stamp.write(scene, states)


@persistent
def on_render_init(scene, *_args):
    _rendering.add(scene.name)
    frame, found = _frame(scene), driven(scene)
    stamp.write(
        scene, [(obj, kind.shape_state(obj, frame)) for kind in KINDS if kind.STAMPED for obj in found[kind.ROLE]]
    )


@persistent
def on_render_end(scene, *_args):
    _rendering.discard(scene.name)


def migrate(obj):
    """Objects saved by qd 0.1 kept their kind twice, in ``role`` and a flag (``is_belt``):
    a baked belt kept its role with the flag off. The flag, read from the stored data, decides
    for such files."""
    if obj.qd.role == roles.BELT and obj.qd.get("is_belt", 1) == 0:
        obj.qd.role = roles.NONE


@persistent
def on_load(*_args):
    _reported.clear()
    for obj in bpy.data.objects:
        migrate(obj)
    for scene in bpy.data.scenes:
        found = driven(scene)
        if any(found.values()):
            objects.require_interface_lock(scene)
        refresh_found(found, _frame(scene))


HANDLERS = (
    (bpy.app.handlers.frame_change_pre, on_frame_change),
    (bpy.app.handlers.load_post, follow_updates.on_load),  # before on_load, which may mark them again
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_load),
    (bpy.app.handlers.redo_post, on_load),
    (bpy.app.handlers.render_init, on_render_init),
    (bpy.app.handlers.render_complete, on_render_end),
    (bpy.app.handlers.render_cancel, on_render_end),
    (bpy.app.handlers.frame_change_post, follow_updates.on_frame_changed),
    (bpy.app.handlers.depsgraph_update_post, follow_updates.on_change),
)


def register():
    for handlers, function in HANDLERS:
        if function not in handlers:
            handlers.append(function)


def unregister():
    """Remove our handlers, also copies left by an earlier import of this module."""
    for handlers, function in HANDLERS:
        for handler in [
            h
            for h in handlers
            if getattr(h, "__qualname__", None) == function.__qualname__
            and getattr(h, "__module__", None) == function.__module__
        ]:
            handlers.remove(handler)
