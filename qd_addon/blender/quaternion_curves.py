"""Quaternion rotation curves: flips found and made continuous (``core.lift`` on keyframes).

Blender interpolates the four F-curves of ``rotation_quaternion`` component by component. Two
keys q and q' with q . q' < 0 are the same rotations as q and -q', but the interpolation
between them runs through the far side of S^3: the object turns the long way round, by more
than 180 degrees. Negating a key (its value and both handles on all four curves) leaves its
rotation unchanged and brings the interpolation back the short way. The F-curves come from
``animation.fcurve_collection`` (plain actions in 4.2 to 4.3, the slot's channelbag of a
layered action from 4.4 on).
"""

import re
from dataclasses import dataclass

import numpy as np

from ..core import lift
from . import animation

_BONE_PATH = re.compile(r'^pose\.bones\["((?:[^"\\]|\\.)*)"\]\.rotation_quaternion$')
SAMPLES_BETWEEN_KEYS = 32  # evaluations between two keys to measure the interpolated turn
_SAME_FRAME = 1e-3


@dataclass(frozen=True)
class QuaternionCurves:
    """The quaternion F-curves of one object or pose bone (``bone`` empty for the object):
    ``curves`` by component index, None where a component is not animated."""

    obj: object
    bone: str
    curves: tuple

    @property
    def label(self):
        return f"{self.obj.name}: {self.bone}" if self.bone else self.obj.name


@dataclass(frozen=True)
class Flip:
    """Keys ``before`` and ``frame`` of ``owner``: whether the later is on the far side of the
    earlier (``far_side``) and how far the interpolation turns between them (radians)."""

    owner: QuaternionCurves
    before: float
    frame: float
    far_side: bool
    turn: float


def _bone_name(data_path):
    match = _BONE_PATH.match(data_path)
    return match.group(1).replace('\\"', '"').replace("\\\\", "\\") if match else None


def quaternion_curves(obj, bones=None, include_object=True):
    """The QuaternionCurves of ``obj``'s action: the object's own (if ``include_object``) and
    its pose bones' (those named in ``bones``, all if None), in the order of the F-curves."""
    found = {}
    for curve in animation.fcurve_collection(obj):
        if not 0 <= curve.array_index < 4:
            continue
        if curve.data_path == "rotation_quaternion":
            if not include_object:
                continue
            bone = ""
        else:
            bone = _bone_name(curve.data_path)
            if bone is None or (bones is not None and bone not in bones):
                continue
        found.setdefault(bone, [None] * 4)[curve.array_index] = curve
    return [QuaternionCurves(obj, bone, tuple(curves)) for bone, curves in found.items()]


def _rest_value(owner):
    if owner.bone:
        bone = owner.obj.pose.bones.get(owner.bone)
        return tuple(bone.rotation_quaternion) if bone is not None else (1.0, 0.0, 0.0, 0.0)
    return tuple(owner.obj.rotation_quaternion)


def key_frames(owner):
    """The frames keyed on any of the four curves, sorted (keys within 0.001 frame are one)."""
    frames = sorted(point.co[0] for curve in owner.curves if curve is not None for point in curve.keyframe_points)
    merged = []
    for frame in frames:
        if not merged or frame - merged[-1] > _SAME_FRAME:
            merged.append(frame)
    return merged


def evaluate(owner, frames):
    """The interpolated quaternions (n, 4) at ``frames`` (an unanimated component at its value)."""
    rest = _rest_value(owner)
    return np.array(
        [
            [curve.evaluate(frame) if curve is not None else value for curve, value in zip(owner.curves, rest)]
            for frame in frames
        ]
    )


def key_quaternions(owner, frames):
    """The quaternions keyed at ``frames``; ValueError naming the first key that is no rotation
    (zero, infinite or NaN), its owner and frame."""
    keys = evaluate(owner, frames)
    bad = ~lift.rotations(keys)
    if bad.any():
        first = int(np.argmax(bad))
        raise ValueError(
            f"{owner.label}: the key at frame {frames[first]:g} is no rotation ({keys[first].tolist()}): key a rotation there"
        )
    return keys


def interpolated_turn(owner, before, frame):
    """How far the interpolation from key ``before`` to key ``frame`` turns (``lift.path_turn`` of
    SAMPLES_BETWEEN_KEYS evaluations), over the samples that are rotations: between q and -q the
    components pass through zero, where the rotation jumps by a full turn on S^3."""
    samples = evaluate(owner, np.linspace(before, frame, SAMPLES_BETWEEN_KEYS + 1))
    return lift.path_turn(samples[lift.rotations(samples)])


def find_flips(owner):
    """The Flips of one owner: each pair of consecutive keys where the later lies on the far
    side of the earlier (q . q' < 0) or the interpolation between them turns by more than 180
    degrees (``interpolated_turn``). ValueError for a key that is no rotation."""
    frames = key_frames(owner)
    if len(frames) < 2:
        return []
    far = set(lift.flips(key_quaternions(owner, frames)))
    flips = []
    for n in range(1, len(frames)):
        turn = interpolated_turn(owner, frames[n - 1], frames[n])
        if n in far or turn > np.pi + 1e-9:
            flips.append(Flip(owner, frames[n - 1], frames[n], n in far, turn))
    return flips


def _point_at(curve, frame):
    return next((point for point in curve.keyframe_points if abs(point.co[0] - frame) <= _SAME_FRAME), None)


def negations(owner):
    """The keyframe points to negate (on all four curves) so that each key lies on the side of the
    key before it once that one is fixed; the first key stays. ValueError, naming the key, when a
    key to negate is not keyed on all four curves (nothing is changed)."""
    frames = key_frames(owner)
    if len(frames) < 2:
        return []
    signs = lift.continuous_signs(key_quaternions(owner, frames))
    points = []
    for frame in (frame for frame, sign in zip(frames, signs) if sign < 0):
        at = [_point_at(curve, frame) if curve is not None else None for curve in owner.curves]
        if any(point is None for point in at):
            raise ValueError(
                f"{owner.label}: the key at frame {frame:g} is not on all four quaternion curves "
                "(W, X, Y, Z); key all four there first"
            )
        points.append(at)
    return points


def negate(owner, points):
    """Negate the keys ``points`` (from ``negations``): values and both handles, so every key's
    rotation stays (q and -q are one rotation); the number of keys negated."""
    for key in points:
        for point in key:
            point.co[1] = -point.co[1]
            point.handle_left[1] = -point.handle_left[1]
            point.handle_right[1] = -point.handle_right[1]
    if points:
        for curve in owner.curves:
            curve.update()
    return len(points)


def make_continuous(owner):
    """Negate the keys that lie on the far side of the key before; how many were negated."""
    return negate(owner, negations(owner))
