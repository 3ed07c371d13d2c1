"""--show-frame: the belts' frames (figure 8) in the movies, baked for the farms."""

import bpy

from qd_addon.kinds import belt_frame
from scripts import render_movie
from scripts.qd_pipeline import bake, scene


def test_the_flag_reaches_every_belt_and_the_frames_bake(tmp_path):
    args = render_movie.parse_arguments(["--program", "fig2", "--show-frame", "--out", str(tmp_path / "x.png")])
    assert args.show_frame and not render_movie.parse_arguments(["--out", str(tmp_path / "x.png")]).show_frame
    built, _, animated = scene.build_scene(render_movie.scene_options(args))
    shown = [belt_frame.find(belt) for belt in animated.belts]
    assert len(shown) == 3 and None not in shown
    built.frame_end = built.frame_start + 3  # a few frames are enough to bake
    bake.bake_scene(built)
    assert all(len(frame.data.shape_keys.key_blocks) == 1 + 4 for frame in shown)  # the basis and a key a frame
    bpy.ops.wm.read_homefile(use_empty=True)


def test_fig8_shows_the_frame():
    _, _, animated = scene.build_scene(scene.SceneOptions(program="fig8", resolution=(64, 36), samples=1, fps=10))
    assert belt_frame.find(animated.belts[0]) is not None
    bpy.ops.wm.read_homefile(use_empty=True)
