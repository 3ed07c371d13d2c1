"""Blender's startup script (--python) for test_gui.py: drives the GUI as a user would.

In a timer, once the window is up: adds a demonstrator in the 3D viewport's context, opens the
sidebar and flips it to its Quaternion tab with ctrl+wheel through xdotool, as a user would
(``Region.active_panel_category`` is read-only), runs i, j, k, the belt trick and reset through the operators,
and after each lets the window redraw and takes a screenshot of the X screen (ImageMagick's
``import -window root``). Writes the belt's q and w after each step to the JSON file given
after '--', then quits. Arguments: -- FOLDER (screenshots and steps.json go there).
"""

import json
import os
import subprocess
import sys

import bpy

FOLDER = sys.argv[sys.argv.index("--") + 1]


def add():
    cube = bpy.data.objects.get("Cube")
    if cube is not None:
        bpy.data.objects.remove(cube)
    return bpy.ops.qd.add_demonstrator()


def new_file():
    """File > New: Blender reads the startup file again (and drops the add-ons' fonts)."""
    return bpy.ops.wm.read_homefile()


STEPS = [
    ("add", add),
    ("i", lambda: bpy.ops.qd.multiply(axis="i")),
    ("j", lambda: bpy.ops.qd.multiply(axis="j")),
    ("k", lambda: bpy.ops.qd.multiply(axis="k")),
    ("belt_trick", lambda: bpy.ops.qd.belt_trick()),
    ("reset", lambda: bpy.ops.qd.reset()),
    ("new", new_file),
    ("add_again", add),
]
REDRAW_SECONDS = 2.0  # software OpenGL: a redraw of the whole window takes a fraction of this
ATTEMPTS = 60  # waiting for the window: at most a minute
TAB_STRIP = 20  # pixels: the width of the sidebar's column of tabs (at a UI scale of 1)
TAB_FLIPS = 8  # each way: more than the sidebar has tabs
state = {"step": 0, "attempts": 0, "flips": 0, "results": [], "belt": None}


def viewport():
    """(window, area, region) of the first 3D viewport, or None before the window exists."""
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                return window, area, next(r for r in area.regions if r.type == "WINDOW")
    return None


def xdotool(*commands):
    subprocess.run(["xdotool", *commands], check=True, timeout=30)


def next_tab(window, sidebar, button):
    """Ctrl+wheel over the sidebar's tabs (along its right edge; over a field it would change the
    field's value), as a user flips them: button 4 up, 5 down. The press and the release are sent
    apart, since X can lose a click sent as one."""
    x = window.x + sidebar.x + sidebar.width - TAB_STRIP // 2
    y = window.y + window.height - (sidebar.y + sidebar.height // 2)  # X counts from the top
    xdotool("mousemove", str(x), str(y), "keydown", "ctrl", "mousedown", str(button))
    xdotool("sleep", "0.1", "mouseup", str(button), "keyup", "ctrl")


def screenshot(name):
    path = os.path.join(FOLDER, f"{len(state['results']):02d}-{name}.png")
    subprocess.run(["import", "-window", "root", path], check=True, timeout=60)


def quit_blender():
    found = viewport()
    with bpy.context.temp_override(**({"window": found[0]} if found else {})):
        bpy.ops.wm.quit_blender()


def finish():
    with open(os.path.join(FOLDER, "steps.json"), "w") as out:
        json.dump(state["results"], out)
    quit_blender()


def screen_box(window, region, left, top, right, bottom):
    """A rectangle in a region's pixels (y up) as (x0, y0, x1, y1) on the X screen (y down)."""
    to_x, to_y = window.x + region.x, window.y + window.height - region.y
    return [to_x + left, to_y - top, to_x + right, to_y - bottom]


def readout_box(window, area, region, belt):
    """Where the overlay draws the belt's readout, as the overlay computes it, on the screen."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    overlay = sys.modules[type(belt.qd).__module__.rpartition(".")[0] + ".ui.overlay"]
    typeset = sys.modules[type(belt.qd).__module__.rpartition(".")[0] + ".presentation.typeset"]
    ui_scale = bpy.context.preferences.system.ui_scale
    em = overlay.EM_PIXELS * ui_scale
    covering = overlay._covering(area, region, ui_scale)
    clear = overlay.clear_rectangle((region.x, region.y, region.width, region.height), covering)
    root = belt.parent or belt
    anchor = location_3d_to_region_2d(region, region.data, root.matrix_world @ overlay.ANCHOR)
    width, top, bottom = overlay.extent(typeset.readout(list(belt.qd.w)))
    avoid = overlay._info_text(area, clear, ui_scale)
    left, top_edge = overlay.placed(anchor, (width * em, (top - bottom) * em), clear, avoid)
    return screen_box(window, region, left, top_edge, left + width * em, top_edge - (top - bottom) * em)


def record(name, status, window, area, region, sidebar):
    belt = bpy.data.objects[state["belt"]]
    view = area.spaces.active.region_3d
    eye = view.view_location + view.view_rotation @ type(view.view_location)((0.0, 0.0, view.view_distance))
    header = next(r for r in area.regions if r.type == "HEADER")
    return {
        "step": name,
        "status": status,
        "q": list(belt.qd.q),
        "w": list(belt.qd.w),
        "tab": sidebar.active_panel_category,
        "frame": bpy.context.scene.frame_current,
        "eye_in_root": list((belt.parent or belt).matrix_world.inverted() @ eye),
        "readout": readout_box(window, area, region, belt),
        "view": screen_box(window, region, 0, region.height, region.width, 0),
        "covering": [
            screen_box(
                window, region, r.x - region.x, r.y - region.y + r.height, r.x - region.x + r.width, r.y - region.y
            )
            for r in (sidebar, header)
        ],
    }


def guarded(step, finish):
    """A timer's function: ``step()``, one step of the session (the seconds to the next, or None
    when it is over), or on an error its traceback printed (which fails the test) and ``finish()``:
    quit rather than hang."""

    def tick():
        try:
            return step()
        except Exception:
            import traceback

            traceback.print_exc()
            sys.stdout.flush()
            return finish()

    return tick


def step():
    found = viewport()
    if found is None:
        state["attempts"] += 1
        return 1.0 if state["attempts"] < ATTEMPTS else finish()
    window, area, region = found
    sidebar = next(r for r in area.regions if r.type == "UI")
    if state["step"] == 1 and sidebar.active_panel_category != "Quaternion" and state["flips"] < 2 * TAB_FLIPS:
        next_tab(window, sidebar, 5 if state["flips"] < TAB_FLIPS else 4)
        state["flips"] += 1
        return 0.5
    index = state["step"]
    if "status" in state:  # the previous step has been drawn by now: its screenshot, and where things are
        name, status = STEPS[index - 1][0], state.pop("status")
        screenshot(name)
        state["results"].append(
            {"step": name, "status": status} if name == "new" else record(name, status, window, area, region, sidebar)
        )
    if index == len(STEPS):
        return finish()
    name, operator = STEPS[index]
    if name.startswith("add") and sidebar.width <= 1:  # added from the sidebar's tab, as a user would
        area.spaces.active.show_region_ui = True
        return 1.0  # its width is known once it is drawn
    with bpy.context.temp_override(window=window, area=area, region=region):
        status = list(operator())
        if name.startswith("add"):  # the view is Add's own: from the paper's eyepoint
            state["belt"] = bpy.context.active_object.name
    state["status"] = status
    state["step"] += 1
    return REDRAW_SECONDS


if __name__ == "__main__":  # render_lesson_gui_script.py imports the helpers
    bpy.app.timers.register(guarded(step, finish), first_interval=1.0, persistent=True)  # it lives through File > New
