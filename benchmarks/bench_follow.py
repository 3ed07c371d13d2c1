"""Cost of a belt on an object (``kinds.follower``): attaching, lifting and the per-frame refresh.

Run: .venv/bin/python -m benchmarks.bench_follow   (bpy as a Python module, 4.2 or newer)

A cube turns twice about a tilted axis over FRAMES frames (so its path passes near -1 and the
regulation works). Timed, each the median of PASSES passes:

* attach: ``qd.attach_belt``, which samples the path by setting each frame;
* lift: the demonstrator fed the whole path (``follower.states`` with its cache cleared), what
  the first frame after an attach or an edit costs;
* refresh: ``follower.refresh`` at every frame in order (cached lift), against
  ``demonstrator_rig.refresh`` of a demonstrator of the same shape at every frame: the ratio
  within each pass, its median and range.
"""

import math
import statistics
import time

import bpy

import qd_addon
from qd_addon.kinds import demonstrator_rig, follower
from qd_addon.pipeline.cli import end_bpy_module_process

FRAMES = 250
PASSES = 5


def scene_with_a_follower():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAMES
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    for frame, angle in ((1, 0.0), (FRAMES, 4 * math.pi)):
        cube.rotation_euler = (0.3, 0.0, angle)
        cube.keyframe_insert("rotation_euler", frame=frame)
    return scene


def timed(function):
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def per_frame(refresh, obj):
    return statistics.median(timed(lambda frame=frame: refresh(obj, frame)) for frame in range(1, FRAMES + 1))


def main():
    qd_addon.register()
    attach, lift, ratios, follows, demonstrates = [], [], [], [], []
    for _ in range(PASSES):
        scene = scene_with_a_follower()
        attach.append(timed(bpy.ops.qd.attach_belt))
        (belt,) = [obj for obj in scene.objects if obj.qd.role == follower.ROLE]
        follower._cache.clear()
        lift.append(timed(lambda belt=belt: follower.states(belt)))
        bpy.ops.qd.add_demonstrator()
        demonstrator = bpy.context.active_object
        follows.append(per_frame(follower.refresh, belt))
        demonstrates.append(per_frame(demonstrator_rig.refresh, demonstrator))
        ratios.append(follows[-1] / demonstrates[-1])
    print(f"{FRAMES} frames, {PASSES} passes (medians)")
    print(f"attach (samples the path): {statistics.median(attach) * 1e3:.0f} ms")
    print(f"lift (the demonstrator fed the path, uncached): {statistics.median(lift) * 1e3:.0f} ms")
    print(
        f"refresh a frame: follower {statistics.median(follows) * 1e6:.0f} us, demonstrator "
        f"{statistics.median(demonstrates) * 1e6:.0f} us, ratio {statistics.median(ratios):.2f} "
        f"({min(ratios):.2f} to {max(ratios):.2f})"
    )
    qd_addon.unregister()
    end_bpy_module_process(0)


if __name__ == "__main__":
    main()
