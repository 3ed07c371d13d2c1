"""Region rendering: a frame rendered only where it changed, over the frame before, equals the
frame rendered whole (Cycles and EEVEE, the same seed), and the region's bookkeeping (the
projection against Blender's own, the border against the pixels Blender renders, the boxes,
the decision, the compositing) is right. The border is never left set, nor saved."""

import re
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from qd_addon.pipeline import output, regions, scene
from qd_addon.pipeline import render as render_movie
from tests.pipeline.conftest import read_png

FARM_CHUNK = Path(__file__).resolve().parents[2] / "scripts" / "farm_chunk.py"
SIZE = (160, 90)
MEAN, HIGH = 1 / 255, 16 / 255  # the bounds: the mean difference and its 99.9th percentile


def test_the_screen_box_is_blenders_projection_of_the_points():
    built, _, _ = scene.build_scene(scene.SceneOptions(program="i", engine="workbench", resolution=SIZE))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points = np.random.default_rng(1).uniform(-1.5, 1.5, (40, 3))
    box = regions.screen_box(regions.view_projection(built, depsgraph, SIZE), points, SIZE)
    seen = np.array([world_to_camera_view(built, built.camera, Vector(p))[:2] for p in points]) * SIZE
    assert box == pytest.approx((*seen.min(axis=0), *seen.max(axis=0)), abs=1e-3)  # mathutils: 32-bit floats
    behind = built.camera.matrix_world @ Vector((0, 0, 1))  # the camera looks down its -z
    assert regions.screen_box(regions.view_projection(built, depsgraph, SIZE), [behind], SIZE) == (0, 0, *SIZE)
    assert regions.screen_box(np.eye(4), np.empty((0, 3)), SIZE) is None


def test_pixel_regions_cover_the_box_and_its_margin_inside_the_frame():
    assert regions.pixel_region((10.2, 20.7, 30.5, 40.0), SIZE, 3) == (7, 17, 34, 43)
    assert regions.pixel_region((-50, -5, 5, 200), SIZE, 2) == (0, 0, 7, 90)
    assert regions.pixel_region((170, 10, 190, 20), SIZE, 2) is None  # right of the frame
    assert regions.covered([(0, 0, 16, 9), (100, 0, 116, 9)], SIZE) == pytest.approx(0.02)


def test_regions_that_touch_join_and_far_ones_stay_apart_unless_a_render_costs_more():
    a, b, c = (0, 0, 10, 10), (8, 8, 20, 20), (100, 50, 110, 60)
    assert sorted(regions.merged([a, b, c], overhead=0)) == [(0, 0, 20, 20), (100, 50, 110, 60)]
    # joining (0,0,20,20) and c costs 110 * 60 - 400 - 100 = 6100 pixels more than apart
    assert len(regions.merged([a, b, c], overhead=6099)) == 2
    assert regions.merged([a, b, c], overhead=6101) == [(0, 0, 110, 60)]
    assert regions.merged([], overhead=10) == []


def state(view=b"v", **objects):
    return regions.FrameState(view, dict(objects))


def test_the_plan_renders_whole_a_first_frame_a_new_view_or_a_large_change():
    still = ("same", (10, 10, 20, 20))
    before = state(tag=("a", (10, 10, 20, 20)), plate=still)
    moved = state(tag=("b", (30, 10, 40, 20)), plate=still)
    assert regions.plan(None, moved, SIZE, margin=2) == "whole"
    assert regions.plan(before, state(b"camera moved", **moved.objects), SIZE, margin=2) == "whole"
    assert regions.plan(before, before, SIZE, margin=2) == []  # nothing changed: the previous frame
    assert sorted(regions.plan(before, moved, SIZE, margin=2)) == [(8, 8, 22, 22), (28, 8, 42, 22)]  # was and is
    assert regions.plan(before, moved, SIZE, margin=2, overhead=0.01) == [(8, 8, 42, 22)]  # cheaper as one
    assert regions.plan(before, state(plate=still), SIZE, margin=2) == [(8, 8, 22, 22)]  # gone: what it uncovers
    huge = state(tag=("c", (0, 0, 150, 80)), plate=still)
    assert regions.plan(before, huge, SIZE, margin=2) == "whole"
    assert regions.plan(before, huge, SIZE, margin=2, limit=0.95) == [(0, 0, 152, 82)]


def test_the_composite_keeps_the_previous_frame_outside_the_pasted_part():
    previous, rendered = np.zeros((90, 160, 4)), np.ones((90, 160, 4))
    result = regions.composite(previous, rendered, (10, 20, 50, 60), rim=3)
    pasted = np.argwhere(result[..., 0] == 1)  # (row, column): (y, x)
    assert (*pasted.min(axis=0), *(pasted.max(axis=0) + 1)) == (23, 13, 57, 47)
    assert result.sum() == 34 * 34 * 4
    at_edge = regions.composite(previous, rendered, (0, 0, 160, 30), rim=3)  # no rim on the frame's edges
    assert at_edge[:27].all() and not at_edge[27:].any()
    with pytest.raises(ValueError, match="rendered region"):
        regions.composite(previous, rendered[:10], (0, 0, 5, 5))


def test_blender_renders_exactly_the_borders_pixels(tmp_path):
    built, _, _ = scene.build_scene(scene.SceneOptions(program="i", engine="cycles", resolution=SIZE, samples=1))
    output._still_settings(built)
    region = (37, 11, 101, 52)
    with regions.bordered(built, regions.border(region, SIZE)):
        output._render_to(built, tmp_path / "region.png")
    assert not built.render.use_border
    lit = np.argwhere(read_png(tmp_path / "region.png")[..., :3].max(axis=2) > 0)  # outside the border: black
    assert (*lit.min(axis=0)[::-1], *(lit.max(axis=0)[::-1] + 1)) == region


def rendered_over(built, frames, folder, capsys):
    """The frames rendered by the pipeline (regions after the first) and their progress lines' percentages."""
    capsys.readouterr()
    output.render_animation(built, frames[0], frames[-1], folder, "frames")
    percents = re.findall(r"(\d+)% of the frame", capsys.readouterr().out)
    return [int(p) for p in percents]


def assert_same_picture(region_png, whole_png):
    difference = np.abs(read_png(region_png)[..., :3] - read_png(whole_png)[..., :3]).max(axis=2)
    assert difference.mean() <= MEAN and np.percentile(difference, 99.9) <= HIGH, (
        difference.mean() * 255,
        np.percentile(difference, 99.9) * 255,
    )


@pytest.mark.parametrize("engine, frames, samples", [("cycles", (40, 41, 42), 16), ("eevee", (40, 41), 1)])
def test_a_frame_rendered_where_it_changed_equals_it_rendered_whole(
    tmp_path, capsys, monkeypatch, engine, frames, samples
):
    # EEVEE at one sample: its cost is some 1 s a sample whatever the border, and a single sample's
    # pixels, unaveraged, show any difference between the region and the whole frame undiluted
    if engine == "eevee":  # its one region, the changes' joined box, covers most of a frame and would render whole
        monkeypatch.setattr(regions, "AREA_LIMIT", 1.0)
    built, _, _ = scene.build_scene(scene.SceneOptions(program="i j", engine=engine, resolution=SIZE, samples=samples))
    percents = rendered_over(built, frames, tmp_path / "frames", capsys)
    assert percents[0] == 100 and all(0 < p < 100 for p in percents[1:]), percents  # regions after the first
    assert not built.render.use_border
    for frame in frames[1:]:
        built.frame_set(frame)
        output._render_to(built, tmp_path / f"whole_{frame}.png")
        assert_same_picture(tmp_path / "frames" / output.frame_name(frame), tmp_path / f"whole_{frame}.png")


def test_the_baked_file_has_no_border_and_renders_whole(tmp_path, capsys):
    built, _, _ = scene.build_scene(scene.SceneOptions(program="i j", engine="cycles", resolution=SIZE, samples=1))
    rendered_over(built, (40, 41), tmp_path / "frames", capsys)
    output.save_baked(built, tmp_path / "baked.blend")
    with bpy.data.libraries.load(str(tmp_path / "baked.blend")) as (found, loaded):
        loaded.scenes = [built.name]
    saved = loaded.scenes[0]
    try:
        assert not saved.render.use_border and not saved.cycles.use_animated_seed
    finally:
        bpy.data.scenes.remove(saved)


WHOLE_IN_STOCK_BLENDER = """
import sys, bpy
blend, folder, frames = sys.argv[sys.argv.index("--") + 1 :]
bpy.ops.wm.open_mainfile(filepath=blend)
scene = bpy.context.scene
assert not scene.render.use_border
for frame in map(int, frames.split(",")):
    scene.frame_set(frame)
    scene.render.filepath = f"{folder}/whole_{frame:04d}.png"
    bpy.ops.render.render(write_still=True)
"""


def stock_blender(*arguments):
    """Run the bpy module's Python (no add-on) with ``arguments``; its output."""
    done = subprocess.run([sys.executable, *map(str, arguments)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_a_farm_chunk_renders_its_first_frame_whole_and_then_regions_equal_to_whole_frames(tmp_path):
    """The baked scene's chunk rendered by scripts/farm_chunk.py without the add-on, against the same
    file's frames rendered whole, both in processes of their own."""
    blend, local = tmp_path / "scene.blend", tmp_path / "local"
    arguments = ["--program", "i j", "--engine", "cycles", "--resolution", "160x90", "--samples", "16"]
    # frames 78 to 80: x i starting to turn (the frames before hold 1, then x i's caption over the still tag)
    assert render_movie.main([*arguments, "--frames", "78:80", "--out", str(local), "--save-blend", str(blend)]) == 0
    chunk = tmp_path / "chunk"
    said = stock_blender(FARM_CHUNK, "--", blend, "78-80", chunk, local / output.JOIN_PLAN)
    rendered = re.search(r"the frames after the first (\d+)% of the picture", said)
    assert rendered and 0 < int(rendered[1]) < 100, said  # regions after the chunk's first frame
    stock_blender("-c", WHOLE_IN_STOCK_BLENDER, "--", blend, tmp_path, "79,80")
    for frame in (79, 80):
        assert_same_picture(chunk / output.frame_name(frame), tmp_path / f"whole_{frame:04d}.png")
