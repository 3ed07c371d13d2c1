"""What an object's or pose bone's rotation path (``rotation_path``) depends on besides the
frame, as a digest: the keys, drivers and NLA strips of the owner and of everything it hangs
from or is constrained by (parents, constraint targets, bone parents), the constraints'
settings, the parent relations, the rotation modes, and the transforms that nothing animates.

A path sampled when the digest was one is stale once it is another, whatever the rotation at
the current frame: an edit of the last key from 720 to 360 degrees leaves the last frame's
rotation as it was and changes every other. Values that animation sets each frame (a keyed
constraint influence) count by their keys, not by their value at the frame.
"""

import hashlib

import bpy
import numpy as np

from . import animation

MOST_DEPENDENCIES = 64  # objects a path's owner may depend on that ``signature`` follows
_KEY_VALUES = ("co", "handle_left", "handle_right", "interpolation", "easing", "back", "amplitude", "period")
_NOT_SETTINGS = {"rna_type", "active", "name", "hide"}  # a constraint's name, a bone hidden: no motion


def _plain(value):
    """A property's value as plain numbers, strings or bytes (arrays and matrices), an ID by its name."""
    if isinstance(value, bpy.types.ID):
        return value.name
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, bpy.types.bpy_struct):
        return None
    if isinstance(value, (set, frozenset)):  # an enum's flags
        return tuple(sorted(value))
    try:
        return np.asarray(value, dtype=float).tobytes()
    except (TypeError, ValueError):
        return repr(value)


def settings(struct, animated=frozenset()):
    """What a struct (a constraint, an F-curve modifier, an NLA strip, a driver variable's target)
    is set to: its writable properties but collections, those that only show, select or name
    it, and those animated (their paths in ``animated``: their keys count, not the value at the
    current frame); and its type."""
    values = []
    for prop in struct.bl_rna.properties:
        name = prop.identifier
        if prop.type == "COLLECTION" or name in _NOT_SETTINGS or name.startswith(("select", "show_")):
            continue
        if (prop.is_readonly and name != "type") or (animated and _path(struct, name) in animated):
            continue
        values.append((name, _plain(getattr(struct, name))))
    return values


def _path(struct, name):
    try:
        return struct.path_from_id(name)
    except ValueError:  # a struct with no path from its ID
        return None


def _animated_paths(owner):
    """The data paths of an ID that its keys or drivers set."""
    data = getattr(owner, "animation_data", None)
    if data is None:
        return frozenset()
    return frozenset(curve.data_path for curve in (*animation.fcurve_collection(owner), *data.drivers))


def _keys(curve):
    points = curve.keyframe_points
    values = []
    for name in _KEY_VALUES:
        array = np.empty(len(points) * (2 if name.startswith(("co", "handle")) else 1), dtype=np.float64)
        points.foreach_get(name, array)
        values.append(array.tobytes())
    return values


def _curve(curve):
    return [
        curve.data_path,
        curve.array_index,
        curve.mute,
        curve.extrapolation,
        _keys(curve),
        [settings(modifier) for modifier in curve.modifiers],
    ]


def _animation(owner):
    """The keys, drivers and NLA strips that animate an ID (its animation data's settings too)."""
    data = getattr(owner, "animation_data", None)
    if data is None:
        return None
    driven = [
        _curve(curve)
        + [curve.driver.type, curve.driver.expression, curve.driver.use_self]
        + [[variable.type, [settings(target) for target in variable.targets]] for variable in curve.driver.variables]
        for curve in data.drivers
    ]
    strips = [[track.mute, track.is_solo, [_strip(strip) for strip in track.strips]] for track in data.nla_tracks]
    return [settings(data), [_curve(curve) for curve in animation.fcurve_collection(owner)], driven, strips]


def _strip(strip):
    """An NLA strip's settings, its own keys for those it animates (influence, time)."""
    animated = {
        name
        for name, use in (("influence", "use_animated_influence"), ("strip_time", "use_animated_time"))
        if getattr(strip, use)
    }
    values = [(name, value) for name, value in settings(strip) if name not in animated]
    return values + [_curve(curve) for curve in strip.fcurves]


def _animated(obj):
    data = obj.animation_data
    return data is not None and (data.action is not None or len(data.drivers) or len(data.nla_tracks))


def _constraint_targets(constraints):
    for constraint in constraints:
        for name in ("target", "pole_target", "space_object"):
            target = getattr(constraint, name, None)
            if isinstance(target, bpy.types.Object):
                yield target
        for target in getattr(constraint, "targets", ()):  # the Armature constraint's
            if isinstance(target.target, bpy.types.Object):
                yield target.target


def _bone(obj, bone_name, world):
    bone, animated = obj.pose.bones[bone_name], _animated_paths(obj)
    parts = [bone.rotation_mode]
    if not _animated(obj):
        parts.append(_plain(bone.matrix_basis))
    chain, owner = [], bone
    while world and owner is not None and len(chain) < MOST_DEPENDENCIES:
        data = owner.bone
        constraints = [settings(constraint, animated) for constraint in owner.constraints]
        chain.append([owner.name, settings(data), _plain(data.matrix_local), constraints])
        owner = owner.parent
    return parts + chain, list(_constraint_targets(c for b in obj.pose.bones for c in b.constraints)) if world else []


def _object(obj, world):
    """(what the object's own transform depends on, the objects it depends on in turn)."""
    parts = [obj.name, obj.rotation_mode, _animation(obj), _animation(obj.data) if obj.data else None]
    if not _animated(obj):
        parts.append(_plain(obj.matrix_basis))  # nothing animates it: its transform is the same at every frame
    if not world:
        return parts, []
    parts += [
        obj.parent.name if obj.parent else None,
        obj.parent_type,
        obj.parent_bone,
        _plain(obj.matrix_parent_inverse),
        [settings(constraint, _animated_paths(obj)) for constraint in obj.constraints],
    ]
    return parts, ([obj.parent] if obj.parent else []) + list(_constraint_targets(obj.constraints))


def signature(obj, bone_name, space):
    """A digest of what the rotation path of ``obj`` (or its pose bone) in ``space`` depends on
    besides the frame (see the module's docstring): it changes with any edit of their keys,
    constraints or parents, whether or not the current frame's rotation does."""
    world = space == "WORLD"
    parts, pending = _object(obj, world)
    parts = [parts]
    if bone_name and obj.pose is not None and bone_name in obj.pose.bones:
        bone_parts, targets = _bone(obj, bone_name, world)
        parts.append(bone_parts)
        pending += targets
    seen = {obj.name}
    while pending and len(seen) < MOST_DEPENDENCIES:
        other = pending.pop()
        if other.name in seen:
            continue
        seen.add(other.name)
        other_parts, more = _object(other, True)
        parts.append(other_parts)
        pending += more
    return hashlib.sha1(repr(parts).encode()).hexdigest()
