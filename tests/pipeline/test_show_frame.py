"""--show-frame: the belts' frames (figure 8) in the movies, baked for the farms."""

import bpy
import numpy as np

from qd_addon.blender import belt_frame
from qd_addon.pipeline import bake, output, scene
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.contrast import contrast_ratio, relative_luminance
from tests.pipeline.conftest import read_png
from tests.pipeline.test_framing import camera_transform


def test_the_flag_reaches_every_belt_and_the_frames_bake(tmp_path):
    args = render_movie.parse_arguments(["--program", "fig2", "--show-frame", "--out", str(tmp_path / "x.png")])
    assert args.show_frame and not render_movie.parse_arguments(["--out", str(tmp_path / "x.png")]).show_frame
    built, _, animated = scene.build_scene(render_movie.scene_options(args))
    shown = [belt_frame.find(belt) for belt in animated.belts]
    assert len(shown) == 3 and None not in shown
    built.frame_end = built.frame_start + 3  # a few frames are enough to bake
    drawn = []
    for frame in range(built.frame_start, built.frame_end + 1):
        built.frame_set(frame)
        drawn.append([tuple(vertex.co) for arrows in shown for vertex in arrows.data.vertices])
    shapes = 1 + sum(drawn[n] != drawn[n - 1] for n in range(1, len(drawn)))
    bake.bake_scene(built)
    assert all(len(frame.data.shape_keys.key_blocks) == 1 + shapes for frame in shown)  # the basis and a key a shape
    bpy.ops.wm.read_homefile(use_empty=True)


def test_fig8_shows_the_frame():
    _, _, animated = scene.build_scene(scene.SceneOptions(program="fig8", resolution=(64, 36), samples=1, fps=10))
    assert belt_frame.find(animated.belts[0]) is not None
    bpy.ops.wm.read_homefile(use_empty=True)


def test_fig8_draws_a_few_large_arrows_and_a_legend_in_their_colours(tmp_path):
    """At most 5 stations of three arrows, its arrows a median 6 % of the frame's height long or more
    (its evaluated vertices projected by the camera); a legend naming t, b and n, each line in its
    arrows' hue, whose ink reads at 4.5:1 on the backdrop in a 640x360 Workbench render."""
    built, _, animated = scene.build_scene(scene.SceneOptions(program="fig8", resolution=(640, 360)))
    frame = belt_frame.find(animated.belts[0])
    template = len(belt_frame.arrow_template()[0])
    arrows = len(frame.data.vertices) // template
    assert arrows <= 15 and arrows % 3 == 0
    built.frame_set(91)
    transform = camera_transform(built)
    matrix = np.array(frame.matrix_world)
    points = np.array([tuple(v.co) for v in frame.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.vertices])
    points = points @ matrix[:3, :3].T + matrix[:3, 3]
    aspect = 640 / 360  # lengths in frame heights
    lengths = [
        max(np.ptp(xy, axis=0) * (aspect, 1)) for xy in (frame_xy(transform, part) for part in np.split(points, arrows))
    ]
    assert np.median(lengths) >= 0.06, np.median(lengths)
    legend = {obj["qd_legend"]: obj for obj in built.objects if "qd_legend" in obj}
    assert sorted(legend) == ["b", "n", "t"]
    arrow_colours = dict(zip("tbn", (frame.data.materials[n].diffuse_color for n in range(3))))
    output_path = tmp_path / "fig8.png"
    output.render_still(built, 91, output_path)
    pixels = read_png(output_path)[:, :, :3]
    backdrop = relative_luminance(pixels[-5, -5])
    for name, obj in legend.items():
        hue = int(np.argmax(arrow_colours[name][:3]))
        assert int(np.argmax(obj.data.materials[0].diffuse_color[:3])) == hue, name
        box = frame_xy(transform, np.array([tuple(obj.matrix_world @ v.co) for v in obj.data.vertices]))
        (x0, y0), (x1, y1) = (
            np.floor(box.min(axis=0) * (640, 360)).astype(int),
            np.ceil(box.max(axis=0) * (640, 360)).astype(int),
        )
        region = pixels[y0:y1, x0:x1].reshape(-1, 3)
        ink = region[region[:, hue] - np.delete(region, hue, axis=1).max(axis=1) > 0.12]
        assert len(ink) >= 20, (name, len(ink))
        ratios = np.sort(contrast_ratio(relative_luminance(ink), backdrop))[::-1]
        assert ratios[: max(1, len(ratios) // 10)].min() >= 4.5, (name, ratios[:3])
    bpy.ops.wm.read_homefile(use_empty=True)


def frame_xy(transform, points):
    clip = np.c_[points, np.ones(len(points))] @ transform.T
    return 0.5 * (clip[:, :2] / clip[:, 3:] + 1.0)
