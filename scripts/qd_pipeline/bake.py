"""Baking a demonstrator scene so that stock Blender renders it with no add-on installed.

The add-on rebuilds belts, Dirac belts and quaternion paths every frame; a render farm's
Blender has no add-on. Baking replaces that with data Blender animates by itself: one shape
key a frame for each driven mesh or curve (its value keyed 1 on its frame and 0 elsewhere,
with constant interpolation), keyed transforms for tags, inner objects and markers, and one
readout object per distinct text, shown only on its frames. Each kind of driven object says
what to bake (``bake_targets``); the baked objects stop being driven (their role cleared), so
a Blender that does have the add-on renders the same baked frames.
"""

import numpy as np

from qd_addon import animation, handlers

from . import readout as readout_glyphs


def _key_constant(id_data, data_path, frame_values, index=-1):
    for frame, value in frame_values:
        setattr_path(id_data, data_path, value, index)
        id_data.keyframe_insert(data_path, index=index, frame=frame)
    for curve in _fcurves(id_data, data_path):
        for point in curve.keyframe_points:
            point.interpolation = "CONSTANT"


def setattr_path(id_data, data_path, value, index):
    owner, _, name = data_path.rpartition(".")
    target = id_data.path_resolve(owner) if owner else id_data
    if index >= 0:
        getattr(target, name)[index] = value
    else:
        setattr(target, name, value)


def _fcurves(id_data, data_path):
    return [curve for curve in animation.fcurve_collection(id_data) if curve.data_path == data_path]


def _positions(obj):
    """Vertex (mesh) or point (curve) positions, flat float32."""
    if obj.type == "MESH":
        positions = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
        obj.data.attributes["position"].data.foreach_get("vector", positions)
        return positions
    points = obj.data.splines[0].points
    coordinates = np.empty(4 * len(points), dtype=np.float32)
    points.foreach_get("co", coordinates)
    return np.ascontiguousarray(coordinates.reshape(-1, 4)[:, :3]).ravel()


def _shape_keys(obj, frames, positions):
    """One shape key a frame, its value keyed 1 on its frame and 0 elsewhere (constant)."""
    obj.shape_key_add(name="Basis", from_mix=False).interpolation = "KEY_LINEAR"
    for frame, frame_positions in zip(frames, positions):
        obj.shape_key_add(name=f"frame {frame}", from_mix=False).data.foreach_set("co", frame_positions)
    keys = obj.data.shape_keys
    for frame in frames:
        _key_constant(keys, f'key_blocks["frame {frame}"].value',
                      [(f, 1.0 if f == frame else 0.0) for f in sorted({frames[0], frame - 1, frame, frame + 1})
                       if frames[0] <= f <= frames[-1]])


def _key_transforms(obj, frames, matrices):
    obj.rotation_mode = "QUATERNION"
    for frame, matrix in zip(frames, matrices):
        obj.location, obj.rotation_quaternion, obj.scale = matrix.decompose()
        for path in ("location", "rotation_quaternion", "scale"):
            obj.keyframe_insert(path, frame=frame)
    for path in ("location", "rotation_quaternion", "scale"):
        for curve in _fcurves(obj, path):
            for point in curve.keyframe_points:
                point.interpolation = "CONSTANT"


def _bake_readout(scene, readout, texts, frames):
    """One text object per distinct readout, visible only on its frames."""
    for n, (body, shown) in enumerate(texts.items()):
        copy = readout.copy()
        copy.data = readout.data.copy()
        copy.name = f"{readout.name} {n}"
        readout_glyphs.write(copy, body)
        for collection in readout.users_collection:
            collection.objects.link(copy)
        shown = set(shown)
        changes = [f for f in frames if (f in shown) != (f - 1 in shown) or f == frames[0]]
        _key_constant(copy, "hide_render", [(f, f not in shown) for f in changes])
        _key_constant(copy, "hide_viewport", [(f, f not in shown) for f in changes])
    readout.hide_render = readout.hide_viewport = True


def bake_scene(scene):
    """Bake everything the add-on drives over the scene's frame range (see the module docstring)."""
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    current = scene.frame_current
    found = handlers.driven(scene)
    driven = [obj for kind in handlers.KINDS for obj in found[kind.ROLE]]
    shaped, moved = [], []
    for kind in handlers.KINDS:
        for obj in found[kind.ROLE]:
            shapes, transforms = kind.bake_targets(obj)
            shaped += shapes
            moved += transforms
    readouts = [display for display, _ in readout_glyphs.readouts(scene)]
    shapes, matrices, texts = {o.name: [] for o in shaped}, {o.name: [] for o in moved}, {r.name: {} for r in readouts}
    for frame in frames:
        scene.frame_set(frame)
        for obj in shaped:
            shapes[obj.name].append(_positions(obj))
        for obj in moved:
            matrices[obj.name].append(obj.matrix_basis.copy())
        for display in readouts:
            texts[display.name].setdefault(readout_glyphs.text_of(display), []).append(frame)
    for obj in shaped:
        _shape_keys(obj, frames, shapes[obj.name])
    for obj in moved:
        _key_transforms(obj, frames, matrices[obj.name])
    for display in readouts:
        _bake_readout(scene, display, texts[display.name], frames)
    for obj in driven:
        obj.qd.role = "NONE"  # the handlers and the readouts leave the baked objects alone
    scene.frame_set(current)
