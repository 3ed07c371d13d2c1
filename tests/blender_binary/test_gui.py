"""The GUI under Xvfb: Blender starts with the installed extension, and gui_script.py (its
--python startup script) adds a demonstrator in the 3D viewport, opens the sidebar's
Quaternion tab, runs i, j, k, the belt trick and reset, and takes a screenshot after each.
The screenshots are kept (see the ``artifacts`` fixture)."""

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


@pytest.fixture
def display(chroot):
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


def keep(shots, session, kept):
    """The session's screenshots and log kept in ``kept``; no Python traceback in the log."""
    shutil.copytree(shots, kept, dirs_exist_ok=True)
    (kept / "blender.log").write_text(session.stdout)
    print(f"\nscreenshots and log in {kept}")
    assert "Traceback" not in session.stdout, session.stdout


def close(a, b):
    return np.allclose(a, b, atol=1e-5)


def test_the_panels_operators_in_a_real_session(chroot, display, tmp_path, artifacts):
    install_extension(chroot, tmp_path)
    shots = tmp_path / "shots"
    shots.mkdir()
    session = gui_session(chroot, display, "gui_script.py", shots, user=tmp_path / "user", timeout=240)
    keep(shots, session, artifacts / "gui")
    steps = {step["step"]: step for step in json.loads((shots / "steps.json").read_text())}
    assert list(steps) == ["add", "i", "j", "k", "belt_trick", "reset", "new", "add_again"]
    assert all(step["status"] == ["FINISHED"] for step in steps.values())
    assert all(steps[name]["tab"] == "Quaternion" for name in ("i", "j", "k", "belt_trick", "reset"))
    assert close(steps["add"]["q"], [1, 0, 0, 0]) and close(steps["add"]["w"], [0, 0, 0])
    assert close(steps["i"]["q"], [0, 1, 0, 0])
    assert close(steps["j"]["q"], [0, 0, 0, 1])  # i j = k
    assert close(steps["k"]["q"], [-1, 0, 0, 0])  # k k = -1: a full twist, |w| = pi
    assert math.isclose(np.linalg.norm(steps["k"]["w"]), math.pi, abs_tol=1e-5)
    assert close(steps["belt_trick"]["q"], [-1, 0, 0, 0])  # the tag stays; the belt's w crosses to -w
    assert close(steps["belt_trick"]["w"], -np.array(steps["k"]["w"]))
    assert close(steps["reset"]["q"], [1, 0, 0, 0]) and close(steps["reset"]["w"], [0, 0, 0])
    frames = sorted(p.name for p in shots.glob("*.png"))
    assert len(frames) == 8
    for name in frames:  # the screen itself: Blender's window, not a black or blank image
        assert chroot.probe(shots / name)[1:] == SCREEN
        assert chroot.pixels(shots / name)[0].std() > 10, name
    for number, name in enumerate(steps):
        if name != "new":
            check_view_and_readout(steps[name], chroot.pixels(shots / frames[number])[0], name)


def inside(box, outer):
    return box[0] >= outer[0] and box[1] >= outer[1] and box[2] <= outer[2] and box[3] <= outer[3]


def apart(a, b):
    return a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


def check_view_and_readout(step, screen, name):
    """Added from the viewport, the demonstrator is seen from the paper's eyepoint (the eye in the
    root's positive j-k quadrant); its typeset readout lies inside the view, clear of the sidebar
    and the header, and is drawn there: light text and the k's blue tint, also after File > New."""
    _, j, k = step["eye_in_root"]
    assert j > 0 and k > 0, (name, step["eye_in_root"])
    box = [round(v) for v in step["readout"]]
    assert inside(box, step["view"]) and all(apart(box, other) for other in step["covering"]), (name, step)
    pixels = screen[box[1] : box[3], box[0] : box[2]].astype(int)
    light = (pixels.min(axis=2) > 200).sum()
    tinted_k = ((pixels[..., 2] > 200) & (pixels[..., 2] - pixels[..., 0] > 50)).sum()
    assert light > 100 and tinted_k > 5, (name, light, tinted_k)
