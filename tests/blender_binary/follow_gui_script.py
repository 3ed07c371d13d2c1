"""Blender's startup script (--python) for test_follow_gui.py: a follower keeps up with an edit.

In timers, once the window is up: registers qd from the repository, keys a cube's turn about z
(one full turn over frames 1 to 49), attaches a belt, then edits the last key to two full
turns and changes the frame, as scrubbing would. The follower's stored path no longer matches,
so qd's own timer samples it again; a later tick (within half a minute) records whether it was
stale before and after, and the belt's twist at frames 25 and 49. Then, at frame 49, it edits
the last key back to one full turn, which leaves frame 49's rotation as it was: Blender's own
update after the edit marks the follower stale, and qd's timer samples it again (its path's token
changes), whichever tick sees it. Everything goes
to the JSON file given after '--', then it quits.
"""

import json
import math
import os
import runpy
import sys

import bpy

FOLDER = sys.argv[sys.argv.index("--") + 1]
REPO = sys.argv[sys.argv.index("--") + 2]
ATTEMPTS = 60  # waiting for the window: at most a minute
WAIT_SECONDS, WAITS = 0.5, 60  # waiting for qd's timer: at most half a minute
state = {"attempts": 0, "result": {}}


def finish():
    with open(f"{FOLDER}/follow.json", "w") as file:
        json.dump(state["result"], file)
    bpy.ops.wm.quit_blender()


def degrees(belt, frame):
    from qd_addon.kinds import follower

    return math.degrees(follower.state_at(belt, frame).twist)


def build():
    runpy.run_path(os.path.join(REPO, "qd_addon", "bootstrap.py"))  # the checkout's qd_addon, by its location
    import qd_addon
    from qd_addon import follow_updates
    from qd_addon.blender import animation
    from qd_addon.kinds import follower

    qd_addon.register()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 49
    cube = bpy.data.objects["Cube"]
    for frame, angle in ((1, 0.0), (49, 2 * math.pi)):
        cube.rotation_euler = (0.0, 0.0, angle)
        cube.keyframe_insert("rotation_euler", frame=frame)
    for curve in animation.fcurve_collection(cube):
        for point in curve.keyframe_points:
            point.interpolation = "LINEAR"
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window, scene=scene, collection=scene.collection):
        belt = follower.attach(bpy.context, cube)
    state["belt"] = belt.name
    state["result"]["before_edit"] = [degrees(belt, 25), degrees(belt, 49)]
    curve = next(c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_euler" and c.array_index == 2)
    curve.keyframe_points[-1].co[1] = 4 * math.pi
    curve.update()
    scene.frame_set(48)
    state["result"]["stale_after_edit"] = follow_updates.is_stale(scene, belt)


def last_key(cube):
    from qd_addon.blender import animation

    return next(c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_euler" and c.array_index == 2)


def edit_back():
    """At frame 49 the last key from 720 back to 360 degrees: the same rotation there."""
    scene = bpy.context.scene
    scene.frame_set(49)
    curve = last_key(bpy.data.objects["Cube"])
    curve.keyframe_points[-1].co[1] = 2 * math.pi
    curve.update()
    state["token"] = bpy.data.objects[state["belt"]]["qd_follow_token"]  # new with every sampling


def tick():
    if not bpy.context.window_manager.windows:
        state["attempts"] += 1
        return 1.0 if state["attempts"] < ATTEMPTS else finish()
    if "belt" not in state:
        build()
        return WAIT_SECONDS
    from qd_addon import follow_updates

    scene, belt = bpy.context.scene, bpy.data.objects[state["belt"]]
    state["waits"] = state.get("waits", 0) + 1
    stale = follow_updates.is_stale(scene, belt)
    if "second" not in state:
        if stale and state["waits"] < WAITS:
            return WAIT_SECONDS  # qd's timer has not run yet: the window may still be drawing
        state["result"]["stale_later"] = stale
        state["result"]["after_edit"] = [degrees(belt, 25), degrees(belt, 49)]
        edit_back()
        state["second"], state["waits"] = True, 0
        return WAIT_SECONDS
    sampled_again = belt["qd_follow_token"] != state["token"]
    if (stale or not sampled_again) and state["waits"] < WAITS:
        return WAIT_SECONDS  # the edit not noticed yet, or the path not sampled again
    state["result"]["sampled_after_second_edit"] = sampled_again
    state["result"]["stale_at_the_end"] = stale
    state["result"]["after_second_edit"] = [degrees(belt, 25), degrees(belt, 49)]
    return finish()


bpy.app.timers.register(tick, first_interval=1.0)
