"""The rotation ball in the pages' data (web_twin.ball_look, ball_of; live_page.scene_data): the
lesson page's ball at every frame is the movie's inset's (its marker's point, its count of jumps),
seen from the inset's eyepoint in the movie's colours; a lesson without the ball carries none."""

import bpy
import numpy as np
import pytest

from qd_addon.exports import live_page, web_twin
from qd_addon.kinds import ball_display
from qd_addon.pipeline import glyphs, scene
from qd_addon.presentation import eyepoint, pacing

PROGRAM = "k k i j"  # one jump at -1 after k k, then along the surface and back in


@pytest.fixture(scope="module")
def built():
    return scene.build_scene(scene.SceneOptions(program=PROGRAM, rotation_ball=True, resolution=(64, 36), fps=8))


def test_the_twins_ball_is_the_movies_inset_frame_for_frame(built):
    scene_, _, animated = built
    belt = animated.belts[0]
    state = web_twin.twin_parts(scene_).state
    ball, first = state["ball"], state["frame_start"]
    frames = range(first, state["frame_end"] + 1)
    assert len(ball["points"]) == len(frames) and len(ball["crossings"]) == 1
    counts = {obj["qd_ball_jumps"]: obj for obj in scene_.objects if "qd_ball_jumps" in obj}
    for n, frame in enumerate(frames):
        np.testing.assert_allclose(ball["points"][n], ball_display.point_at(belt, frame), atol=1e-5, err_msg=str(frame))
        scene_.frame_set(frame)
        shown = [count for count, obj in counts.items() if not obj.hide_render]
        assert shown == [sum(c <= n for c in ball["crossings"])], frame  # the inset's count on that frame
    np.testing.assert_allclose(ball["exits"], [[0.0, 0.0, np.pi]], atol=1e-6)


def test_the_ball_is_seen_from_the_insets_eyepoint_in_the_movies_colours(built):
    scene_, _, animated = built
    look = web_twin.ball_look(scene_, animated.belts[0])
    np.testing.assert_allclose(look["view"], eyepoint.view_axes(eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH))
    for axis in "ijk":  # the labels in the readout's text hues, darkened for 4.5:1, not the axes' own
        np.testing.assert_allclose(look["labels"][axis], glyphs.IMAGINARY_COLOURS[axis][:3], atol=1e-6)
        np.testing.assert_allclose(look["colours"][axis], bpy.data.materials[f"QD Axis {axis}"].diffuse_color[:3])
    for part, colour in (("path", ball_display.PATH_COLOUR), ("jump", ball_display.JUMP_COLOUR)):
        np.testing.assert_allclose(look["colours"][part], colour[:3])
    assert live_page.scene_data(scene_, pacing.Pace())["ball"] == look


def test_a_lesson_without_the_ball_carries_none():
    scene_, _, animated = scene.build_scene(scene.SceneOptions(program="k k", resolution=(64, 36), fps=8))
    assert web_twin.ball_look(scene_, animated.belts[0]) is None
    assert web_twin.ball_of(None, [[1.0, 0.0, 0.0, 0.0]]) is None
    assert live_page.scene_data(scene_, pacing.Pace())["ball"] is None
