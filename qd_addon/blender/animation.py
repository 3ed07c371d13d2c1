"""Keyframes across Blender's action APIs (4.2 to 5.x): the demonstrator's state, and the
constant keys that show, hide or place what a render or a baked file shows frame by frame.

Blender 4.4 introduced slotted actions (``Action.fcurve_ensure_for_datablock``, which took a
``group_name`` only later) and 5.0 removed ``Action.fcurves``; these helpers reach the
F-curves of ``qd.w`` and ``qd.q`` through whichever API the running Blender has.
The state is read from the F-curves, so that a frame-change handler sees the new frame's
state before the depsgraph is evaluated (the original properties are stale then).
"""

import bpy
import numpy as np

CHANNELS = tuple(("qd.w", i) for i in range(3)) + tuple(("qd.q", i) for i in range(4))


SLOTTED = "action_slot" in bpy.types.AnimData.bl_rna.properties  # slotted actions, Blender 4.4 and newer


def fcurve_collection(obj):
    """The F-curves of the object's action (for its slot), or () when it has none."""
    animation = obj.animation_data
    action = animation.action if animation else None
    if action is None:
        return ()
    if not SLOTTED:
        return action.fcurves
    channelbag = _channelbag(animation, action)
    return channelbag.fcurves if channelbag is not None else ()


def _channelbag(animation, action):
    """The channelbag of ``action`` (the animation data's) for its slot (slotted actions), or None."""
    slot = animation.action_slot
    if slot is None:
        return None
    layers = action.layers
    strips = layers[0].strips if len(layers) == 1 else ()
    if len(strips) == 1:  # every action that Blender 4.4 to 5.x makes
        return strips[0].channelbag(slot)
    for layer in layers:  # as bpy_extras.anim_utils.action_get_channelbag_for_slot
        for strip in layer.strips:
            channelbag = strip.channelbag(slot)
            if channelbag is not None:
                return channelbag
    return None


def state_fcurves(obj):
    """{(data_path, index): fcurve} of the state channels that are animated."""
    return {
        (fc.data_path, fc.array_index): fc
        for fc in fcurve_collection(obj)
        if (fc.data_path, fc.array_index) in CHANNELS
    }


def geodesic_at(obj, frame):
    """The belt's geodesic w at ``frame``: from its F-curves if animated, else the property.

    Where only q is keyed (by hand), the belt is the shortest one to q: w = log q.
    """
    curves = fcurve_collection(obj)
    if isinstance(curves, tuple):  # not animated
        return tuple(obj.qd.w)
    found = x, y, z = curves.find("qd.w", index=0), curves.find("qd.w", index=1), curves.find("qd.w", index=2)
    if x and y and z and not (x.mute or y.mute or z.mute):  # the usual case, every frame
        return x.evaluate(frame), y.evaluate(frame), z.evaluate(frame)
    w = tuple(obj.qd.w)
    if not any(found):
        keyed_q = [curves.find("qd.q", index=index) for index in range(4)]
        if any(keyed_q):
            from ..core import quat

            q = [c.evaluate(frame) if c is not None else value for c, value in zip(keyed_q, obj.qd.q)]
            return tuple(float(c) for c in quat.log(q if any(q) else quat.ONE))
        return w
    return tuple(
        curve.evaluate(frame) if curve is not None and not curve.mute else value for curve, value in zip(found, w)
    )


GROUP = "qd State"
_ENSURE = bpy.types.Action.bl_rna.functions.get("fcurve_ensure_for_datablock")  # slotted actions


def _ensure_fcurve(obj, data_path, index):
    """The F-curve of ``data_path[index]`` in the object's action, made if missing, in GROUP."""
    animation = obj.animation_data or obj.animation_data_create()
    if animation.action is None:
        animation.action = bpy.data.actions.new(f"{obj.name} state")
    action = animation.action
    if _ENSURE is None:
        return action.fcurves.find(data_path, index=index) or action.fcurves.new(
            data_path, index=index, action_group=GROUP
        )
    if "group_name" in _ENSURE.parameters:
        return action.fcurve_ensure_for_datablock(obj, data_path, index=index, group_name=GROUP)
    curve = action.fcurve_ensure_for_datablock(obj, data_path, index=index)  # no group_name: group it here
    if curve.group is None:
        groups = _channelbag(animation, action).groups
        curve.group = groups.get(GROUP) or groups.new(GROUP)
    return curve


def _remove_points(curve, keep):
    """Remove the keyframes whose frame fails ``keep``, last first (indices stay valid)."""
    doomed = [n for n, point in enumerate(curve.keyframe_points) if not keep(point.co[0])]
    for n in reversed(doomed):
        curve.keyframe_points.remove(curve.keyframe_points[n], fast=True)
    return len(doomed)


def keyframe_states(obj, frames, w, q):
    """Key the states, geodesics ``w`` (n, 3) and quaternions ``q`` (n, 4), at the given frames,
    replacing keys from the first frame on. Returns the number of keys removed (see
    ``keyframe_values``)."""
    w, q = np.asarray(w, dtype=float), np.asarray(q, dtype=float)
    values = {("qd.w", i): (frames, w[:, i]) for i in range(3)}
    values.update({("qd.q", i): (frames, q[:, i]) for i in range(4)})
    return keyframe_values(obj, values)


def keyframe_values(obj, channels, interpolation="LINEAR"):
    """Key {(data_path, index): (frames, values)} on obj, replacing keys from each first frame on.

    Keys later than the first frame belong to motion that this one replaces; they go.
    Interpolation is linear by default: consecutive values are close, and must not overshoot.
    Returns the number of keys removed per channel.
    """
    removed = 0
    for (data_path, index), (frames, channel) in channels.items():
        frames = np.asarray(frames, dtype=float)
        curve = _ensure_fcurve(obj, data_path, index)
        removed += _remove_points(curve, keep=lambda frame, first=frames[0]: frame < first - 1e-6)
        start = len(curve.keyframe_points)
        curve.keyframe_points.add(len(frames))
        points = curve.keyframe_points
        coordinates = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get("co", coordinates)
        coordinates[2 * start :: 2] = frames
        coordinates[2 * start + 1 :: 2] = channel
        points.foreach_set("co", coordinates)
        for point in points[start:]:
            point.interpolation = interpolation
        curve.update()
    return removed // len(channels)


def key_constant(id_data, data_path, frame_values, index=-1):
    """Key ``data_path`` of ``id_data`` (its element ``index`` of an array, or all of it) to each
    (frame, value) of ``frame_values``, each value held until the next key (constant
    interpolation). Blender's own ``keyframe_insert`` makes the keys, so a boolean or an
    integer property's F-curve takes only its own values."""
    owner, _, name = data_path.rpartition(".")
    target = id_data.path_resolve(owner) if owner else id_data
    for frame, value in frame_values:
        if index >= 0:
            getattr(target, name)[index] = value
        else:
            setattr(target, name, value)
        id_data.keyframe_insert(data_path, index=index, frame=frame)
    for curve in fcurve_collection(id_data):
        if curve.data_path == data_path:
            for point in curve.keyframe_points:
                point.interpolation = "CONSTANT"


def key_transforms(obj, frames, matrices):
    """Key ``obj``'s location, rotation (as a quaternion) and scale to each of ``matrices`` (its
    ``matrix_basis``) at its frame of ``frames``, held until the next (constant interpolation)."""
    obj.rotation_mode = "QUATERNION"
    parts = [matrix.decompose() for matrix in matrices]
    for n, path in enumerate(("location", "rotation_quaternion", "scale")):
        key_constant(obj, path, [(frame, part[n]) for frame, part in zip(frames, parts)])


def key_shown(obj, shown, frames):
    """Key ``obj`` visible, in renders and in the viewport, on the frames in ``shown`` only, over
    ``frames`` (ascending; constant interpolation, a key only where the visibility changes)."""
    changes = [f for f in frames if (f in shown) != (f - 1 in shown) or f == frames[0]]
    key_constant(obj, "hide_render", [(f, f not in shown) for f in changes])
    key_constant(obj, "hide_viewport", [(f, f not in shown) for f in changes])
