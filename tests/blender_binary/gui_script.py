"""Blender's startup script (--python) for test_gui.py: drives the GUI as a user would.

In a timer, once the window is up, in Blender's startup scene (the Cube, the Camera, the Light):
opens the sidebar and adds a demonstrator from it, flips the sidebar to its Quaternion tab with
ctrl+wheel through xdotool (``Region.active_panel_category`` is read-only), finds the panel's
buttons in a screenshot at the 1 state and clicks them there (i, j, k, the belt trick, reset,
-i: the same spots whatever the state, as a user clicks again), opens the State subpanel by a
click on its header, runs a program, shows the readout over a white background and with the
rig off screen, exports a web twin, attaches a belt to the Cube, and after File > New adds a
demonstrator again. After each step it lets the window redraw, takes a screenshot of the X screen
(ImageMagick's ``import -window root``) and records what test_gui.py measures in it: the state,
the frames keyed, where the rig is on the screen in every state (its evaluated vertices through
the view's own projection), the parts of the view that the sidebar, headers and toolbar cover,
the readout's backdrop, the labels the panel draws and their widths in the interface's font.
Arguments: -- FOLDER (screenshots, steps.json and the twin go there).
"""

import importlib.util
import json
import os
import subprocess
import sys

import blf
import bpy
import numpy as np

# screen.py, beside this script, by its location: Blender's --python names no package.
_spec = importlib.util.spec_from_file_location(
    "screen", os.path.join(os.path.dirname(os.path.abspath(__file__)), "screen.py")
)
screen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(screen)

FOLDER = sys.argv[sys.argv.index("--") + 1]
REDRAW_SECONDS = 2.0  # software OpenGL: a redraw of the whole window takes a fraction of this
CLICK_SECONDS = 3.0  # a click (1.5 s of pointer moves) and the redraw after it
ATTEMPTS = 60  # waiting for the window: at most a minute
TAB_STRIP = 20  # pixels: the width of the sidebar's column of tabs (at a UI scale of 1)
TAB_FLIPS = 8  # each way: more than the sidebar has tabs
PANEL_INSET = 12  # pixels (at a UI scale of 1) from the sidebar's left edge to the inside of its panels
HEADER_ICON = 9  # pixels (at a UI scale of 1): a panel header's triangle is at most this wide
HEADER_LEAD = 14  # pixels (at a UI scale of 1) from a header's triangle to its title, when they run together
state = {
    "queue": None,
    "attempts": 0,
    "flips": 0,
    "results": [],
    "belt": None,
    "buttons": {},
    "clicks": [],
    "retries": {},
    "waits": {},
}


def qd(module):
    """A module of the installed add-on."""
    belt = bpy.data.objects.get(state["belt"] or "")
    package = (
        type(belt.qd).__module__.rpartition(".")[0] if belt else "bl_ext.user_default.quaternion_demonstrator.qd_addon"
    )
    return sys.modules[f"{package}.{module}"]


def viewport():
    """(window, area, region) of the first 3D viewport, or None before the window exists."""
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                return window, area, next(r for r in area.regions if r.type == "WINDOW")
    return None


def xdotool(*commands):
    subprocess.run(["xdotool", *commands], check=True, timeout=30)


def click(x, y):
    """A left click at screen pixel (x, y), sent while Blender goes on handling events (the timer
    returns at once): the pointer moves there, Blender sees the button under it, the press and the
    release come apart (X can lose a click sent as one), and the pointer then rests over the view,
    hovering over no button."""
    state["clicks"].append(
        subprocess.Popen(
            ["xdotool", "mousemove", str(round(x)), str(round(y)), "sleep", "0.8", "mousedown", "1", "sleep", "0.25"]
            + ["mouseup", "1", "sleep", "0.5", "mousemove", "400", "600"]
        )
    )


def next_tab(window, sidebar, button):
    """Ctrl+wheel over the sidebar's tabs (along its right edge; over a field it would change the
    field's value), as a user flips them: button 4 up, 5 down."""
    x = window.x + sidebar.x + sidebar.width - TAB_STRIP // 2
    y = window.y + window.height - (sidebar.y + sidebar.height // 2)  # X counts from the top
    xdotool("mousemove", str(x), str(y), "keydown", "ctrl", "mousedown", str(button))
    xdotool("sleep", "0.1", "mouseup", str(button), "keyup", "ctrl")


def screenshot(name):
    """The X screen as a PNG kept for the test, and as pixels (height, width, 3), y down; the
    window drawn and swapped first (a busy machine can leave a redraw behind the events)."""
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window):
        bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=1)
    path = os.path.join(FOLDER, f"{len(state['results']):02d}-{name}.png")
    subprocess.run(["import", "-window", "root", path], check=True, timeout=60)
    raw = subprocess.run(["convert", path, "-depth", "8", "rgb:-"], check=True, timeout=60, stdout=subprocess.PIPE)
    return np.frombuffer(raw.stdout, np.uint8).reshape(window.height, window.width, 3)


def ui_width(text, style="widget"):
    """A label's (or with ``style`` "panel_title", a panel's title's) width in pixels in the
    interface's font at its size."""
    points = getattr(bpy.context.preferences.ui_styles[0], style).points
    blf.size(0, points * bpy.context.preferences.system.ui_scale)
    return blf.dimensions(0, text)[0]


def sidebar_column(window, sidebar):
    """The inside of the sidebar's panels on the screen, the tabs and the gaps beside the panels
    (where the view shows through) left out: (x0, x1, y0, y1), y down (for ``screen.ink_lines``)."""
    scale = bpy.context.preferences.system.ui_scale
    top = window.height - (sidebar.y + sidebar.height)
    left = window.x + sidebar.x + round(PANEL_INSET * scale)
    return left, window.x + sidebar.x + sidebar.width - round(2 * TAB_STRIP * scale), top, top + sidebar.height


def find_line(pixels, window, sidebar, text, style="widget", header=False):
    """(top, bottom, (left, right)) on the screen of the first text in the sidebar as wide as
    ``text`` in the interface's font (a ``header``: after a panel's triangle), or None."""
    scale = bpy.context.preferences.system.ui_scale
    lines = screen.ink_lines(pixels, *sidebar_column(window, sidebar))
    if not header:
        return screen.find_run(lines, ui_width(text, style))
    apart = screen.find_run(lines, ui_width(text, style), after=HEADER_ICON * scale)
    return apart or screen.find_run(lines, ui_width(text, style) + HEADER_LEAD * scale)  # the triangle run into it


def state_header(pixels, window, sidebar):
    """(top, bottom, (left, right)) of the State subpanel's title: the line after Belt Settings'
    (the subpanels' order), or None."""
    found = find_line(pixels, window, sidebar, "Belt Settings", "panel_title", header=True)
    if found is None:
        return None
    below = [line for line in screen.ink_lines(pixels, *sidebar_column(window, sidebar)) if line[0] > found[1]]
    if not below:
        return None
    top, bottom, runs = below[0]
    return top, bottom, runs[0]


def find_buttons(pixels, window, sidebar):
    """Where the panel's buttons are at the 1 state: below the "Multiply" label the rows i j k,
    -i -j -k, and Reset and Belt Trick, each button the middle of its label's ink (Reset's icon)."""
    lines = screen.ink_lines(pixels, *sidebar_column(window, sidebar))
    top = find_line(pixels, window, sidebar, "Multiply")[0]
    below = [line for line in lines if line[0] > top]
    for row, (line_top, line_bottom, runs) in zip(
        (("i", "j", "k"), ("-i", "-j", "-k"), ("reset", "belt_trick")), below
    ):
        pieces = runs if len(runs) == len(row) else [runs[0], runs[-1]]
        for name, (left, right) in zip(row, pieces):
            state["buttons"][name] = ((left + right) / 2, (line_top + line_bottom) / 2)


class Recorder:
    """Stands in for a UILayout: records the labels drawn (``draw_readout`` of the add-on's panel)."""

    def __init__(self, texts):
        self.__dict__["texts"] = texts

    def label(self, text="", **_):
        self.texts.append(text)

    def __getattr__(self, name):
        return lambda *args, **kwargs: Recorder(self.texts)

    def __setattr__(self, name, value):
        pass


def panel_labels(belt, sidebar):
    """The labels of the panel's readout box as the add-on draws them in this sidebar, with their
    widths in the interface's font."""
    import types

    texts = []
    context = types.SimpleNamespace(region=sidebar, preferences=bpy.context.preferences)
    qd("ui.panel").draw_readout(Recorder(texts), context, qd("core.belt").as_belt_state(belt.qd.w))
    return [(text, ui_width(text.strip())) for text in texts if text]  # a continuation's indent is no ink


def screen_rect(window, region, x0, y0, x1, y1):
    """A rectangle in a region's pixels (y up) as (x0, y0, x1, y1) on the X screen (y down)."""
    to_x, to_y = window.x + region.x, window.y + window.height - region.y
    return [to_x + x0, to_y - y1, to_x + x1, to_y - y0]


def world_points(root):
    """Every evaluated vertex of a rig, in the world."""
    return screen.rig_points(root, bpy.context.evaluated_depsgraph_get())


def on_screen(window, region, points):
    """World points through the view's own projection (region_3d.perspective_matrix), on the X
    screen (y down); and whether each lies in front of the eye."""
    matrix = np.array(region.data.perspective_matrix)
    clip = points @ matrix[:, :3].T + matrix[:, 3]
    front = clip[:, 3] > 0
    ndc = clip[:, :2] / np.where(front, clip[:, 3], 1.0)[:, None]
    x = window.x + region.x + (ndc[:, 0] + 1) / 2 * region.width
    y = window.y + window.height - (region.y + (ndc[:, 1] + 1) / 2 * region.height)
    return np.stack([x, y], axis=1), front


def record(name, status, window, area, region, sidebar, pixels):
    """What test_gui.py measures for one step."""
    result = {
        "step": name,
        "status": status,
        "tab": sidebar.active_panel_category,
        "frame": bpy.context.scene.frame_current,
    }
    belt = bpy.data.objects.get(state["belt"] or "")
    if belt is None or belt.name not in bpy.context.scene.objects:
        return result
    root = belt.parent
    view = area.spaces.active.region_3d
    eye = view.view_location + view.view_rotation @ type(view.view_location)((0.0, 0.0, view.view_distance))
    points = world_points(root)
    pixels_of_rig, front = on_screen(window, region, points)
    reach, reach_front = on_screen(window, region, qd("blender.placement").reach_points(belt))
    readout = qd("ui.overlay").readout_of(belt, area, region, view, bpy.context.preferences.system.ui_scale)
    cube = bpy.data.objects.get("Cube")
    x0, x1, y0, y1 = sidebar_column(window, sidebar)
    result.update(
        q=list(belt.qd.q),
        w=list(belt.qd.w),
        eye_in_root=list(root.matrix_world.inverted() @ eye),
        rig_box=[*points.min(axis=0), *points.max(axis=0)],
        rig_points=points[:: max(1, len(points) // 400)].tolist(),
        rig_on_screen=[*pixels_of_rig.min(axis=0), *pixels_of_rig.max(axis=0)] if front.all() else None,
        reach_on_screen=[*reach.min(axis=0), *reach.max(axis=0)] if reach_front.all() else None,
        cube_box=[*world_points(cube).min(axis=0), *world_points(cube).max(axis=0)] if cube else None,
        view=screen_rect(window, region, 0, 0, region.width, region.height),
        covering={
            r.type: screen_rect(
                window, region, r.x - region.x, r.y - region.y, r.x - region.x + r.width, r.y - region.y + r.height
            )
            for r in area.regions
            if r.type in ("HEADER", "TOOL_HEADER", "TOOLS", "UI") and r.width > 1 and r.height > 1
        },
        readout=None if readout is None else screen_rect(window, region, *readout.backdrop),
        sidebar=[x0, y0, x1, y1],
        panel=panel_labels(belt, sidebar),
        ui={
            "points": bpy.context.preferences.ui_styles[0].widget.points,
            "scale": bpy.context.preferences.system.ui_scale,
        },
    )
    multiply = find_line(pixels, window, sidebar, "Multiply") if sidebar.active_panel_category == "Quaternion" else None
    result["multiply_line"] = multiply[0] if multiply else None
    title = find_line(pixels, window, sidebar, "Quaternion Demonstrator", "panel_title", header=True)
    result["panel_header"] = title[1] if title else None
    header = state_header(pixels, window, sidebar)
    result["state_header"] = header[1] if header else None
    texts = ["q  1", "i", "j", "k", "w  i", *(f"{value:.3f}" for value in (*belt.qd.q, *belt.qd.w))]
    result["state_widths"] = {text: ui_width(text) for text in texts}  # the State subpanel's labels and values
    return result


def add():
    return bpy.ops.qd.add_demonstrator()


def press(name):
    """A click on the panel's button, where it was at the 1 state."""

    def run():
        state["clicked"] = bpy.context.scene.frame_current
        state["retry"] = lambda: click(*state["buttons"][name])
        state["retry"]()
        return ["CLICKED"]

    return run


def pressed(name, pixels, window, sidebar):
    """Whether the click of step ``name`` did what it does: a button keys frames, the State
    header opens the subpanel (the line after its title moves down)."""
    if name != "state":
        return bpy.context.scene.frame_current != state["clicked"]
    header = state_header(pixels, window, sidebar)
    below = [line for line in screen.ink_lines(pixels, *sidebar_column(window, sidebar)) if line[0] > header[1]]
    return bool(below) and below[0][0] != state["closed_next"]


def open_state(window, sidebar, pixels):
    """A click on the State subpanel's header (its triangle), found as the line after Belt Settings'."""
    top, bottom, (left, right) = state_header(pixels, window, sidebar)
    state["closed_next"] = next(
        line[0] for line in screen.ink_lines(pixels, *sidebar_column(window, sidebar)) if line[0] > bottom
    )
    state["retry"] = lambda: click((left + right) / 2, (top + bottom) / 2)
    state["retry"]()
    return ["CLICKED"]


def white_background(area):
    shading = area.spaces.active.shading
    shading.background_type, shading.background_color = "VIEWPORT", (1.0, 1.0, 1.0)
    return ["SET"]


def off_screen(area):
    """The view panned far to the left of the rig: it is off screen."""
    view = area.spaces.active.region_3d
    state["view_location"] = view.view_location.copy()
    view.view_location = view.view_location - view.view_rotation @ type(view.view_location)((50.0, 0.0, 0.0))
    area.spaces.active.shading.background_type = "THEME"
    return ["SET"]


def back_on_screen(area):
    area.spaces.active.region_3d.view_location = state["view_location"]
    return ["SET"]


def export():
    state["exported_root"] = [list(row) for row in bpy.data.objects[state["belt"]].parent.matrix_world]
    return bpy.ops.qd.export_web_twin(filepath=os.path.join(FOLDER, "twin.html"))


def attach():
    """Attach Belt to the startup Cube (selected and active, as a user picks it)."""
    cube = bpy.data.objects["Cube"]
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    cube.select_set(True)
    bpy.context.view_layer.objects.active = cube
    status = list(bpy.ops.qd.attach_belt())
    active = bpy.context.active_object
    state["attached"] = {
        "active_role": active.qd.role if active else None,
        "selected": [obj.qd.role for obj in bpy.context.selected_objects],
        "follows": active.qd.follow_source.name if active and active.qd.follow_source else None,
    }
    return status


def new_file():
    """File > New: Blender reads the startup file again (and drops the add-ons' fonts)."""
    return bpy.ops.wm.read_homefile()


STEPS = [
    ("add", add),
    ("panel", None),
    ("i", press("i")),
    ("j", press("j")),
    ("k", press("k")),
    ("state", "open_state"),
    ("belt_trick", press("belt_trick")),
    ("reset", press("reset")),
    ("-i", press("-i")),
    ("program", lambda: bpy.ops.qd.run_program(program="reset i j k")),
    ("white", "white_background"),
    ("off_screen", "off_screen"),
    ("back", "back_on_screen"),
    ("export", export),
    ("new", new_file),
    ("attach", attach),  # in the startup scene's 250 frames
    ("add_again", add),
]


def quit_blender():
    found = viewport()
    with bpy.context.temp_override(**({"window": found[0]} if found else {})):
        bpy.ops.wm.quit_blender()


def finish():
    for process in state["clicks"]:
        process.wait(timeout=30)
    with open(os.path.join(FOLDER, "steps.json"), "w") as out:
        json.dump(
            {
                "steps": state["results"],
                "attached": state.get("attached"),
                "retries": state["retries"],
                "exported_root": state.get("exported_root"),
            },
            out,
        )
    quit_blender()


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
    if state["queue"] is None:  # added from the sidebar, as a user would: open it first
        area.spaces.active.show_region_ui = True
        state["queue"] = list(STEPS)
        return 1.0
    if state["results"] and state["results"][-1]["step"] == "add" and sidebar.active_panel_category != "Quaternion":
        if (
            state["flips"] < 4 * TAB_FLIPS
        ):  # down past the last tab, then up, then down again: a lost flip is sent again
            next_tab(window, sidebar, 4 if TAB_FLIPS <= state["flips"] < 2 * TAB_FLIPS else 5)
            state["flips"] += 1
            return 1.0  # the flip drawn before the next
    if "status" in state:  # the previous step has been drawn by now: its screenshot, and where things are
        name, status = state["status"]
        pixels = screenshot(name)
        if status == ["CLICKED"] and not pressed(name, pixels, window, sidebar) and state["retries"].get(name, 0) < 3:
            state["waits"][name] = state["waits"].get(name, 0) + 1
            if state["waits"][name] % 3:  # a busy machine can be slow to take the click: wait before clicking again
                return CLICK_SECONDS
            state["retries"][name] = state["retries"].get(name, 0) + 1  # a click X lost: again, as a user would
            state["retry"]()
            return CLICK_SECONDS
        del state["status"]
        if name == "panel":
            find_buttons(pixels, window, sidebar)
        state["results"].append(
            {"step": name, "status": status}
            if name == "new"
            else record(name, status, window, area, region, sidebar, pixels)
        )
        state["pixels"] = pixels
    if not state["queue"]:
        return finish()
    name, action = state["queue"].pop(0)
    with bpy.context.temp_override(window=window, area=area, region=region):
        if action is None:
            status = ["SHOWN"]
        elif action == "open_state":
            status = open_state(window, sidebar, state["pixels"])
        elif isinstance(action, str):
            status = globals()[action](area)
        else:
            status = list(action())
        if name.startswith("add"):
            state["belt"] = bpy.context.active_object.name
    state["status"] = (name, status)
    return CLICK_SECONDS if status == ["CLICKED"] else REDRAW_SECONDS


if __name__ == "__main__":  # render_lesson_gui_script.py imports the helpers
    bpy.app.timers.register(guarded(step, finish), first_interval=1.0, persistent=True)  # it lives through File > New
