"""Movies a class can follow, measured on what Blender evaluates and on the files written: the
belt trick's length and speed, the holds, the captions (burnt in and as subtitles) and the
readout's size and signs."""

import functools
import math
from typing import NamedTuple

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view

from qd_addon.blender import animation, lookup
from qd_addon.pipeline import glyphs, holds
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline import scene as pipeline_scene
from qd_addon.presentation import captions, typeset
from qd_addon.presentation.program import Multiply, MultiplyBy, Pause, Reset
from tests.pipeline.conftest import assert_same_render, read_png
from tests.pipeline.test_readout import spelled
from tests.presentation.test_reading import read_subtitles, too_short

FPS = 30


def built(program):
    options = pipeline_scene.SceneOptions(program=program, resolution=(320, 180), fps=FPS)
    return pipeline_scene.build_scene(options)


class Track(NamedTuple):
    """A belt and its tag, frame by frame (arrays over the frames from the scene's first)."""

    matrices: np.ndarray  # the tag's matrix_world
    points: np.ndarray  # the world positions of the tag's corners (its mesh's bounding box)
    lengths: np.ndarray  # the belt's |w|, from its F-curves
    quaternions: np.ndarray  # the belt's q (its evaluated property)
    rotations: list  # the tag's world rotation (from matrix_world)
    geodesics: np.ndarray  # the belt's w (its evaluated property)


def tag_track(scene, belt):
    """The ``Track`` of ``belt`` as Blender evaluates it. A frame at which every F-curve has the
    value it had at the frame before shows what that frame showed (``holds.distinct_frames``,
    held against the evaluated scene in ``tests/pipeline/test_holds.py``): it has that frame's
    values, unevaluated."""
    tag = lookup.tag_of(belt)
    corners = [np.array(corner) for corner in tag.bound_box]
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    track = []
    for frame, new in zip(frames, holds.distinct_frames(scene, frames)):
        if new:
            scene.frame_set(frame)
            matrix = np.array(tag.matrix_world)
            values = (
                matrix,
                [(matrix @ np.append(corner, 1.0))[:3] for corner in corners],
                np.linalg.norm(animation.geodesic_at(belt, frame)),
                np.array(belt.qd.q),
                tag.matrix_world.to_quaternion(),
                np.array(belt.qd.w),
            )
        track.append(values)
    matrices, points, lengths, quaternions, rotations, geodesics = (list(column) for column in zip(*track))
    return Track(*map(np.array, (matrices, points, lengths, quaternions)), rotations, np.array(geodesics))


@functools.cache
def lesson_track(program):
    """``program``'s lesson (``pacing.Schedule``: its segments), its cues and its first belt's
    ``tag_track``: plain data kept for the tests that measure the same program (the scene itself
    is built anew for each test)."""
    scene, _, animated = built(program)
    return animated.schedule, animated.cues, tag_track(scene, animated.belts[0])


def motion_runs(moving, bridge=0):
    """(first, end) of each run of True in ``moving`` (frame steps where the tag moves), runs
    apart by at most ``bridge`` steps joined (a belt trick may keep the tag still a moment)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], moving.astype(int), [0]])))
    runs = []
    for start, end in zip(edges[::2], edges[1::2]):
        if runs and start - runs[-1][1] <= bridge:
            runs[-1] = (runs[-1][0], end)
        else:
            runs.append((start, end))
    return runs


@pytest.mark.parametrize("program", ["hold-k", "default"])
def test_the_belt_trick_takes_its_time_and_is_no_whip(program):
    _, _, track = lesson_track(program)
    points, lengths, q = track.points, track.lengths, track.quaternions
    speed = np.linalg.norm(np.diff(points, axis=0), axis=2).max(axis=1)  # the tag's fastest point a frame
    at_minus_one = np.abs(q[:, 0] + 1.0) < 1e-5
    in_trick = at_minus_one[1:] & at_minus_one[:-1] & (np.abs(np.diff(lengths)) < 1e-4) & (speed > 1e-7)
    tricks = motion_runs(in_trick)
    assert tricks, "no belt trick found"
    turning = speed[~in_trick & (speed > 1e-7)].max()
    for start, end in tricks:
        assert (end - start) / FPS >= 5.0  # a class can follow it
        assert speed[start:end].max() <= 3.0 * turning + 1e-9  # the tag at most 3 times its fastest turn


@pytest.mark.parametrize("program", ["default", "fig3", "ijk", "plate", "fig7", "cube"])
def test_a_class_pace_turns_resets_and_holds(program):
    """Each state reached held 2.5 s, each half turn of a multiplication 1.5 s, each reset 1.2 s
    and never turning faster than a multiplication: measured on the tag Blender evaluates (and
    the belt's w: in the plate's belt trick the tag sits still at the root while the belt moves)."""
    lesson, _, track = lesson_track(program)
    points, rotations, geodesics = track.points, track.rotations, track.geodesics
    moving = np.linalg.norm(np.diff(points, axis=0), axis=2).max(axis=1) > 1e-7
    moving |= np.linalg.norm(np.diff(geodesics, axis=0), axis=1) > 1e-7  # a belt trick with the tag still
    angular = np.array([a.rotation_difference(b).angle for a, b in zip(rotations, rotations[1:])])
    angular = np.minimum(angular, 2 * math.pi - angular)  # q and -q: the same rotation
    segments = [segment for segment in lesson.segments[1:] if not isinstance(segment.move, Pause)]
    moves = [segment.move for segment in segments]
    # a move's motion: its runs (a still inside it, after a belt trick while a caption is read, joined)
    runs = []
    for segment in segments:
        inside = [(a, b) for a, b in motion_runs(moving, bridge=FPS // 2) if segment.start <= a + 1 <= segment.still]
        runs.append((inside[0][0], inside[-1][1]))
    holds = [(b - a) / FPS for (_, a), (b, _) in zip(runs, runs[1:])] + [(len(moving) - runs[-1][1]) / FPS]
    assert min(holds) >= 2.5
    turns = [(run, move) for run, move in zip(runs, moves) if not isinstance(move, Reset)]
    for (start, end), move in turns:
        half_turns = angular[start:end].sum() / math.pi
        if isinstance(move, Multiply | MultiplyBy):
            assert (end - start) / FPS >= 1.5 * half_turns - 1e-9, move
    fastest_turn = max(angular[start:end].max() for (start, end), _ in turns)
    for (start, end), move in zip(runs, moves):
        if isinstance(move, Reset):
            assert (end - start) / FPS >= 1.2
            assert angular[start:end].max() <= fastest_turn * (1 + 1e-3)


def test_the_tour_holds_still_at_each_state_it_shows():
    lesson, _, track = lesson_track("default")
    points = track.points
    moved = np.linalg.norm(np.diff(points, axis=0), axis=2).max(axis=1) > 1e-7
    still_runs = np.flatnonzero(np.diff(np.concatenate([[1], moved.astype(int), [1]])))
    holds = [(b - a) / FPS for a, b in zip(still_runs[::2], still_runs[1::2])]
    states = [segment for segment in lesson.segments if segment.move is not None]
    assert len(holds) >= len(states) and min(holds) >= 0.5
    named = [captions.state_name(segment.state.q) for segment in states]
    assert named[:7] == ["1", "i", "1", "j", "1", "k", "1"]  # 1, then i, j and k one at a time from it
    assert "k" in named and "\u22121" in named and named[-1] == "1"  # i j = k, k k = -1, back to 1


def test_the_tour_says_at_minus_one_that_the_twist_tells_the_sign():
    _, cues, track = lesson_track("default")
    (cue,) = [cue for cue in cues if "no sign" in cue.text]
    assert "twist" in cue.text and cue.text.startswith("k k = \u22121")
    frames = slice(round(cue.start * FPS / 1000), round(cue.end * FPS / 1000))  # the cues' 0 is the first frame
    assert frames.stop - frames.start >= 2.5 * FPS
    held = track.quaternions[frames]
    np.testing.assert_allclose(held, np.broadcast_to([-1, 0, 0, 0], held.shape), atol=1e-6)  # at -1 throughout
    matrices = track.matrices[frames]
    np.testing.assert_allclose(matrices, np.broadcast_to(matrices[0], matrices.shape), atol=1e-6)


def test_each_caption_is_burnt_in_during_its_cue_only():
    scene, _, animated = built('"a caption of my own" i j ="i j = k, written" +"added" k')
    texts = sorted((obj for obj in scene.objects if obj.get("qd_caption") is not None), key=lambda o: o.name)
    assert [obj["qd_caption"] for obj in texts] == [cue.text for cue in animated.cues]
    assert animated.cues[1].text == "a caption of my own"
    assert [cue.text for cue in animated.cues[3:]] == ["i j = k, written", "\u00d7 k\nadded", "k k = \u22121\nadded"]
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    for frame, new in zip(frames, holds.distinct_frames(scene, frames)):  # one caption at a time, never none
        if new:  # else it shows what the frame before showed (``tag_track``)
            scene.frame_set(frame)
            assert sum(not obj.hide_render for obj in texts) == 1, frame
    for cue, text in zip(animated.cues, texts):
        frame = 1 + round((cue.start + cue.end) / 2 * FPS / 1000)
        scene.frame_set(frame)
        shown = [obj for obj in texts if not obj.hide_render]
        assert shown == [text]
        assert "".join(spelled(text)) == "".join(g.character for g in typeset.layout(cue.text) if g.character != " ")


def test_the_subtitles_beside_a_movie_match_its_steps_and_length(tmp_path):
    out = tmp_path / "lesson.mp4"
    # 2 frames a second: the cues and the movie share one clock at any rate, and it renders a fifteenth of the frames
    assert render_movie.main(["--program", "k k trick", "--resolution", "64x36", "--fps", "2", "--out", str(out)]) == 0
    vtt, srt = (
        captions.parse_subtitles(captions.subtitle_file(out, suffix).read_text(encoding="utf-8"))
        for suffix in (".vtt", ".srt")
    )
    assert vtt == srt  # the same cues, the same timing
    clip = bpy.data.movieclips.load(str(out))
    length_ms = clip.frame_duration * 1000 / clip.fps
    assert vtt[0].start == 0 and vtt[-1].end == pytest.approx(length_ms, abs=1)
    assert all(a.end <= b.start for a, b in zip(vtt, vtt[1:])) and all(c.start < c.end for c in vtt)
    texts = [cue.text for cue in vtt]
    assert "\u00d7 k" in texts and "k k = \u22121" in texts and "belt trick: k\u00b2 = (\u2212k)\u00b2" in texts
    for suffix in (".vtt", ".srt"):  # each on screen long enough to read, by the reading test's own parser
        assert too_short(captions.subtitle_file(out, suffix).read_text(encoding="utf-8")) == []


def test_a_teachers_long_captions_stay_long_enough_to_read_in_the_movies_subtitles(tmp_path):
    """A caption written before a move (59 characters) and one for the state it reaches, in a
    movie's subtitle files, read back: each on screen for its characters / 15 seconds."""
    out = tmp_path / "lesson.mp4"
    program = (
        '"a caption written before a move: 59 characters, long enough" i ="the tag reads i, held until it is read"'
    )
    assert render_movie.main(["--program", program, "--resolution", "64x36", "--fps", "2", "--out", str(out)]) == 0
    text = captions.subtitle_file(out, ".vtt").read_text(encoding="utf-8")
    shown = {" ".join(lines): (end - start) / 1000 for start, end, lines in read_subtitles(text)}
    assert shown["a caption written before a move: 59 characters, long enough"] >= 59 / 15
    assert too_short(text) == [] and too_short(captions.subtitle_file(out, ".srt").read_text(encoding="utf-8")) == []


def test_the_readouts_digits_are_18_pixels_tall_at_1280x720():
    scene, _, animated = built("ijk")
    scene.render.resolution_x, scene.render.resolution_y = 1280, 720
    display = next(obj for obj in scene.objects if obj.get("qd_belt") is not None)
    (matrix, vertices), *_ = placed(display, "1")
    heights = [world_to_camera_view(scene, scene.camera, matrix @ vertex).y for vertex in vertices]
    assert (max(heights) - min(heights)) * 720 >= 18  # a digit is as tall as a capital in DejaVu Sans


def placed(text_object, character):
    """(world matrix, glyph vertices) of each instance of ``character`` on a glyph text."""
    found = []
    for instance in bpy.context.evaluated_depsgraph_get().object_instances:
        if (
            instance.is_instance
            and instance.parent
            and instance.parent.original == text_object
            and glyphs.character_of(instance.object.original.name)[0] == character
        ):
            found.append((instance.matrix_world.copy(), [v.co.copy() for v in instance.object.data.vertices]))
    return found


@pytest.mark.parametrize(
    "engine, size, samples", [("workbench", (640, 360), 2), ("workbench", (1280, 720), 2), ("cycles", (640, 360), 16)]
)
def test_plus_and_minus_keep_their_bars(tmp_path, engine, size, samples):
    """The readout's + and − (its first line's, full size) render as bars at least half a stroke
    dark across most of their width, at each engine's default anti-aliasing (Workbench's FXAA,
    Cycles' preview samples)."""
    out = tmp_path / "readout.png"
    width, height = size
    arguments = [
        "--program",
        "k k",
        "--engine",
        engine,
        "--resolution",
        f"{width}x{height}",
        "--samples",
        str(samples),
        "--still-frame",
        "end",
        "--out",
        str(out),
    ]
    assert render_movie.main(arguments) == 0
    image = read_png(out)[::-1, :, :3].mean(axis=2)  # rows from the top
    scene, _, _ = built("k k")
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.frame_set(scene.frame_end)
    display = next(obj for obj in scene.objects if obj.get("qd_belt") is not None)
    background = np.median(image)
    for character in ("+", "\u2212"):
        found = placed(display, character)
        largest = max(matrix.to_scale().x for matrix, _ in found)
        for matrix, vertices in [(m, v) for m, v in found if m.to_scale().x > 0.99 * largest]:
            corners = np.array([world_to_camera_view(scene, scene.camera, matrix @ v)[:2] for v in vertices])
            left, right = (int(math.floor(corners[:, 0].min() * width)), int(math.ceil(corners[:, 0].max() * width)))
            top, bottom = (
                int(math.floor((1 - corners[:, 1].max()) * height)),
                int(math.ceil((1 - corners[:, 1].min()) * height)),
            )
            box = image[top : bottom + 1, left : right + 1]
            row = box[np.argmin(box.mean(axis=1))]  # the darkest row: the bar
            dark = row < background - 0.5 * (background - box.min())
            assert dark.mean() >= 0.6, (character, row)


def test_a_long_caption_is_burnt_in_on_two_lines_inside_the_margins():
    """A 90-character caption at 640x360 (it filled the frame's width and was clipped): two lines,
    every glyph inside the 5% margins, measured on the camera's view of the evaluated glyphs."""
    text = "multiplying by k turns the tag a half turn about the belt; the twist tells k from minus k"
    scene, _, animated = built(f'"{text}" i')
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    (caption,) = [obj for obj in scene.objects if obj.get("qd_caption") == text]
    (cue,) = [cue for cue in animated.cues if cue.text == text]
    scene.frame_set(1 + round((cue.start + cue.end) / 2 * FPS / 1000))
    xs, baselines = [], set()
    for instance in bpy.context.evaluated_depsgraph_get().object_instances:
        if instance.is_instance and instance.parent and instance.parent.original == caption:
            corners = [
                world_to_camera_view(scene, scene.camera, instance.matrix_world @ v.co)
                for v in instance.object.data.vertices
            ]
            xs += [corner.x for corner in corners]
            baselines.add(round(instance.matrix_world.translation.z, 4))
    assert len(xs) > 0 and 0.05 <= min(xs) and max(xs) <= 0.95
    assert len(baselines) == 2


def test_held_frames_keep_fxaa_and_frames_in_motion_render_without(tmp_path):
    """Under Workbench's FXAA (the default), a held frame of a movie's frames is the FXAA still
    of that frame, and a frame in motion the still rendered with anti-aliasing off."""
    common = ["--program", "i", "--resolution", "96x54", "--fps", "4"]
    assert render_movie.main([*common, "--out", str(tmp_path / "frames")]) == 0
    images = [read_png(path) for path in sorted((tmp_path / "frames").glob("frame_*.png"))]
    apart = [not np.array_equal(a, b) for a, b in zip(images, images[1:])]
    moving = next(n for n in range(1, len(apart)) if apart[n - 1] and apart[n]) + 1  # unlike both neighbours
    held = len(images)  # the end, held
    for frame, samples in ((moving, "1"), (held, "2"), (moving, "2")):
        out = tmp_path / f"still_{frame}_{samples}.png"
        arguments = [*common, "--samples", samples, "--still-frame", str(frame), "--out", str(out)]
        assert render_movie.main(arguments) == 0
    frame_of = {frame: images[frame - 1] for frame in (moving, held)}
    assert_same_render(frame_of[held], read_png(tmp_path / f"still_{held}_2.png"))
    assert_same_render(frame_of[moving], read_png(tmp_path / f"still_{moving}_1.png"))
    assert not np.array_equal(frame_of[moving], read_png(tmp_path / f"still_{moving}_2.png"))
