"""Contrast in a rendered frame, by WCAG 2's definitions: how much an object stands out from
what is behind it, measured on a frame rendered with it and the same frame without it.

Pixels are the rendered sRGB values in 0..1. The object's pixels are those that change by more
than ``COVERED`` in some channel between the two frames; each one's contrast is taken between
its two values, so it compares the object with exactly what is behind it.
"""

from pathlib import Path

import bpy
import numpy as np

from . import regions

COVERED = 0.1  # the least change (in some channel) that counts a pixel as the object's


def relative_luminance(srgb):
    """WCAG 2's relative luminance of sRGB values in 0..1 (the last axis R, G, B)."""
    srgb = np.asarray(srgb, dtype=float)
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return linear @ np.array([0.2126, 0.7152, 0.0722])


def contrast_ratio(first, second):
    """WCAG 2's contrast ratio of two relative luminances, the lighter over the darker (1 to 21)."""
    lighter, darker = np.maximum(first, second), np.minimum(first, second)
    return (lighter + 0.05) / (darker + 0.05)


def covered_contrasts(with_object, without_object, region=None):
    """The contrast ratio of each pixel the object covers (height, width, 3 arrays in; a flat array
    out), within ``region`` (a boolean mask) if given."""
    with_object, without_object = np.asarray(with_object)[..., :3], np.asarray(without_object)[..., :3]
    covered = np.abs(with_object - without_object).max(axis=-1) > COVERED
    if region is not None:
        covered &= region
    return contrast_ratio(relative_luminance(with_object[covered]), relative_luminance(without_object[covered]))


def _render(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return regions.read_pixels(path)[..., :3].astype(np.float64)


def object_contrasts(scene, hidden, folder):
    """``covered_contrasts`` of the objects ``hidden`` at the scene's frame: rendered (into
    ``folder``) as it is, then with them hidden from the render (their keyed visibility removed:
    the scene is changed for good)."""
    with_them = _render(scene, Path(folder) / "with.png")
    region = _projected(scene, hidden, with_them.shape[:2])
    for obj in hidden:
        obj.animation_data_clear()
        obj.hide_render = True
    return covered_contrasts(with_them, _render(scene, Path(folder) / "without.png"), region)


def _projected(scene, objects, shape, padding=2):
    """A mask of the objects' projected bounding boxes (rows from the bottom, as Blender's pixels),
    so that noise elsewhere between two renders (Cycles' adaptive samples, the denoiser) is not
    taken for the object."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    height, width = shape
    mask = np.zeros(shape, dtype=bool)
    for obj in objects:
        points = np.array(
            [
                world_to_camera_view(scene, scene.camera, obj.matrix_world @ Vector(corner))[:2]
                for corner in obj.bound_box
            ]
        )
        left, bottom = np.floor(points.min(axis=0) * (width, height)).astype(int) - padding
        right, top = np.ceil(points.max(axis=0) * (width, height)).astype(int) + padding
        mask[max(bottom, 0) : max(top, 0), max(left, 0) : max(right, 0)] = True
    return mask
