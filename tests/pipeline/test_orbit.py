"""--camera orbit: the camera swings about the look's target only while a state is held, eases in
and out of each hold, keeps its distance and height, and the texts and insets ride with it."""

import math

import bpy
import numpy as np
import pytest

from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline import scene as scene_module
from qd_addon.pipeline.viewpoint import ORBIT_PULL_BACK, paper_to_world


@pytest.fixture(scope="module")
def orbiting():
    built, preset, animated = scene_module.build_scene(scene_module.SceneOptions(program="i j", camera="orbit"))
    poses = {}
    for frame in range(built.frame_start, built.frame_end + 1):
        built.frame_set(frame)
        poses[frame] = np.array(built.camera.matrix_world)
    held = {1 + f for s in animated.schedule.segments for f in range(s.still, s.end)}
    held |= set(range(1 + animated.schedule.frames, built.frame_end + 1))
    return built, preset, poses, held


def test_the_camera_moves_only_during_holds_and_stands_still_while_the_tag_turns(orbiting):
    built, _, poses, held = orbiting
    moved = {f for f in poses if f > built.frame_start and not np.allclose(poses[f], poses[f - 1], atol=1e-6)}
    assert moved and moved <= held
    assert len(moved) > 0.5 * len(held)


def test_the_camera_keeps_its_distance_and_height_and_looks_at_the_target(orbiting):
    _, preset, poses, _ = orbiting
    look = preset.look
    target = np.array(paper_to_world(look.target))
    turns = []
    for pose in poses.values():
        location, forward = pose[:3, 3], -pose[:3, 2]
        offset = location - target
        distance = ORBIT_PULL_BACK * look.distance  # a little farther: the swing's sweep stays in the frame
        assert np.linalg.norm(offset) == pytest.approx(distance, abs=1e-4)
        assert math.asin(offset[2] / distance) == pytest.approx(look.elevation, abs=1e-4)
        np.testing.assert_allclose(forward, -offset / np.linalg.norm(offset), atol=1e-4)
        turns.append(math.atan2(offset[0], -offset[1]) - look.azimuth)
    assert 0.1 < max(np.abs(turns)) <= 0.25  # a slow swing of about 10 degrees either side


def test_the_camera_eases_in_and_out_of_every_hold(orbiting):
    built, _, poses, held = orbiting
    location = {f: poses[f][:3, 3] for f in poses}
    steps = {f: np.linalg.norm(location[f] - location[f - 1]) for f in poses if f > built.frame_start}
    fastest = max(steps.values())
    boundaries = [f for f in steps if (f in held) != (f - 1 in held)]
    assert boundaries and all(steps[f] < 0.1 * fastest for f in boundaries)


def test_captions_readouts_and_insets_ride_with_the_camera(orbiting):
    built, _, poses, _ = orbiting
    riders = [
        obj
        for obj in built.objects
        if "qd_caption" in obj or "qd_belt" in obj or ("qd_inset" in obj and obj.data.name == "QD Inset Backdrop")
    ]  # the inset's tag turns
    assert len(riders) >= 3
    relative = {}
    for frame in (1, 30, max(poses)):
        built.frame_set(frame)
        for obj in (rider for rider in riders if not rider.hide_viewport):  # hidden ones are not evaluated
            depsgraph = bpy.context.evaluated_depsgraph_get()
            camera, rider = (o.evaluated_get(depsgraph).matrix_world for o in (built.camera, obj))
            seen = np.linalg.inv(np.array(camera)) @ np.array(rider)
            np.testing.assert_allclose(seen, relative.setdefault(obj.name, seen), atol=1e-5)
    assert len(relative) >= 3


def test_the_command_line_passes_camera_orbit_and_refuses_other_cameras(tmp_path, capsys):
    args = render_movie.parse_arguments(["--camera", "orbit", "--out", str(tmp_path / "x.png")])
    assert render_movie.scene_options(args).camera == "orbit"
    assert (
        render_movie.scene_options(render_movie.parse_arguments(["--out", str(tmp_path / "x.png")])).camera == "fixed"
    )
    assert render_movie.main(["--camera", "spin", "--out", str(tmp_path / "x.png")]) == 2
    assert "--camera" in capsys.readouterr().err and not list(tmp_path.iterdir())
