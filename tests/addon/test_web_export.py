"""File > Export > Web Twin opens on the demonstrator's own view: from the paper's eyepoint, every
place the belt and tag reach framed, not on the startup scene's camera (where the rig is tiny)."""

import math

import bpy
import numpy as np
import pytest

from qd_addon.exports import web_twin
from tests.addon.test_placement import STATES, world_points


def ndc(camera, points):
    """Where world ``points`` land on the page (x and y in [-1, 1] inside), by the twin's camera
    as the page sets it up (assets/web/view.js: the fov spans the width for a HORIZONTAL fit),
    on a canvas of the camera's aspect."""
    y_up = np.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)  # glTF's axes
    position, target, up = (np.array(camera[key]) for key in ("position", "target", "up"))
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    upward = np.cross(right, forward)
    relative = y_up - position
    depth = relative @ forward
    assert (depth > 0).all()
    half = math.tan(math.radians(camera["fov"]) / 2)
    across, high = (half, half / camera["aspect"]) if camera["fit"] == "HORIZONTAL" else (half * camera["aspect"], half)
    return np.stack([relative @ right / depth / across, relative @ upward / depth / high], axis=1)


def exported(tmp_path, **options):
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out), **options) == {"FINISHED"}
    return web_twin.read_page(out.read_text(encoding="utf-8"))[2]["camera"]


def every_state(belt):
    points = []
    for w in STATES:
        belt.qd.w = w
        bpy.context.view_layer.update()
        points.append(world_points(belt.parent))
    return np.concatenate(points)


def test_the_twin_opens_on_the_demonstrators_own_view(tmp_path):
    """In the startup scene (its Camera far off): every vertex of the demonstrator in every state
    of STATES is on the page's first view and fills most of its height or width; the scene
    camera's view, still on offer, shows it at two thirds of that size at most."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    objects = sorted(obj.name for obj in bpy.data.objects)
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    assert bpy.ops.qd.run_program(program="i j k") == {"FINISHED"}
    camera = exported(tmp_path)
    assert sorted(obj.name for obj in bpy.data.objects) == sorted(
        objects + [o.name for o in belt.parent.children_recursive] + [belt.parent.name]
    )
    assert bpy.context.scene.camera.name == "Camera"  # the scene's own, as it was
    points = every_state(belt)
    seen = ndc(camera, points)
    assert np.abs(seen).max() <= 1.0
    assert np.ptp(seen[:, 1]) > 1.2 or np.ptp(seen[:, 0]) > 1.2  # more than 60% of the height or width
    far = ndc(exported(tmp_path, view="CAMERA"), points)
    assert np.ptp(seen, axis=0).max() > 1.5 * np.ptp(far, axis=0).max()


def test_without_a_camera_the_demonstrators_view_is_the_twins(empty_scene, tmp_path):
    assert bpy.context.scene.camera is None
    with pytest.raises(RuntimeError, match="demonstrator or a camera"):
        bpy.ops.qd.export_web_twin(filepath=str(tmp_path / "none.html"))
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    bpy.ops.qd.multiply(axis="i")
    assert np.abs(ndc(exported(tmp_path), every_state(bpy.context.active_object))).max() <= 1.0
    with pytest.raises(RuntimeError, match="no camera"):
        bpy.ops.qd.export_web_twin(filepath=str(tmp_path / "twin.html"), view="CAMERA")


def test_the_twins_readout_is_written_as_the_belts_readout_angles_say(empty_scene, tmp_path):
    """File > Export's twin prints each frame's readout as the belt's Readout Angles write it, in
    the typeset readout's words, and tells the page's readout that form: at q = k the class's
    e^((pi/2)k), or the angle in degrees."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    assert bpy.ops.qd.multiply(axis="k") == {"FINISHED"}
    for angles, at_k in (
        ("radians", "= e^((\u03c0/2)k)"),
        ("degrees", "= e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k))"),
    ):
        belt.qd.readout_angles = angles
        out = tmp_path / f"{angles}.html"
        assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
        state = web_twin.read_page(out.read_text(encoding="utf-8"))[2]
        assert state["readout_angles"] == angles
        assert state["states"][belt.name][-1]["readout"] == "q = +0.000 + 0.000i + 0.000j + 1.000k\n" + at_k
