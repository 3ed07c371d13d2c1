"""Followers kept up with their sources: a belt's stored rotation path sampled again when the
source's animation changes (``kinds.follower``).

After each frame change and each edit, ``check`` compares every follower's stored path with its
source's rotation as Blender has just evaluated it, and what the path depends on (the keys,
constraints and parents: ``path_signature.signature``) with what it was when sampled, except
during playback, when nothing is edited; a follower whose path differs is marked stale and a
timer samples it again. Sampling sets frames, which no handler may do, and would disturb
playback, so the timer waits for the playback to stop. Without an event loop (``blender -b``)
timers do not run: the pipeline samples when it builds the scene, and ``resample_stale`` does it
on demand. ``on_frame_changed`` and ``on_change`` are registered with the add-on's other handlers
(``handlers.HANDLERS``); a frame change's check takes the followers that its refresh found
(``found_driven``) rather than scanning the scene again.
"""

import bpy
from bpy.app.handlers import persistent

from .blender import lookup
from .kinds import follower

RETRY_SECONDS = 0.5  # while the animation plays
_stale = set()  # (scene name, belt name)
_found = None  # (scene pointer, followers) that the refresh of the frame change under way found


def check(scene, followers=None, edits=True):
    """Mark the scene's followers (found here if not given) whose path no longer matches their
    source (``follower.path_matches``, with ``edits``); schedule a resampling."""
    if follower.sampling:
        return
    if followers is None:
        followers = lookup.by_role(scene, (follower.ROLE,))[follower.ROLE]
    for belt in followers:
        if (scene.name, belt.name) not in _stale and not follower.path_matches(belt, scene, edits=edits):
            _stale.add((scene.name, belt.name))
    if _stale and not bpy.app.timers.is_registered(resample_stale):
        bpy.app.timers.register(resample_stale, first_interval=0.1)


def is_stale(scene, belt):
    return (scene.name, belt.name) in _stale


def _playing():
    manager = bpy.context.window_manager
    return manager is not None and any(
        window.screen and window.screen.is_animation_playing for window in manager.windows
    )


def resample_stale():
    """Sample every stale follower's path again and redraw it (a timer: None when done, else the
    seconds until it tries again, while the animation plays)."""
    if _playing():
        return RETRY_SECONDS
    for scene_name, belt_name in sorted(_stale):
        scene, belt = bpy.data.scenes.get(scene_name), bpy.data.objects.get(belt_name)
        if scene is None or belt is None or belt.qd.role != follower.ROLE:
            continue
        try:
            follower.sample_path(belt, scene)
        except (ValueError, KeyError) as error:
            print(f"qd: could not follow {belt.qd.follow_source.name if belt.qd.follow_source else '?'}: {error}")
            continue
        follower.refresh(belt, scene.frame_current)
    _stale.clear()
    return None


def found_driven(scene, found):
    """Hand the scene's followers among its driven objects ``found`` ({role: objects}, found by a
    frame change's refresh, frame_change_pre) to the same frame change's check (frame_change_post)."""
    global _found
    _found = (scene.as_pointer(), found[follower.ROLE])


@persistent
def on_frame_changed(scene, depsgraph=None):
    global _found
    found, _found = _found, None
    if found is None or found[0] != scene.as_pointer():
        check(scene, edits=not _playing())
    elif found[1]:
        check(scene, found[1], edits=not _playing())


@persistent
def on_change(scene, depsgraph=None):
    check(scene)


@persistent
def on_load(*_args):
    """A file opened: forget the stale followers, which were named in the file before."""
    global _found
    _stale.clear()
    _found = None


def stop():
    """Forget the stale followers and the pending resampling (the add-on is being disabled)."""
    global _found
    if bpy.app.timers.is_registered(resample_stale):
        bpy.app.timers.unregister(resample_stale)
    _stale.clear()
    _found = None
