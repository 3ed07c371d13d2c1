"""Which frames of a scene qd builds show something new, read from its F-curves alone.

A lesson holds each state for seconds: the movie renders a held frame once and links it, the
bake keys one shape a hold. Both ask ``distinct_frames``.
"""

import sys

from ..blender import animation
from .progress import Progress


def animated_ids(scene):
    """Every data-block of the scene that can carry animation: the scene, its world, and each
    object with its data, shape keys, materials and their node trees."""
    ids = [scene, scene.world, scene.world and scene.world.node_tree]
    for obj in scene.objects:
        data = obj.data
        ids += [obj, data, getattr(data, "shape_keys", None)]
        for slot in obj.material_slots:
            ids += [slot.material, slot.material and slot.material.node_tree]
    return list({id(block): block for block in ids if block is not None}.values())


def distinct_frames(scene, frames):
    """Which of ``frames`` (in order) render differently from the frame before (the first does).

    Everything that changes from frame to frame in a scene qd builds is a function of its
    F-curves: the objects' keyed transforms and visibility, and what the add-on's handlers draw
    from the keyed states (belts, tags, Dirac belts, paths, readouts). So two frames at which
    every F-curve has the same value render the same image, and the F-curves are read without
    evaluating the scene at each frame (``tests/pipeline/test_holds.py`` holds this against
    the evaluated scene for every preset)."""
    curves = [curve for block in animated_ids(scene) for curve in animation.fcurve_collection(block)]
    progress = Progress(len(frames), stream=sys.stdout, phase="preparing")
    previous, new = None, []
    for frame in frames:
        values = [curve.evaluate(frame) for curve in curves]
        new.append(values != previous)
        previous = values
        progress.frame_done()
    progress.finish()
    return new
