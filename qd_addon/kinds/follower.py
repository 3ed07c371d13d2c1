"""A demonstrator that follows an object's (or pose bone's) own rotation: its belt is the double
cover of the animator's rotation path (``core.lift``).

The follower is a demonstrator (``demonstrator_rig``) whose belt has the role FOLLOWER and
points at its source (``qd.follow_source``, ``qd.follow_bone``, ``qd.follow_space``). The
source's rotation is sampled once per frame of the scene's range (``blender.rotation_path``,
which sets each frame: the evaluated rotation, parents and constraints included) and stored on
the belt (``belt["qd_follow_path"]``, saved with the file). The belt at frame f is the regulated
demonstrator's state after it has been fed the lift of the path from the first frame to f
(``lift.belt_states``): computed once per path and cached, so the state at a frame depends on
the path up to it only, never on the order frames were shown in. Sampling needs frame changes,
which a frame-change handler cannot make: ``path_matches`` compares the stored path with the
source's rotation as evaluated now, and ``follow_updates`` samples again, outside the handlers,
where they differ (``qd.update_follow_path`` does it by hand).

The belt starts untwisted on the first frame and the tag turns as the source turns: with q_0
the source's rotation on the first frame and c the stand's (it maps the paper's coordinates to
Blender's), the belt is fed c* (q q_0*) c, whose tag then shows q q_0* c in the world. So after
the source has turned by 360 degrees the belt has a full twist, after 720 none (section 5.1).
"""

import uuid

import bpy
import numpy as np
from mathutils import Vector

from ..blender import path_signature, roles, rotation_path
from ..core import lift, quat
from . import demonstrator_rig

ROLE = roles.FOLLOWER
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (roles.FOLLOWER, "Follower", "A belt that follows an object's rotation: the double cover of its rotation path", 13),
)
STAMPED = False
PATH, FIRST = "qd_follow_path", "qd_follow_first"
SIGNATURE = "qd_follow_signature"  # what the path depends on, when it was sampled (path_signature.signature)
TOKEN = "qd_follow_token"  # new with every path stored (undo brings back the old pair): the cache's key
PLACEMENTS = ("BESIDE", "ORIGIN")
_cache = {}  # belt.session_uid: (key, states)


def owner_size(source, bone_name):
    """The source's size in the world: its bounding box's largest side, a bone's length (1 when
    it has none, as an empty has)."""
    if bone_name:
        size = source.pose.bones[bone_name].length * max(source.matrix_world.to_scale())
    else:
        size = max(source.dimensions)
    return size if size > 1e-6 else 1.0


def owner_location(source, bone_name):
    if bone_name:
        return source.matrix_world @ source.pose.bones[bone_name].head
    return source.matrix_world.translation.copy()


def attach(context, source, bone_name="", space="WORLD", placement="BESIDE"):
    """Add a follower for ``source`` (or its pose bone): its stand beside the source or at its
    origin, scaled to its size, and the path sampled; returns the belt. ValueError (nothing
    added) for an unknown space or placement, or a bone the source lacks."""
    if placement not in PLACEMENTS:
        raise ValueError(f"unknown placement {placement!r}: expected one of {', '.join(PLACEMENTS)}")
    if space not in rotation_path.SPACES:
        raise ValueError(f"unknown rotation space {space!r}: expected one of {', '.join(rotation_path.SPACES)}")
    if bone_name and (source.pose is None or bone_name not in source.pose.bones):
        raise ValueError(f"{source.name!r} has no pose bone {bone_name!r}")
    scene = context.scene
    rotations = _sampled(scene, source, bone_name, space)
    lift.check_path(rotations)  # with the demonstrator's default epsilon and s_max, the belt's own
    size = owner_size(source, bone_name)
    location = owner_location(source, bone_name)
    if placement == "BESIDE":
        location += Vector((1.5 * size, 0.0, 0.0))
    belt = demonstrator_rig.add_demonstrator(context, location=location)
    belt.parent.scale = (size, size, size)
    belt.qd.role = ROLE
    belt.qd.follow_source, belt.qd.follow_bone, belt.qd.follow_space = source, bone_name, space
    belt.parent.name = f"Belt of {source.name}" + (f": {bone_name}" if bone_name else "")
    _store(belt, scene, rotations)
    refresh(belt, scene.frame_current)
    return belt


sampling = False  # True while ``sample_path`` sets frames: the handlers' checks then wait


def sample_path(belt, scene):
    """Sample the source's rotation over the scene's frame range and store it on the belt.
    ValueError when the source is gone or the bone missing."""
    settings = belt.qd
    if settings.follow_source is None:
        raise ValueError(f"{belt.name!r} follows no object: its source was deleted")
    return _store(belt, scene, _sampled(scene, settings.follow_source, settings.follow_bone, settings.follow_space))


def _sampled(scene, source, bone_name, space):
    global sampling
    sampling = True
    try:
        return rotation_path.sample(scene, source, bone_name, space, scene.frame_start, scene.frame_end)
    finally:
        sampling = False


def _store(belt, scene, rotations):
    settings = belt.qd
    belt[PATH] = rotations.ravel().tolist()
    belt[FIRST] = scene.frame_start
    belt[SIGNATURE] = path_signature.signature(settings.follow_source, settings.follow_bone, settings.follow_space)
    belt[TOKEN] = uuid.uuid4().hex
    return len(rotations)


def path_matches(belt, scene, tolerance=1e-6, edits=True):
    """Whether the stored path is still the source's: it covers the scene's frame range, holds the
    source's rotation as evaluated at the scene's frame (q or -q) and, with ``edits``, what it
    depends on is as it was sampled (``path_signature.signature``: an edit of the keys, the
    constraints or the parents that leaves this frame's rotation as it was). False when the
    animation has changed since sampling."""
    source, bone = belt.qd.follow_source, belt.qd.follow_bone
    if PATH not in belt or source is None or (bone and bone not in source.pose.bones):
        return source is None  # a follower of nothing has nothing to sample
    stored = len(belt[PATH]) // 4
    first = belt.get(FIRST, 0)
    if (first, first + stored - 1) != (scene.frame_start, scene.frame_end):
        return False
    if edits and SIGNATURE in belt and belt[SIGNATURE] != path_signature.signature(source, bone, belt.qd.follow_space):
        return False
    index = scene.frame_current - first
    if not 0 <= index < stored or scene.frame_subframe:
        return True
    now = rotation_path.rotation(rotation_path.owner_matrix(source, bone, belt.qd.follow_space))
    sampled = belt[PATH][4 * index : 4 * index + 4]
    return abs(sum(a * b for a, b in zip(now, sampled))) >= 1.0 - tolerance


def _stand_rotation(belt):
    root = belt.parent
    return tuple(root.matrix_world.to_quaternion()) if root is not None else tuple(quat.ONE)


def states(belt):
    """The demonstrator's states along the stored path, one per sampled frame (cached)."""
    if PATH not in belt:
        return []
    c = _stand_rotation(belt)
    key = (belt.get(TOKEN), c, belt.qd.epsilon, belt.qd.s_max)
    cached = _cache.get(belt.session_uid)
    if cached is None or cached[0] != key:
        if len(_cache) >= 64:
            _cache.clear()
        path = np.asarray(belt[PATH], dtype=float).reshape(-1, 4)
        relative = quat.mul(path, quat.conj(path[0]))
        conjugated = quat.mul(quat.mul(quat.conj(c), relative), c)
        cached = _cache[belt.session_uid] = (key, lift.belt_states(conjugated, belt.qd.epsilon, belt.qd.s_max))
    return cached[1]


def state_at(belt, frame):
    """The state at ``frame`` (clamped to the sampled range; None: the scene's current frame)."""
    found = states(belt)
    if not found:
        return None
    if frame is None:
        scenes = belt.users_scene
        frame = scenes[0].frame_current if scenes else bpy.context.scene.frame_current
    index = min(max(round(frame) - belt.get(FIRST, 0), 0), len(found) - 1)
    return found[index]


def refresh(belt, frame=None):
    """Draw the belt and tag for the stored path at ``frame``; the belt state w (None if unsampled)."""
    w = shape_state(belt, frame)
    return None if w is None else demonstrator_rig.draw(belt, w)


def shape_state(belt, frame=None):
    """The belt state w at ``frame`` along the stored path, a tuple (None if unsampled)."""
    state = state_at(belt, frame)
    return None if state is None else tuple(float(c) for c in state.w)


def mesh_shapes(belt, w):
    """The vertices ``refresh`` writes for the belt state w (none if unsampled: the belt is left as it is)."""
    return {} if w is None else demonstrator_rig.mesh_shapes(belt, w)


def bake_targets(belt):
    return demonstrator_rig.bake_targets(belt)


def written(belt):
    return demonstrator_rig.written(belt)
