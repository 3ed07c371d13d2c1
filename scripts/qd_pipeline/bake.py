"""Baking a demonstrator scene so that stock Blender renders it with no add-on installed.

The add-on rebuilds each belt every frame from its state; a render farm's Blender has no
add-on. Baking replaces that with data Blender animates by itself: one shape key a frame
for each belt (its value keyed 1 on its frame and 0 elsewhere, with constant interpolation),
keyed transforms for the tag, and one readout text object per distinct text, shown only on
its frames. The belts stop being belts for the driver (``qd.is_belt`` off), so a Blender
that does have the add-on renders the same baked frames.
"""

import bpy
import numpy as np

from qd_addon import build, driver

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
    from qd_addon.animation import fcurve_collection

    return [curve for curve in fcurve_collection(id_data) if curve.data_path == data_path]


def bake_belt(scene, belt, frames, readout=None):
    """Shape keys for the belt's vertices at every frame, keyed tag transforms, and the
    readout (if any) as one object per distinct text."""
    mesh = belt.data
    tag = build.tag_of(belt)
    basis = belt.shape_key_add(name="Basis", from_mix=False)
    basis.interpolation = "KEY_LINEAR"
    texts = {}
    tag_matrices = []
    for frame in frames:
        scene.frame_set(frame)
        positions = np.empty(3 * len(mesh.vertices), dtype=np.float32)
        mesh.attributes["position"].data.foreach_get("vector", positions)
        key = belt.shape_key_add(name=f"frame {frame}", from_mix=False)
        key.data.foreach_set("co", positions)
        tag_matrices.append((frame, tag.matrix_basis.copy()))
        if readout is not None and not readout.hide_render:
            texts.setdefault(readout_glyphs.text_of(readout), []).append(frame)
    keys = mesh.shape_keys
    for n, frame in enumerate(frames):
        block = keys.key_blocks[f"frame {frame}"]
        _key_constant(keys, f'key_blocks["{block.name}"].value',
                      [(f, 1.0 if f == frame else 0.0) for f in sorted({frames[0], frame - 1, frame, frame + 1})
                       if frames[0] <= f <= frames[-1]])
    tag.rotation_mode = "QUATERNION"
    for frame, matrix in tag_matrices:
        tag.location = matrix.to_translation()
        tag.rotation_quaternion = matrix.to_quaternion()
        tag.keyframe_insert("location", frame=frame)
        tag.keyframe_insert("rotation_quaternion", frame=frame)
    for curve in _fcurves(tag, "location") + _fcurves(tag, "rotation_quaternion"):
        for point in curve.keyframe_points:
            point.interpolation = "CONSTANT"
    if readout is not None:
        _bake_readout(scene, readout, texts, frames)
    belt.qd.is_belt = False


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
    """Bake every belt of the scene over its frame range (see the module docstring)."""
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    current = scene.frame_current
    displays = {belt.name: obj for obj, belt in readout_glyphs.readouts(scene)}
    for belt in driver.belts(scene):
        bake_belt(scene, belt, frames, displays.get(belt.name))
    scene.frame_set(current)
