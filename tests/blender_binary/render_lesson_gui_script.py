"""Blender's startup script (--python) for test_render_lesson_gui.py: Render Lesson as a user
runs it, with the installed extension.

In a timer, once the window is up: opens the sidebar on its Quaternion tab (ctrl+wheel through
xdotool), leaves unsaved work in the open file (a demonstrator added), then twice finds Render
Lesson as its button in the tab does (the operator invoked in the sidebar's context), which
opens its dialog, and confirms it with Return. The first render (a short program) runs to its end; the second (the tour, to
the same output) is stopped with Esc after a few frames. Screenshots of the X screen
(ImageMagick's ``import -window root``) are taken of the dialog, the render under way, its end,
the stop and what follows. Last, it undoes a step: the add (Render Lesson pushes none). What the
session saw is written to the JSON file, then it quits.
Arguments: -- FOLDER OUTPUT (screenshots and render_lesson.json go to FOLDER; OUTPUT is the
movie's path).
"""

import hashlib
import importlib.util
import json
import os
import subprocess
import sys

import bpy

# gui_script.py, beside this script, by its location: Blender's --python names no package.
_spec = importlib.util.spec_from_file_location(
    "gui_script", os.path.join(os.path.dirname(os.path.abspath(__file__)), "gui_script.py")
)
_gui = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_gui)
ATTEMPTS, REDRAW_SECONDS, TAB_FLIPS = _gui.ATTEMPTS, _gui.REDRAW_SECONDS, _gui.TAB_FLIPS
guarded, next_tab, quit_blender, viewport, xdotool = (
    _gui.guarded,
    _gui.next_tab,
    _gui.quit_blender,
    _gui.viewport,
    _gui.xdotool,
)

FOLDER, OUTPUT = sys.argv[sys.argv.index("--") + 1 :][:2]
MODULE = "bl_ext.user_default.quaternion_demonstrator.qd_addon"
WAITS = 480  # quarter seconds: at most two minutes for a render to start, run or stop
RUNS = (
    {"program": "k k", "resolution_x": 320, "resolution_y": 180, "fps": 24},
    {"program": "default", "resolution_x": 320, "resolution_y": 180, "fps": 24},  # the tour: stopped
)
state = {"stage": "window", "attempts": 0, "flips": 0, "waits": 0, "run": 0, "shots": 0, "seen": {}}


def lesson():
    return sys.modules[MODULE + ".ui.render_lesson"]


def over_the_view(window, region):
    """The pointer over the middle of the 3D view (keys go to the window under it)."""
    x = window.x + region.x + region.width // 2
    y = window.y + window.height - (region.y + region.height // 2)
    xdotool("mousemove", str(x), str(y))


def press(key):
    """A key pressed and released apart (X can lose a key sent as one), to the window under the pointer."""
    xdotool("keydown", key, "sleep", "0.1", "keyup", key)


def screenshot(name):
    state["shots"] += 1
    path = os.path.join(FOLDER, f"{state['shots']:02d}-{name}.png")
    subprocess.run(["import", "-window", "root", path], check=True, timeout=60)


def digest(path):
    try:
        with open(path, "rb") as stream:
            return hashlib.sha256(stream.read()).hexdigest()
    except FileNotFoundError:
        return None


def open_file_state():
    """What the user has open: its objects, scenes, unsaved changes and file name."""
    return {
        "objects": sorted(o.name for o in bpy.data.objects),
        "scenes": sorted(s.name for s in bpy.data.scenes),
        "dirty": bpy.data.is_dirty,
        "filepath": bpy.data.filepath,
        "frame_end": bpy.context.scene.frame_end,
    }


def folder_listing():
    return sorted(os.listdir(os.path.dirname(OUTPUT))) if os.path.isdir(os.path.dirname(OUTPUT)) else []


def finish():
    with open(os.path.join(FOLDER, "render_lesson.json"), "w") as out:
        json.dump(state["seen"], out)
    quit_blender()


def waited():
    state["waits"] += 1
    if state["waits"] > WAITS:
        state["seen"].setdefault("timeouts", []).append(state["stage"])
        return finish()
    return 0.25


def step():
    found = viewport()
    if found is None:
        state["attempts"] += 1
        return 1.0 if state["attempts"] < ATTEMPTS else finish()
    window, area, region = found
    sidebar = next(r for r in area.regions if r.type == "UI")
    stage = state["stage"]
    seen = state["seen"]
    if stage == "window":
        area.spaces.active.show_region_ui = True
        state["stage"] = "tab"
        return 1.0
    if stage == "tab":
        if sidebar.active_panel_category != "Quaternion" and state["flips"] < 2 * TAB_FLIPS:
            next_tab(window, sidebar, 5 if state["flips"] < TAB_FLIPS else 4)
            state["flips"] += 1
            return 0.5
        seen["tab"] = sidebar.active_panel_category
        with bpy.context.temp_override(window=window, area=area, region=region):
            seen["add"] = list(bpy.ops.qd.add_demonstrator("EXEC_DEFAULT", True))  # unsaved work, and its undo step
        seen["before"] = open_file_state()
        state["stage"] = "invoke"
        return 1.0
    if stage == "invoke":
        over_the_view(window, region)
        settings = {**RUNS[state["run"]], "filepath": OUTPUT}  # as the user would set them in the dialog
        with bpy.context.temp_override(window=window, area=area, region=sidebar):
            seen[f"run{state['run'] + 1}_invoke"] = list(bpy.ops.qd.render_lesson("INVOKE_DEFAULT", **settings))
        state["stage"], state["waits"] = "dialog", 0
        return 2.0
    if stage == "dialog":
        screenshot(f"run{state['run'] + 1}-dialog")
        xdotool("mousemove", "4", str(window.height - 4))  # off the dialog's fields: Return confirms it
        press("Return")
        state["stage"], state["waits"] = "starting", 0
        return 0.5
    job = lesson().running()
    if stage == "starting":
        if job is None or job.progress is None or job.progress[0] != "rendering" or job.progress[1] < 3:
            return waited()  # until its frames are rendering
        state["stage"], state["waits"] = "rendering", 0
        return 1.0
    if stage == "rendering":
        seen[f"run{state['run'] + 1}_progress"] = list(job.progress) if job and job.progress else None
        seen[f"run{state['run'] + 1}_status"] = lesson().status_text(job) if job else None
        screenshot(f"run{state['run'] + 1}-rendering")
        if state["run"] == 1:  # the second is stopped
            seen["before_stop"] = {"movie": digest(OUTPUT), "files": folder_listing()}
            over_the_view(window, region)
            press("Escape")
            state["stage"], state["waits"] = "stopping", 0
            return 0.5
        state["stage"], state["waits"] = "ending", 0
        return 0.25
    if stage == "stopping":
        if job is not None:
            if state["waits"] == 0:
                screenshot("run2-stopping")
            return waited()
        state["stage"] = "ending"
        return 0.25
    if stage == "ending":
        if job is not None:
            return waited()
        state["stage"] = "ended"
        return REDRAW_SECONDS  # the window drawn without the render, and its report shown
    if stage == "ended":
        screenshot(f"run{state['run'] + 1}-ended")
        seen[f"run{state['run'] + 1}_after"] = {"movie": digest(OUTPUT), "files": folder_listing()}
        state["run"] += 1
        if state["run"] < len(RUNS):
            state["stage"] = "invoke"
            return 2.0
        seen["after"] = open_file_state()
        with bpy.context.temp_override(window=window, area=area, region=region):
            seen["undo"] = list(bpy.ops.ed.undo())  # the add, the last step: Render Lesson left none
        seen["undone"] = open_file_state()
        return finish()
    return finish()


bpy.app.timers.register(guarded(step, finish), first_interval=1.0, persistent=True)
