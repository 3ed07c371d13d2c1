"""Keyframes across Blender's action APIs (4.2 to 5.x): the demonstrator's state, and the
constant keys that show, hide or place what a render or a baked file shows frame by frame.

Blender 4.4 introduced slotted actions (``Action.fcurve_ensure_for_datablock``, which took a
``group_name`` only later) and 5.0 removed ``Action.fcurves``; these helpers reach the
F-curves of ``qd.w`` and ``qd.q`` through whichever API the running Blender has.
The state is read from the F-curves, so that a frame-change handler sees the new frame's
state before the depsgraph is evaluated (the original properties are stale then). It is keyed
twice, as w and as q = e^w, and an edit of either is honoured: the belt follows w, except at
the frames where the q keys differ from the ones qd keyed (``geodesic_at``).
"""

import math

import bpy
import numpy as np

from ..core import quat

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

    The state is keyed twice, as w and as q = e^w, and an edit of either is honoured. The belt
    follows the w keys, except where the q keys differ from the ones qd keyed (``keyed_q``: an
    edit in the Graph Editor, a key moved or deleted, a modifier) at the whole frames around
    ``frame``: there the tag follows q and the belt takes the geodesic from 1 to q of eq. 13,
    the shortest, w = log q (at -1, about the keyed w's axis). Where only q is keyed (by hand),
    the belt is likewise the shortest one to q.
    """
    curves = fcurve_collection(obj)
    if isinstance(curves, tuple):  # not animated
        return tuple(obj.qd.w)
    found = x, y, z = curves.find("qd.w", index=0), curves.find("qd.w", index=1), curves.find("qd.w", index=2)
    if x and y and z and not (x.mute or y.mute or z.mute):  # the usual case, every frame
        w = x.evaluate(frame), y.evaluate(frame), z.evaluate(frame)
        keyed_q = [curves.find("qd.q", index=index) for index in range(4)]
        if all(keyed_q) and q_edited(obj, keyed_q, frame):
            return _geodesic_to([curve.evaluate(frame) for curve in keyed_q], w)
        return w
    w = tuple(obj.qd.w)
    if not any(found):
        keyed_q = [curves.find("qd.q", index=index) for index in range(4)]
        if any(keyed_q):
            q = [c.evaluate(frame) if c is not None else value for c, value in zip(keyed_q, obj.qd.q)]
            return _geodesic_to(q, (0.0, 0.0, 0.0))
        return w
    return tuple(
        curve.evaluate(frame) if curve is not None and not curve.mute else value for curve, value in zip(found, w)
    )


def _geodesic_to(q, w):
    """The shortest geodesic from 1 to ``q`` (1 if zero), eq. 13: w = log q, about ``w``'s axis
    (k if none) at -1."""
    axis = w if any(w) else (0.0, 0.0, 1.0)
    return tuple(float(c) for c in quat.log(q if any(q) else quat.ONE, axis_at_minus_one=axis))


KEYED_Q = "qd_keyed_q"  # the q keys qd keyed (single precision): [first frame, q at it (4), at the next, ...]
MOST_GAP = 10_000  # frames between keyed runs recorded as unkeyed; an earlier run further off is forgotten
Q_TOLERANCE = 1e-6  # a q key differing by more than this from the one qd keyed was edited


def keyed_q(obj, frame):
    """The q qd keyed at the whole ``frame`` (4 floats), or None where it keyed none."""
    record = obj.get(KEYED_Q)
    if record is None or len(record) < 5:
        return None
    row = int(frame - record[0])
    if not 0 <= row < (len(record) - 1) // 4:
        return None
    q = record[1 + 4 * row : 5 + 4 * row]
    return None if q[0] != q[0] else q  # NaN: a frame between keyed runs


def q_edited(obj, q_curves, frame):
    """Whether the q F-curves ``q_curves`` (four, unmuted) evaluate otherwise than the q that qd
    keyed at a whole frame around ``frame`` (the frame itself if whole)."""
    if any(curve.mute for curve in q_curves):
        return False
    for whole in {math.floor(frame), math.ceil(frame)}:
        keyed = keyed_q(obj, whole)
        if keyed is not None and any(
            abs(curve.evaluate(whole) - value) > Q_TOLERANCE for curve, value in zip(q_curves, keyed)
        ):
            return True
    return False


def _record_keyed_q(obj, frames, q):
    """Record the q keys at ``frames`` (whole, ascending, consecutive) in ``obj[KEYED_Q]``,
    replacing the record from the first frame on (as the keys are)."""
    frames = np.asarray(frames, dtype=float)
    if len(frames) == 0 or np.any(frames != np.round(frames)) or np.any(np.diff(frames) != 1):
        obj.pop(KEYED_Q, None)  # keys qd did not key a frame each: nothing recorded, w decides
        return
    rows = np.empty((0, 4), dtype=np.float32)
    first = frames[0]
    record = obj.get(KEYED_Q)
    if record is not None and len(record) >= 5:
        kept = np.asarray(record[1:], dtype=np.float32).reshape(-1, 4)[: max(int(frames[0] - record[0]), 0)]
        gap = int(frames[0] - record[0]) - len(kept)
        if len(kept) and gap <= MOST_GAP:
            rows, first = np.vstack([kept, np.full((gap, 4), np.nan, dtype=np.float32)]), float(record[0])
    rows = np.vstack([rows, np.asarray(q, dtype=np.float32)])
    obj[KEYED_Q] = np.concatenate([[first], rows.ravel()]).tolist()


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
    replacing keys from the first frame on, and record the q keys (``obj[KEYED_Q]``, saved with
    the file), so that an edit of them is told from the keys qd made (``geodesic_at``).
    Returns the number of keys removed (see ``keyframe_values``)."""
    w, q = np.asarray(w, dtype=float), np.asarray(q, dtype=float)
    values = {("qd.w", i): (frames, w[:, i]) for i in range(3)}
    values.update({("qd.q", i): (frames, q[:, i]) for i in range(4)})
    removed = keyframe_values(obj, values)
    _record_keyed_q(obj, frames, q)
    return removed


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
