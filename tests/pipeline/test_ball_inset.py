"""--rotation-ball and the ball preset: the rotation ball inset, measured in renders as a teacher
would judge it. At 1280x720 (Workbench) the ball is 240 px across and round, its labels and its
count 18 px tall, the path 4 px wide, the marker 16 px and the jump dots 10 px; the marker is
drawn where the core's ball point of the tag's keyed rotations projects, the jump dots
where its exit and entry do, both only once the jump is passed; path, dots, marker and outline
stand out 3:1 from what is behind them and the text 4.5:1; the count follows the jumps; Cycles
and EEVEE draw the marker and the dots in the same places; a baked file renders the same
without the add-on; a preset with no demonstrator is refused."""

import bpy
import numpy as np
import pytest

from qd_addon.blender import animation
from qd_addon.core import rotation_ball
from qd_addon.kinds import ball_display
from qd_addon.pipeline import ball_inset, holds, scene
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.contrast import covered_contrasts
from tests.pipeline.conftest import read_png
from tests.pipeline.test_framing import boxes_at, camera_transform, framing_faults, sampled_frames
from tests.pipeline.test_look import INK, TALL, rows_spanned
from tests.pipeline.test_render_movie import TINY, render_without_addon

SIZE = (1280, 720)


def parts(built):
    """The inset's objects by kind: the ball's root, its path, its marker, its outline, its labels and counts."""
    objects = [obj for obj in built.objects if str(obj.get("qd_inset", "")).endswith("Rotation Ball")]
    ball = next(obj for obj in objects if obj.qd.role == ball_display.ROLE)
    path, marker = ball_display.parts(ball)
    texts = [obj for obj in objects if obj.name.startswith(("QD Ball Label", "QD Ball Count"))]
    outline = next(obj for obj in objects if obj.name.startswith("QD Ball Outline"))
    return ball, path, marker, outline, texts


def pixels_of(built, world_points):
    """(column, row from the top) in the rendered frame of world points (n, 3)."""
    clip = np.c_[world_points, np.ones(len(world_points))] @ camera_transform(built).T
    xy = 0.5 * (clip[:, :2] / clip[:, 3:] + 1)
    width, height = built.render.resolution_x, built.render.resolution_y
    return np.stack([xy[:, 0] * width, (1 - xy[:, 1]) * height], axis=1)


def keyed_rotations(belt, last):
    """The tag's quaternions q as the belt's F-curves key them (``qd.q``, read by Blender's own
    evaluation of each curve), frames 1 to ``last``."""
    curves = animation.state_fcurves(belt)
    return np.array([[curves["qd.q", n].evaluate(frame) for n in range(4)] for frame in range(1, last + 1)])


def expected(built, ball, belt, frame):
    """The core's ball of the tag's keyed rotations up to ``frame``: (the marker's pixel, the
    pixels of the jumps' exits and entries, how many jumps); the scene set to ``frame``."""
    bpy.context.scene.frame_set(frame)
    found = rotation_ball.path(keyed_rotations(belt, frame))
    to_world = np.array(ball.matrix_world)
    scale = ball_display.RADIUS / np.pi

    def world(points):
        return points * scale @ to_world[:3, :3].T + to_world[:3, 3]

    dots = np.concatenate([found.exits, -found.exits]) if len(found.exits) else np.zeros((0, 3))
    return pixels_of(built, world(found.points[-1:]))[0], pixels_of(built, world(dots)), len(found.crossings)


def render(built, path):
    built.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)[::-1, :, :3]  # rows from the top


def blobs(mask):
    """The 8-connected patches of ``mask``: [(pixel count, centroid (column, row))], largest first."""
    seen, found = np.zeros_like(mask), []
    for start in zip(*np.nonzero(mask)):
        if seen[start]:
            continue
        seen[start], stack, members = True, [start], []
        while stack:  # each pixel enters once: bounded by the mask's size
            y, x = stack.pop()
            members.append((x, y))
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    near = (y + dy, x + dx)
                    if 0 <= near[0] < mask.shape[0] and 0 <= near[1] < mask.shape[1] and mask[near] and not seen[near]:
                        seen[near] = True
                        stack.append(near)
        found.append((len(members), np.mean(members, axis=0)))
    return sorted(found, key=lambda blob: -blob[0])


def orange(image, region):
    """The pixels of the jump dots' orange within ``region`` (a boolean mask): red over green over
    blue, apart from the i axis's red (green as low as blue) and the path's magenta (blue over
    green), lit or seen through the ball's shell."""
    red, green, blue = np.moveaxis(image, -1, 0)
    return (red - green > 0.15) & (green - blue > 0.12) & (red > 0.4) & region


def ball_region(built, outline, shape, pad=4):
    """A mask of the outline's box in the frame, ``pad`` pixels wider."""
    matrix = np.array(outline.matrix_world)
    corners = pixels_of(
        built, np.array([tuple(v.co) for v in outline.data.vertices]) @ matrix[:3, :3].T + matrix[:3, 3]
    )
    (x0, y0), (x1, y1) = corners.min(axis=0) - pad, corners.max(axis=0) + pad
    mask = np.zeros(shape, dtype=bool)
    mask[int(y0) : int(y1) + 1, int(x0) : int(x1) + 1] = True
    return mask, corners


@pytest.fixture(scope="module")
def ball_frames(tmp_path_factory):
    """The ball preset at 1280x720 in Workbench: a frame held at q = k (before the first jump) and one
    held at q = -1 (after it), rendered as it is (q = -1 only) and again without, in turn, its
    texts, its marker, its path and its outline (at q = k the first two); with what the core
    expects of each."""
    folder = tmp_path_factory.mktemp("ball")
    built, _, animated = scene.build_scene(scene.SceneOptions(program="ball", resolution=SIZE, samples=2))
    belt = animated.belts[0]
    segments = [s for s in animated.schedule.segments if getattr(s.move, "axis", None) == "k"]
    held = {name: 1 + (s.still + s.end) // 2 for name, s in zip(("k", "minus one"), segments[:2])}
    found = {}
    ball, path, marker, outline, texts = parts(built)
    for name, frame in held.items():
        found[name] = expected(built, ball, belt, frame)
        jumps = found[name][2]
        shown = {text: text.get("qd_ball_jumps", jumps) == jumps for text in texts}  # the count of the core's jumps
        for text in texts:
            text.animation_data_clear()  # else a render's frame change keys them back into view
        images = [render(built, folder / f"{name}.png")] if name == "minus one" else [None]
        for step, hidden in enumerate((texts, [marker], [path], [outline])[: 4 if name == "minus one" else 2]):
            for obj in hidden:
                obj.hide_render = True
            images.append(render(built, folder / f"{name}-{step}.png"))
        for obj in (marker, path, outline):
            obj.hide_render = False
        for text, visible in shown.items():
            text.hide_render = text.hide_viewport = not visible
        found[name] += (images, frame)
    return built, (ball, path, marker, outline, texts), found


def test_at_1280x720_the_ball_is_240_px_round_and_its_strokes_wide_enough(ball_frames):
    built, (ball, _, _, outline, _), _ = ball_frames
    _, corners = ball_region(built, outline, (720, 1280), pad=0)
    width, height = np.ptp(corners, axis=0)
    assert min(width, height) >= 240 and abs(width / height - 1) < 0.06, (width, height)
    pixel = height / (2 * ball_display.RADIUS)  # pixels a ball unit, near enough
    assert 2 * ball_display.PATH_RADIUS * pixel >= 4
    assert 2 * ball_display.MARKER_RADIUS * pixel >= 16 and 2 * ball_display.JUMP_RADIUS * pixel >= 10


def test_the_marker_is_where_the_cores_point_projects_and_the_dots_only_after_the_jump(ball_frames):
    built, (_, _, _, outline, _), found = ball_frames
    for name, (marker_at, dots_at, jumps, images, _) in found.items():
        full, without_marker = images[1], images[2]  # texts hidden in both
        region, _ = ball_region(built, outline, full.shape[:2])
        marker = (np.abs(full - without_marker).max(axis=-1) > INK / 2) & region  # dark on the path too
        ((area, centre), *_) = blobs(marker)
        assert np.linalg.norm(centre - marker_at) <= 2.0, (name, centre, marker_at)
        assert 2 * np.sqrt(area / np.pi) >= 14, (name, area)  # the visible disc, the dots' edges aside
        dots = blobs(orange(images[1], region))
        assert jumps == (0 if name == "k" else 1)
        assert len([blob for blob in dots if blob[0] >= 20]) == 2 * jumps, (name, [b[0] for b in dots])
        for (area, centre), expected_at in zip(
            sorted(dots[: 2 * jumps], key=lambda b: b[1][0]), sorted(dots_at.tolist())
        ):
            assert np.linalg.norm(centre - expected_at) <= 2.0 and 2 * np.sqrt(area / np.pi) >= 8, (name, centre)


def test_labels_and_count_are_18_px_tall(ball_frames):
    built, (_, _, _, _, texts), found = ball_frames
    images = found["minus one"][3]
    ink = np.abs(images[0] - images[1]).max(axis=-1) > INK
    heights = {}
    for text in texts:
        if text.hide_render:  # the counts not shown at the frame
            continue
        corners = []
        for instance in bpy.context.evaluated_depsgraph_get().object_instances:
            if instance.is_instance and instance.parent and instance.parent.original == text:
                matrix = np.array(instance.matrix_world)
                corners += (np.array(instance.object.bound_box) @ matrix[:3, :3].T + matrix[:3, 3]).tolist()
        (x0, y0), (x1, y1) = (
            pixels_of(built, np.array(corners)).min(axis=0) - 2,
            pixels_of(built, np.array(corners)).max(axis=0) + 2,
        )
        heights[text.name] = rows_spanned(ink[int(y0) : int(y1) + 1, int(x0) : int(x1) + 1])
    assert sorted(heights) == ["QD Ball Count 1", "QD Ball Label i", "QD Ball Label j", "QD Ball Label k"]
    assert min(heights.values()) >= TALL, heights


def test_path_dots_marker_and_outline_stand_out_3_to_1_and_the_text_4_5_to_1(ball_frames):
    built, (_, path, marker, outline, texts), found = ball_frames
    images = found["minus one"][3]
    region, _ = ball_region(built, outline, images[0].shape[:2], pad=60)
    dots = orange(images[2], region)
    ratios = {}
    for name, (before, after), mask in (
        ("text", (0, 1), region),
        ("marker", (1, 2), region),
        ("path", (2, 3), region & ~dots),
        ("dots", (2, 3), dots),
        ("outline", (3, 4), region),
    ):
        ratios[name] = covered_contrasts(images[before], images[after], mask)
        assert ratios[name].size > 60, (name, ratios[name].size)
    assert np.percentile(ratios["text"], 90) >= 4.5, np.percentile(ratios["text"], 90)
    for name in ("marker", "path", "dots", "outline"):
        assert np.median(ratios[name]) >= 3.0, (name, np.median(ratios[name]))


def test_the_count_follows_the_jumps_of_the_tags_keyed_rotations():
    built, _, animated = scene.build_scene(scene.SceneOptions(program="ball", resolution=(64, 36)))
    found = rotation_ball.path(keyed_rotations(animated.belts[0], built.frame_end))
    jumps = np.cumsum(np.isin(np.arange(built.frame_end), found.crossings))
    counts = {obj["qd_ball_jumps"]: obj for obj in built.objects if "qd_ball_jumps" in obj}
    assert sorted(counts) == [0, 1, 2]
    for frame in range(1, built.frame_end + 1, 3):
        built.frame_set(frame)
        shown = [count for count, obj in counts.items() if not obj.hide_render]
        assert shown == [jumps[frame - 1]], frame


@pytest.mark.parametrize("engine, size, samples", [("cycles", (640, 360), 4), ("eevee", (320, 180), 1)])
def test_cycles_and_eevee_draw_the_marker_and_the_dots_where_the_core_says(tmp_path, engine, size, samples):
    built, _, animated = scene.build_scene(
        scene.SceneOptions(program="ball", engine=engine, resolution=size, samples=samples)
    )
    segment = [s for s in animated.schedule.segments if getattr(s.move, "axis", None) == "k"][1]
    frame = 1 + (segment.still + segment.end) // 2  # q = -1, after the first jump
    ball, _, marker, outline, _ = parts(built)
    marker_at, dots_at, jumps = expected(built, ball, animated.belts[0], frame)
    full = render(built, tmp_path / "full.png")
    marker.hide_render = True
    without = render(built, tmp_path / "without.png")
    region, _ = ball_region(built, outline, full.shape[:2])
    ((_, centre), *_) = blobs((np.abs(full - without).max(axis=-1) > INK / 2) & region)
    scale = size[1] / 720
    assert np.linalg.norm(centre - marker_at) <= 2.0, (centre, marker_at)
    dots = [blob for blob in blobs(orange(full, region)) if blob[0] >= 20 * scale**2]
    assert jumps == 1 and len(dots) == 2, [b[0] for b in blobs(orange(full, region))]
    for (_, centre), expected_at in zip(sorted(dots, key=lambda b: b[1][0]), sorted(dots_at.tolist())):
        assert np.linalg.norm(centre - expected_at) <= max(2.0, 4 * scale), (centre, expected_at)


def test_the_baked_ball_renders_the_same_without_the_add_on(tmp_path):
    blend = tmp_path / "ball.blend"
    frames = "380:380"  # the path on its way back after the jump, the count at 1
    assert (
        render_movie.main(
            [*TINY, "--program", "ball", "--frames", frames, "--out", str(tmp_path / "f"), "--save-blend", str(blend)]
        )
        == 0
    )
    render_without_addon(blend, (380,), tmp_path)
    np.testing.assert_allclose(
        read_png(tmp_path / "farm_380.png"), read_png(tmp_path / "f" / "frame_0380.png"), atol=2 / 255
    )


def test_the_flag_draws_the_ball_for_a_program_and_a_preset_without_a_demonstrator_is_refused(tmp_path, capsys):
    args = render_movie.parse_arguments(["--program", "i j", "--rotation-ball", "--out", str(tmp_path / "x.png")])
    built, _, animated = scene.build_scene(render_movie.scene_options(args))
    ball, *_ = parts(built)
    assert ball.qd.ball_source == animated.belts[0] and ball.parent == built.camera
    built, _, _ = scene.build_scene(scene.SceneOptions(program="i j", resolution=(64, 36)))
    assert not [obj for obj in built.objects if "qd_inset" in obj and str(obj["qd_inset"]).endswith("Rotation Ball")]
    out = tmp_path / "dirac.png"
    assert render_movie.main([*TINY, "--program", "belt-trick", "--rotation-ball", "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--rotation-ball: the belt-trick preset shows no demonstrator" in error[0]
    assert not out.exists() and not list(tmp_path.glob(".qd-*"))
    assert render_movie.main([*TINY, "--program", "fig2", "--rotation-ball", "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "fig2 preset shows 3 demonstrators side by side" in error[0] and not out.exists()


def test_the_ball_rides_with_the_orbiting_camera():
    built, _, _ = scene.build_scene(scene.SceneOptions(program="ball", camera="orbit", resolution=(64, 36)))
    ball, *_ = parts(built)
    places = []
    for frame in (1, built.frame_end):
        built.frame_set(frame)
        places.append(np.array(built.camera.matrix_world.inverted() @ ball.matrix_world.translation))
    assert built.camera.animation_data is not None
    np.testing.assert_allclose(places[0], places[1], atol=1e-6)
    assert places[0][2] == pytest.approx(-ball_inset.DISTANCE)


def evaluated_ball(built):
    """What the ball draws at this frame: its path's evaluated vertices and its marker's place."""
    _, path, marker, _, _ = parts(built)
    mesh = path.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    vertices = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", vertices)
    return vertices.tobytes() + np.array(marker.matrix_world, dtype=np.float32).tobytes()


def test_the_ball_changes_only_on_frames_found_distinct_so_a_hold_renders_once():
    """The movie renders a frame the F-curves call a hold once (``holds.distinct_frames``); the
    ball, revealed by the scene's frame rather than by a keyed value, must then not change on it."""
    built, _, _ = scene.build_scene(scene.SceneOptions(program="ball", resolution=(64, 36), fps=6))
    frames = list(range(built.frame_start, built.frame_end + 1))
    drawn = []
    for frame in frames:
        built.frame_set(frame)
        drawn.append(evaluated_ball(built))
    changed = [n > 0 and drawn[n] != drawn[n - 1] for n in range(len(frames))]
    distinct = holds.distinct_frames(built, frames)
    assert sum(changed) > 10 and not [f for f, c, d in zip(frames, changed, distinct) if c and not d]


@pytest.mark.parametrize("program", ["default", "plate", "tetrahedron", "octahedron", "i -j k"])
def test_with_the_flag_a_preset_makes_room_for_the_ball(program):
    """--rotation-ball on a preset fitted without it: its look moved aside (``ball_inset.beside``,
    a preset's own ``ball_room`` where it needs more), at every 4th frame nothing near the edge
    and no overlay over an object or another (``test_framing``), the ball included."""
    built, _, _ = scene.build_scene(scene.SceneOptions(program=program, rotation_ball=True))
    faults = framing_faults(built, boxes_at(built, sampled_frames(built)))
    assert not faults, f"{len(faults)} faults, the first: {faults[:4]}"
