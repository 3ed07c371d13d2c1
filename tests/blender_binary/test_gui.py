"""The GUI under Xvfb, as a user meets it: Blender starts with the installed extension in its
startup scene (the Cube, the Camera, the Light), and gui_script.py (its --python startup script)
adds a demonstrator from the open sidebar, finds the Quaternion tab's buttons in a screenshot and
clicks them there (i, j, k, the belt trick, reset, -i), opens the State subpanel, runs a program,
paints the view white, pans the rig off screen, exports a web twin and, after File > New,
attaches a belt to the Cube; each step is measured in its screenshot (see the tests below). The
screenshots are kept (see the ``artifacts`` fixture)."""

import contextlib
import json
import math
import select
import shutil
import subprocess

import numpy as np
import pytest

from tests.blender_binary.conftest import REPO

SCREEN = 1280, 720
STARTUP_SECONDS = 20  # Xvfb tells its display number within this


@contextlib.contextmanager
def xvfb(chroot):
    """An Xvfb server in the chroot (it picks a free display itself): ":N"."""
    server = subprocess.Popen(
        chroot.command("Xvfb", "-displayfd", "1", "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24", "-nolisten", "tcp"),
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
    )
    try:
        ready, _, _ = select.select([server.stdout], [], [], STARTUP_SECONDS)
        number = server.stdout.readline().strip() if ready else b""
        if not number.isdigit():
            pytest.fail("Xvfb did not start")
        yield f":{number.decode()}"
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.fixture
def display(chroot):
    with xvfb(chroot) as name:
        yield name


NO_SPLASH = "import bpy; bpy.context.preferences.view.show_splash = False; bpy.ops.wm.save_userpref()"


def install_extension(chroot, tmp_path):
    """Built and installed as in test_extension.py, in a user folder whose preferences have the
    splash screen turned off (it would cover the sidebar and take the input); the user folder."""
    _, user = chroot.build_and_install(tmp_path)
    chroot.blender("-b", "--python-expr", NO_SPLASH, user=user)
    return user


def gui_session(chroot, display, script, *arguments, user=None, timeout=150, options=()):
    """Blender in a window on ``display``, running tests/blender_binary/``script`` with ``arguments``."""
    return chroot.blender(
        *options,
        "--gpu-backend",
        "opengl",
        "--window-geometry",
        "0",
        "0",
        *map(str, SCREEN),
        "--python",
        REPO / "tests" / "blender_binary" / script,
        "--",
        *arguments,
        user=user,
        env={"DISPLAY": display},
        timeout=timeout,
    )


def copy_out(shots, session, kept):
    """The session's screenshots and log kept in ``kept``."""
    shutil.copytree(shots, kept, dirs_exist_ok=True)
    (kept / "blender.log").write_text(session.stdout)
    print(f"\nscreenshots and log in {kept}")


def keep(shots, session, kept):
    """The session's screenshots and log kept in ``kept``; no Python traceback in the log."""
    copy_out(shots, session, kept)
    assert "Traceback" not in session.stdout, session.stdout


def close(a, b, atol=1e-5):
    return np.allclose(a, b, atol=atol)


@pytest.fixture(scope="module")
def session(chroot, tmp_path_factory, artifacts):
    """One GUI session (gui_script.py) with the installed extension: its steps, the screenshots'
    pixels by step (decoded by ffmpeg), the folder they are in and the log."""
    tmp_path = tmp_path_factory.mktemp("gui")
    with xvfb(chroot) as name:
        user = install_extension(chroot, tmp_path)
        shots = tmp_path / "shots"
        shots.mkdir()
        log = gui_session(chroot, name, "gui_script.py", shots, user=user, timeout=300)
    copy_out(shots, log, artifacts / "gui")  # the traceback check is a test of its own: the others still measure
    recorded = json.loads((shots / "steps.json").read_text())
    steps = {step["step"]: step for step in recorded["steps"]}
    frames = sorted(p.name for p in shots.glob("*.png"))
    pixels = {name: chroot.pixels(shots / frame)[0] for name, frame in zip(steps, frames)}
    print(f"clicks sent again (X lost them): {recorded['retries']}")
    return {**recorded, "steps": steps, "pixels": pixels, "folder": shots, "log": log.stdout}


STEPS = ["add", "panel", "i", "j", "k", "state", "belt_trick", "reset", "-i", "program", "white", "off_screen"]
STEPS += ["back", "export", "new", "attach", "add_again"]
IN_PANEL = ["panel", "i", "j", "k", "state", "belt_trick", "reset", "-i", "program", "white", "off_screen", "back"]
PANEL_SHOWN = [name for name in IN_PANEL if name != "white"]  # the white view shows between the panels


def test_the_session_runs_every_step_on_the_real_screen(session):
    steps = session["steps"]
    assert "Traceback" not in session["log"], session["log"][-4000:]
    assert list(steps) == STEPS
    for name, step in steps.items():
        expected = {"panel": "SHOWN", "state": "CLICKED", "white": "SET", "off_screen": "SET", "back": "SET"}
        expected.update(dict.fromkeys(["i", "j", "k", "belt_trick", "reset", "-i"], "CLICKED"))
        assert step["status"] == [expected.get(name, "FINISHED")], name
    assert all(steps[name]["tab"] == "Quaternion" for name in IN_PANEL)
    for name, image in session["pixels"].items():  # the screen itself: Blender's window, not a black or blank image
        assert image.shape[:2] == SCREEN[::-1] and image.std() > 10, name


def test_clicks_on_the_panels_buttons_reach_the_programs_state(session):
    """The buttons found at the 1 state, clicked there again and again: i, j, k one at a time reach
    the state of the program i j k (w = pi k, no belt trick: each in one multiplication's frames),
    the belt trick reverses w, reset is 1, -i; and Run Program "reset i j k" the same."""
    steps = session["steps"]
    assert close(steps["add"]["q"], [1, 0, 0, 0]) and close(steps["add"]["w"], [0, 0, 0])
    assert close(steps["i"]["q"], [0, 1, 0, 0])
    assert close(steps["j"]["q"], [0, 0, 0, 1])  # i j = k
    assert close(steps["k"]["q"], [-1, 0, 0, 0]) and close(steps["k"]["w"], [0, 0, math.pi], atol=1e-6)
    keyed = [steps[b]["frame"] - steps[a]["frame"] for a, b in (("panel", "i"), ("i", "j"), ("j", "k"))]
    assert keyed[0] == keyed[1] == keyed[2] == 96, keyed  # 1.5 s turn + 2.5 s hold at 24 fps, 217 before
    assert close(steps["belt_trick"]["q"], [-1, 0, 0, 0]) and close(
        steps["belt_trick"]["w"], [0, 0, -math.pi], atol=1e-6
    )
    assert close(steps["reset"]["q"], [1, 0, 0, 0]) and close(steps["reset"]["w"], [0, 0, 0])
    assert close(steps["-i"]["q"], [0, -1, 0, 0])
    assert close(steps["program"]["w"], [0, 0, math.pi], atol=1e-6)


def ink_of(session, name):
    from tests.blender_binary.screen import ink_lines

    step = session["steps"][name]
    x0, y0, x1, y1 = step["sidebar"]
    return ink_lines(session["pixels"][name], x0, x1, y0, y1)


def test_the_panel_holds_still_and_no_label_is_cut(session):
    """The Multiply label (and so every button below it) is on the same screen row in every state;
    each line of the readout box is drawn whole: its ink as wide as its text in the interface's
    font (a cut label ends in an ellipsis within the box, narrower than its text)."""
    steps = session["steps"]
    rows = {steps[name]["multiply_line"] for name in PANEL_SHOWN}
    assert len(rows) == 1, {name: steps[name]["multiply_line"] for name in PANEL_SHOWN}
    for name in PANEL_SHOWN:
        box = steps[name]["panel_header"], steps[name]["multiply_line"]  # between the panel's title and Multiply
        lines = [line for line in ink_of(session, name) if box[0] < line[0] < box[1]]
        drawn = [runs for _, _, runs in lines]
        expected = steps[name]["panel"]
        assert len(drawn) == len(expected), (name, drawn, expected)
        for runs, (text, width) in zip(drawn, expected):
            ink = runs[-1][1] - runs[0][0] + 1
            assert width - 3 <= ink <= width + 1, (name, text, width, ink)


def test_the_state_subpanel_shows_every_component_whole(session):
    """Opened by a click on its header at -1: a row a component, its label and its value (to
    three decimals, as the readout prints it) each drawn whole ("Quate…" and "-1 | 0. | 0.0"
    before)."""
    from tests.blender_binary.screen import ink_lines

    step = session["steps"]["state"]
    x0, y0, x1, y1 = step["sidebar"]
    lines = ink_lines(session["pixels"]["state"], x0, x1, step["state_header"] + 2, y1, ink=180, white=True)[:7]
    labels = ["q  1", "i", "j", "k", "w  i", "j", "k"]
    values = [*step["q"], *step["w"]]
    widths = step["state_widths"]
    assert len(lines) >= 5, lines  # q's four rows and w's first at least, above the sidebar's bottom
    for (top, _, runs), label, value in zip(lines, labels, values):
        assert len(runs) >= 2, (top, runs)  # the label, the value
        label_ink, value_ink = runs[-2][1] - runs[0][0] + 1, runs[-1][1] - runs[-1][0] + 1
        assert abs(label_ink - widths[label]) <= 3, (label, label_ink, widths[label])
        text = f"{value:.3f}"
        assert widths[text] - 3 <= value_ink <= widths[text] + 1, (text, value_ink, widths[text])


def apart(a, b):
    return a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


def inside(box, outer):
    return box[0] >= outer[0] and box[1] >= outer[1] and box[2] <= outer[2] and box[3] <= outer[3]


def test_the_demonstrator_stands_clear_of_the_cube_and_is_framed_in_every_state(session):
    """Added in the startup scene: in every state reached, the rig's evaluated vertices keep out of
    the Cube's box, are on the screen inside the view and clear of the sidebar, the headers and
    the toolbar (after -i too, where the tag went under the header), seen from the paper's
    eyepoint (the eye in the root's positive j-k quadrant)."""
    for name in ["add", *IN_PANEL, "export"]:
        step = session["steps"][name]
        cube, rig = step["cube_box"], step["rig_box"]
        assert any(rig[n] > cube[n + 3] or cube[n] > rig[n + 3] for n in range(3)), name
        if name == "off_screen":
            continue
        _, j, k = step["eye_in_root"]
        assert j > 0 and k > 0, (name, step["eye_in_root"])
        box = step["rig_on_screen"]
        assert inside(box, step["view"]) and all(apart(box, other) for other in step["covering"].values()), (name, box)


def test_the_view_frames_every_place_the_belt_and_tag_can_reach(session):
    """As Add leaves the view (the view's own projection, Blender's): the rings around every place
    the belt and tag can reach lie in the part of the view clear of the toolbar, headers and
    sidebar, and fill most of it (the viewport's lens seen as Blender draws it: framed with a
    camera's 36 mm sensor the rig took half the size)."""
    step = session["steps"]["add"]
    box = step["reach_on_screen"]
    covering = step["covering"]
    left, right = covering["TOOLS"][2], covering["UI"][0]
    top, bottom = covering["TOOL_HEADER"][3], step["view"][3]
    assert left <= box[0] and box[2] <= right and top <= box[1] and box[3] <= bottom, (box, left, right, top, bottom)
    # most of it: a band above is left for the readout and the view's text info (0.71 of the height measured)
    assert box[3] - box[1] > 0.6 * (bottom - top) or box[2] - box[0] > 0.6 * (right - left), box


def luminance(rgb):
    linear = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in np.asarray(rgb) / 255]
    return 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2]


def contrast(a, b):
    high, low = sorted((luminance(a), luminance(b)), reverse=True)
    return (high + 0.05) / (low + 0.05)


def test_the_readout_reads_on_any_background_beside_its_rig_and_not_off_screen(session):
    """The readout's backdrop holds one place in every state, never covers the rig and stays clear
    of the sidebar and headers; on the screen its text and the i's tint read at 4.5:1 on it over
    the theme's grey and over a white background; with the rig off screen no readout is drawn
    where it was."""
    steps, pixels = session["steps"], session["pixels"]
    held = {tuple(round(v) for v in steps[name]["readout"]) for name in ["add", *IN_PANEL] if name != "off_screen"}
    assert len(held) == 1, held  # in the view Add made, one place in every state: above all the rig can reach
    for name in ["add", *IN_PANEL, "add_again"]:
        box = steps[name]["readout"]
        if name == "off_screen":
            assert box is None
            continue
        assert inside(box, steps[name]["view"]) and all(apart(box, c) for c in steps[name]["covering"].values()), name
        assert apart(box, steps[name]["rig_on_screen"]), name
    for name in ("i", "white"):
        x0, y0, x1, y1 = (round(v) for v in steps[name]["readout"])
        block = pixels[name][y0 + 2 : y1 - 2, x0 + 2 : x1 - 2].reshape(-1, 3).astype(int)
        backdrop = np.median(block, axis=0)
        text = block[block.max(axis=1) > 200]
        tint = block[(block[:, 0] > 200) & (block[:, 0] - block[:, 2] > 40)]  # the i's light red
        assert len(text) > 100 and len(tint) > 5, (name, len(text), len(tint))
        assert contrast(np.median(text, axis=0), backdrop) >= 4.5 and contrast(np.median(tint, axis=0), backdrop) >= 4.5
    x0, y0, x1, y1 = (round(v) for v in steps["back"]["readout"])
    around = pixels["white"][y0 - 12 : y0 - 4, x0:x1].reshape(-1, 3)
    assert np.median(around, axis=0).min() > 240  # the view's background is white there
    dark = lambda image: float(np.mean(image[y0:y1, x0:x1].max(axis=2) < 40))  # noqa: E731
    assert dark(pixels["back"]) > 0.5 and dark(pixels["off_screen"]) < 0.05


def test_the_web_twin_opens_on_the_demonstrators_view(session):
    """File > Export's twin opens from the paper's eyepoint of the demonstrator (the page's camera
    looks along the eyepoint's direction in the stand's frame), every vertex of the rig in every
    state the session reached on it, near its middle (the camera as assets/web/view.js sets it up)."""
    from qd_addon.exports import web_twin
    from qd_addon.presentation import eyepoint
    from tests.addon.test_web_export import ndc

    camera = web_twin.read_page((session["folder"] / "twin.html").read_text(encoding="utf-8"))[2]["camera"]
    position, target = (np.array(camera[key]) for key in ("position", "target"))
    toward_eye = position - target
    toward_eye = np.array([toward_eye[0], -toward_eye[2], toward_eye[1]])  # glTF's y up back to Blender's z up
    stand = np.array(session["exported_root"])[:3, :3]
    local = np.linalg.solve(stand, toward_eye)
    np.testing.assert_allclose(local / np.linalg.norm(local), eyepoint.direction(), atol=1e-3)
    points = np.concatenate([session["steps"][name]["rig_points"] for name in ["add", *IN_PANEL]])
    seen = ndc(camera, points)
    assert np.abs(seen).max() <= 1.0 and np.abs(seen.mean(axis=0)).max() < 0.3


def test_after_attach_belt_the_belt_is_selected_and_active(session):
    assert session["attached"] == {"active_role": "FOLLOWER", "selected": ["FOLLOWER"], "follows": "Cube"}
