"""The sphere tracer (appendix) against Blender's render of the same deformed belt as a mesh,
and scripts/sphere_trace.py.

The mesh is a fine grid over the six faces of the undeformed belt (the thin box ∩ HB), its
vertices moved by the deformation itself; Workbench renders it without anti-aliasing through
a Blender camera built from the tracer's Camera, and its alpha is the silhouette.
"""

import math

import bpy
import mathutils
import numpy as np
import pytest

from qd_addon.core import belt_trick_deformation, unfurling_deformation
from qd_addon.core import sphere_tracing as st
from scripts import sphere_trace
from tests.pipeline.conftest import read_png

R0 = 0.25
WIDTH, HEIGHT = 160, 120


def sheet(x, y, r):
    """A grid of points (x, y, sqrt(r^2 - x^2 - y^2)) (on the sphere of radius r) and its quads."""
    x, y, r = np.broadcast_arrays(x, y, r)
    rows, columns = x.shape
    vertices = np.stack([x, y, np.sqrt(r * r - x * x - y * y)], axis=-1).reshape(-1, 3)
    corners = (np.arange(rows - 1)[:, None] * columns + np.arange(columns - 1)).reshape(-1, 1)
    return vertices, corners + np.array([0, 1, columns + 1, columns])


def belt_surface(belt, radial=400, across=32, through=3):
    """The surface of the undeformed belt: top, bottom and sides (rows on the spheres of radius
    r0..1, so the 720-degree twist is finely sampled) and the two spherical end caps."""
    rho, half = belt.rho, belt.thickness / 2
    x, y = np.linspace(-rho, rho, across)[None, :], np.linspace(-half, half, through)[None, :]
    r = np.linspace(belt.r0, 1.0, radial)[:, None]
    sheets = [
        sheet(x, -half, r),
        sheet(x, half, r),
        sheet(-rho, y, r),
        sheet(rho, y, r),
        sheet(x, y.T, belt.r0),
        sheet(x, y.T, 1.0),
    ]
    offsets = np.cumsum([0] + [len(vertices) for vertices, _ in sheets[:-1]])
    return (
        np.concatenate([vertices for vertices, _ in sheets]),
        np.concatenate([quads + offset for (_, quads), offset in zip(sheets, offsets)]),
    )


def blender_camera(scene, camera):
    """A Blender camera reproducing st.Camera (see its docstring)."""
    data = bpy.data.cameras.new("tracer")
    data.type, data.sensor_fit, data.angle_y = "PERSP", "VERTICAL", math.radians(camera.fov_y)
    data.shift_x = data.shift_y = 0.0
    data.clip_start, data.clip_end = 0.01, 100.0
    obj = bpy.data.objects.new("tracer", data)
    scene.collection.objects.link(obj)
    obj.matrix_world = mathutils.Matrix(camera.matrix_world().tolist())
    scene.camera = obj


def mesh_silhouette(belt, camera, path):
    """Workbench's alpha for the deformed belt mesh, (HEIGHT, WIDTH) bool, row 0 at the top."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    vertices, quads = belt_surface(belt)
    if belt.family == "unfurling":
        vertices = unfurling_deformation(vertices, belt.s, belt.t, belt.r0)
    else:
        vertices = belt_trick_deformation(vertices, belt.t, belt.r0)
    mesh = bpy.data.meshes.new("belt")
    mesh.from_pydata(vertices.tolist(), [], quads.tolist())
    scene.collection.objects.link(bpy.data.objects.new("belt", mesh))
    blender_camera(scene, camera)
    render = scene.render
    render.engine = "BLENDER_WORKBENCH"
    render.resolution_x, render.resolution_y, render.resolution_percentage = WIDTH, HEIGHT, 100
    render.pixel_aspect_x = render.pixel_aspect_y = 1.0
    render.film_transparent = True
    scene.display.render_aa = "OFF"
    scene.display.shading.light = "FLAT"
    render.image_settings.file_format, render.image_settings.color_mode = "PNG", "RGBA"
    render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)[::-1, :, 3] > 0.5  # Blender's rows run bottom-up


@pytest.mark.parametrize(
    "s, t, family",
    [(1.0, 0.5, "unfurling"), (0.3, 0.0, "unfurling"), (1.0, 0.0, "unfurling"), (0.0, 0.3, "belt_trick")],
)
def test_the_silhouette_matches_blenders_mesh_render(tmp_path, s, t, family):
    camera = st.Camera()
    belt = st.DeformedBelt(s, t, R0, family)
    mesh = mesh_silhouette(belt, camera, tmp_path / "mesh.png")
    _, traced = st.render(s, t, R0, WIDTH, HEIGHT, camera, family)
    iou = (mesh & traced).sum() / (mesh | traced).sum()
    print(f"IoU at (s, t) = ({s}, {t}), {family}: {iou:.4f} ({traced.sum()} traced, {mesh.sum()} mesh pixels)")
    assert mesh.sum() > 300 and iou >= 0.95


def test_the_script_writes_a_png(tmp_path, capsys):
    out = tmp_path / "renders" / "unfurl.png"
    assert sphere_trace.main(["--s", "1", "--t", "0.5", "--resolution", "48x36", "--out", str(out)]) == 0
    image = read_png(out)
    assert image.shape == (36, 48, 4) and image[..., :3].std() > 0.02
    assert [p.name for p in out.parent.iterdir()] == ["unfurl.png"]
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["--s", "2"], "2.0"),
        (["--r0", "1"], "1.0"),
        (["--resolution", "0x10"], "0"),
        (["--resolution", "big"], "'big'"),
        (["--camera", "1,2"], "'1,2'"),
        (["--out", "x.jpg"], "x.jpg"),
        (["--family", "twist"], "'twist'"),
    ],
)
def test_the_script_reports_bad_input_in_one_line(tmp_path, capsys, arguments, named):
    assert sphere_trace.main(["--out", str(tmp_path / "x.png"), *arguments]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and error.startswith("sphere_trace.py: error:") and named in error
    assert not list(tmp_path.iterdir())
