"""The geometry driver: belts follow the keyframed state in the depsgraph, renders and files."""

import math
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.blender import assets, lookup
from qd_addon.core import belt as core_belt
from qd_addon.core import quat
from qd_addon.kinds import demonstrator_rig
from tests.addon.helpers import evaluated_vertices, glyph, label_vertices, paced_states, ribbon

REPO = Path(__file__).resolve().parents[2]


def test_add_builds_the_demonstrator_in_the_1_state(belt):
    assert belt.qd.role == "BELT"
    root = belt.parent
    assert root.qd.role == "ROOT" and root.parent is None
    assert len(belt.data.vertices) == 4 * belt.qd.samples
    assert [m.name for m in belt.data.materials] == ["QD Belt Front", "QD Belt Back", "QD Dark"]
    assert belt.data.materials[0].diffuse_color[:] != belt.data.materials[1].diffuse_color[:]
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [0, 0, 0]), atol=1e-6)
    tag = lookup.tag_of(belt)
    assert tag.parent == belt and tag.type == "MESH" and not tag.children  # plate and labels: one object
    assert sorted(group.name for group in tag.vertex_groups) == ["1", "i", "j", "k"]
    assert [m.name for m in tag.data.materials] == ["QD Tag", "QD Tag Label"]
    # The root is the stand: the clamp and the i, j, k axes, each label in its arrow's colour.
    assert root.type == "MESH" and [child.name for child in root.children] == ["QD Belt"]
    assert [m.name for m in root.data.materials] == ["QD Dark", "QD Axis i", "QD Axis j", "QD Axis k"]
    colours = {tuple(round(c, 2) for c in m.diffuse_color) for m in root.data.materials[1:]}
    assert len(colours) == 3  # red, green and blue
    assert bpy.context.scene.render.use_lock_interface


def test_the_axes_can_be_hidden_and_the_stand_follows_the_belts_width(belt):
    root = belt.parent
    clamp_only = 8  # the clamp is a box
    assert len(root.data.vertices) > clamp_only
    belt.qd.show_axes = False
    assert len(root.data.vertices) == clamp_only and [m.name for m in root.data.materials] == ["QD Dark"]
    corners = np.array([tuple(v.co) for v in root.data.vertices])
    np.testing.assert_allclose(np.ptp(corners[:, 0]), 3 * belt.qd.half_width, rtol=1e-6)  # 1.5 rho each side
    belt.qd.half_width *= 2
    corners = np.array([tuple(v.co) for v in root.data.vertices])
    np.testing.assert_allclose(np.ptp(corners[:, 0]), 3 * belt.qd.half_width, rtol=1e-6)
    belt.qd.show_axes = True
    assert len(root.data.vertices) > clamp_only
    assert not [mesh.name for mesh in bpy.data.meshes if mesh.users == 0]  # old stands are removed


@pytest.mark.parametrize("program", ["i j -k", "k k k", "i i"])
def test_evaluated_belt_equals_the_core_belt_at_every_keyed_frame(belt, program):
    states = paced_states(program)
    assert bpy.ops.qd.run_program(program=program) == {"FINISHED"}
    scene = bpy.context.scene
    assert scene.frame_current == 1 + len(states) - 1
    for frame in (1, 2, 17, len(states) // 2, len(states)):
        scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, states[frame - 1].w), atol=2e-6)


def test_the_evaluated_belts_bounds_follow_its_vertices(belt):
    """The viewport culls by the bounds: a curled belt must not keep the straight belt's box.
    The reference is Blender's own evaluated mesh."""
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    scene = bpy.context.scene
    for frame in (1, 60, 120, scene.frame_current):
        scene.frame_set(frame)
        evaluated = belt.evaluated_get(bpy.context.evaluated_depsgraph_get())
        corners = np.array([tuple(corner) for corner in evaluated.bound_box])
        vertices = evaluated_vertices(belt)
        np.testing.assert_allclose(corners.min(axis=0), vertices.min(axis=0), atol=1e-6)
        np.testing.assert_allclose(corners.max(axis=0), vertices.max(axis=0), atol=1e-6)


def paper_matrix(obj):
    """An object's world matrix in the paper's coordinates (the root's frame)."""
    root = obj
    while root.parent is not None:
        root = root.parent
    return np.array(root.matrix_world.inverted() @ obj.matrix_world)


def test_tag_sits_at_the_free_end_turned_by_q(belt):
    bpy.ops.qd.run_program(program="i j")
    tag = lookup.tag_of(belt)
    for frame in (1, 40, 100, bpy.context.scene.frame_current):
        bpy.context.scene.frame_set(frame)
        w = core_belt.as_belt_state(belt.qd.w)
        matrix = paper_matrix(tag)
        np.testing.assert_allclose(matrix[:3, 3], core_belt.spine(w, 2)[-1], atol=1e-5)
        np.testing.assert_allclose(matrix[:3, :3], quat.to_matrix(quat.exp(w)), atol=1e-5)


@pytest.mark.parametrize("program, label", [("", "1"), ("i", "i"), ("j", "j"), ("k", "k")])
def test_the_label_of_each_state_reads_upright(belt, program, label):
    """Section 2.2: seen from the positive j-k quadrant, the tag reads the state's name."""
    if program:
        bpy.ops.qd.run_program(program=program)
    tag = lookup.tag_of(belt)
    to_paper = paper_matrix(tag) @ np.linalg.inv(np.array(tag.matrix_world))
    placed = label_vertices(tag, label) @ to_paper[:3, :3].T
    letter = glyph(
        label,
        size=demonstrator_rig.LABEL_SIZE * belt.qd.half_width,
        font=assets.path(demonstrator_rig.LABEL_FONT),
        underline=(demonstrator_rig.UNDERLINE_POSITION, demonstrator_rig.UNDERLINE_HEIGHT),
    )
    # Reads left to right along i, its top away from the viewer (-k): the letter as Blender
    # draws it, its x turned onto i and its y onto -k, so that it faces up (+j).
    upright = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]).T
    np.testing.assert_allclose(placed - placed.mean(axis=0), (letter - letter.mean(axis=0)) @ upright.T, atol=1e-5)
    group = tag.vertex_groups[label].index
    normals = [
        tuple(p.normal)
        for p in tag.data.polygons
        if all(group in [g.group for g in tag.data.vertices[v].groups] for v in p.vertices)
    ]
    np.testing.assert_allclose(
        np.array(normals) @ paper_matrix(tag)[:3, :3].T, [[0, 1, 0]] * len(normals), atol=1e-4
    )  # the glyphs' tiny triangles, in single precision


def note_of_a_render(scene, tmp_path):
    render_frame(scene, "BLENDER_WORKBENCH", tmp_path / "note", scene.frame_current, animation=False)
    return scene.render.stamp_note_text


def test_readout_is_the_render_stamps_note(belt, tmp_path):
    scene = bpy.context.scene
    add_camera(scene)
    render = scene.render
    assert render.use_stamp and render.use_stamp_note and not render.use_stamp_date and not render.use_stamp_frame
    assert note_of_a_render(scene, tmp_path) == "q = 1.000 + 0.000i + 0.000j + 0.000k e^{0u}, any axis u"
    bpy.ops.qd.run_program(program="i j")
    assert note_of_a_render(scene, tmp_path) == "q = 0.000 + 0.000i + 0.000j + 1.000k e^{(\u03c0/2)k}"
    scene.frame_set(20)  # part way into the multiplication by i: q = e^{w}, w along i
    half_angle = paced_states("i j")[19].w[0]
    assert 0.1 < half_angle < 1.4
    assert note_of_a_render(scene, tmp_path) == (
        f"q = {math.cos(half_angle):.3f} + {math.sin(half_angle):.3f}i + 0.000j + 0.000k e^{{{half_angle:.3f}i}}"
    )
    belt.qd.readout_angles = "degrees"
    assert note_of_a_render(scene, tmp_path).startswith(
        f"q = {math.cos(half_angle):.3f} + {math.sin(half_angle):.3f}i + 0.000j + 0.000k "
        f"e^{{({math.degrees(2 * half_angle):.1f}\u00b0/2)(1.000i"
    )
    belt.qd.show_readout = False
    assert note_of_a_render(scene, tmp_path) == ""


def test_an_animation_render_stamps_each_frame_and_the_viewport_pays_nothing(belt, tmp_path):
    scene = bpy.context.scene
    add_camera(scene)
    bpy.ops.qd.run_program(program="k")
    scene.render.stamp_note_text = "untouched"
    scene.frame_set(30)
    assert scene.render.stamp_note_text == "untouched"  # no scene update per frame outside renders
    render_frame(scene, "BLENDER_WORKBENCH", tmp_path / "anim", 20, animation=True)
    half_angle = paced_states("k")[19].w[2]
    assert 0.1 < half_angle < math.pi / 2
    assert scene.render.stamp_note_text.startswith(f"q = {math.cos(half_angle):.3f} + 0.000i")


def test_stamp_lists_every_demonstrator(belt, tmp_path):
    bpy.ops.qd.add_demonstrator()
    bpy.ops.qd.multiply(axis="k")
    add_camera(bpy.context.scene)
    notes = note_of_a_render(bpy.context.scene, tmp_path).split("   |   ")
    assert sorted(note[:38] for note in notes) == [
        "q = 0.000 + 0.000i + 0.000j + 1.000k e",
        "q = 1.000 + 0.000i + 0.000j + 0.000k e",
    ]


def test_stamp_is_burnt_into_renders(belt, tmp_path):
    """The note shows in the rendered image: with and without it, the images differ in one band."""
    scene = bpy.context.scene
    add_camera(scene)
    with_note = render_frame(scene, "BLENDER_WORKBENCH", tmp_path / "note", 1, False, resolution=(640, 360))
    scene.render.use_stamp = False
    without = render_frame(scene, "BLENDER_WORKBENCH", tmp_path / "plain", 1, False, resolution=(640, 360))
    difference = np.abs(with_note - without).max(axis=2)
    rows = np.flatnonzero(difference.max(axis=1) > 0.2)
    assert rows.size and rows.max() - rows.min() < with_note.shape[0] // 4


def test_several_demonstrators_and_several_scenes(belt):
    scene = bpy.context.scene
    bpy.ops.qd.run_program(program="i")
    second = bpy.data.scenes.new("Second")
    with bpy.context.temp_override(scene=second, collection=second.collection):
        bpy.ops.qd.add_demonstrator()
    other = next(o for o in second.objects if o.qd.role == "BELT")
    third_state = paced_states("k")
    with bpy.context.temp_override(scene=second, active_object=other, collection=second.collection):
        second.frame_set(1)
        bpy.ops.qd.run_program(program="k")
    states = paced_states("i")
    for frame in (10, 30):
        scene.frame_set(frame)
        second.frame_set(frame + 5)
        np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, states[frame - 1].w), atol=2e-6)
        np.testing.assert_allclose(
            np.array(other.evaluated_get(second.view_layers[0].depsgraph).data.vertices[7].co),
            ribbon(other.qd, third_state[frame + 4].w)[7],
            atol=2e-6,
        )


def test_editing_the_state_moves_the_belt_and_keeps_q_the_exponential(belt):
    belt.qd.w = (0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(belt.qd.q, [0, 0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [0, 0, math.pi / 2]), atol=2e-6)
    belt.qd.q = (0.0, 2.0, 0.0, 0.0)  # not unit: normalized, the shortest belt taken
    np.testing.assert_allclose(belt.qd.w, [math.pi / 2, 0, 0], atol=1e-7)
    belt.qd.w = (0.0, 0.0, 4.0)  # more than a full twist: the shortest belt to the same tag
    np.testing.assert_allclose(belt.qd.w, [0, 0, 4.0 - 2 * math.pi], atol=1e-6)
    belt.qd.samples = 32
    assert len(belt.data.vertices) == 128


def render_frame(scene, engine, path, frame, animation, resolution=(64, 36)):
    """Render a frame (as an animation of one frame, or a still); its pixels (height, width, 4)."""
    scene.render.engine = engine
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    if engine == "CYCLES":
        scene.cycles.samples = 1
        scene.cycles.use_denoising = False
        scene.cycles.seed = 1
    if animation:
        scene.frame_start = scene.frame_end = frame
        scene.render.filepath = str(path) + "_"
        bpy.ops.render.render(animation=True)
        path = Path(f"{path}_{frame:04d}.png")
    else:
        path = Path(f"{path}.png")
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.array(image.pixels[:]).reshape(resolution[1], resolution[0], 4)
    bpy.data.images.remove(image)
    return pixels


def add_camera(scene):
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.6, -2.6, 1.4)
    camera.rotation_euler = (1.1, 0.0, 0.25)
    scene.camera = camera
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 4.0
    scene.collection.objects.link(sun)
    scene.world = bpy.data.worlds.new("World")
    scene.world.color = (0.6, 0.6, 0.6)


@pytest.mark.parametrize("engine", ["BLENDER_WORKBENCH", "CYCLES"])
def test_a_render_sees_the_frame_it_renders(belt, tmp_path, engine):
    """An animation render of frame 60 (playhead elsewhere) equals a still of that state."""
    scene = bpy.context.scene
    add_camera(scene)
    bpy.ops.qd.run_program(program="i j")
    scene.frame_set(1)
    animated = render_frame(scene, engine, tmp_path / "animated", 60, animation=True)
    state = paced_states("i j")[59]
    belt.animation_data_clear()
    belt.qd.w = state.w
    scene.frame_set(1)
    still = render_frame(scene, engine, tmp_path / "still", 1, animation=False)
    belt.qd.w = (0, 0, 0)
    other = render_frame(scene, engine, tmp_path / "other", 1, animation=False)
    assert np.abs(animated - other).max() > 0.1  # the belt moved visibly
    np.testing.assert_allclose(animated, still, atol=1e-3)


def test_the_saved_file_gives_the_same_vertices_in_a_fresh_process(belt, tmp_path):
    bpy.ops.qd.run_program(program="j k")
    path = tmp_path / "saved.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    script = (
        "import sys, bpy, numpy as np; import qd_addon; qd_addon.register();"
        f"bpy.ops.wm.open_mainfile(filepath={str(path)!r}); scene = bpy.context.scene; scene.frame_set(50);"
        "belt = next(o for o in scene.objects if o.qd.role == 'BELT');"
        "co = np.empty(3 * len(belt.data.vertices), np.float32); belt.data.vertices.foreach_get('co', co);"
        f"np.save({str(tmp_path / 'fresh.npy')!r}, co.reshape(-1, 3));"
        "import os; os._exit(0)"  # bpy 4.2 and 4.5 crash or hang at interpreter exit: see qd_addon/pipeline/cli.py
    )
    subprocess.run([sys.executable, "-c", script], cwd=REPO, check=True, capture_output=True)
    bpy.context.scene.frame_set(50)
    np.testing.assert_array_equal(np.load(tmp_path / "fresh.npy"), evaluated_vertices(belt))
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, paced_states("j k")[49].w), atol=2e-6)


def test_a_belt_in_edit_mode_is_left_alone_and_the_others_still_follow(belt, capsys):
    scene = bpy.context.scene
    bpy.ops.qd.multiply(axis="i")
    scene.frame_set(1)
    bpy.ops.qd.add_demonstrator()
    other = bpy.context.active_object
    bpy.ops.qd.multiply(axis="k")
    scene.frame_set(1)
    before = evaluated_vertices(belt)
    bpy.context.view_layer.objects.active = belt
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    belt.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    scene.frame_set(40)
    bpy.ops.object.mode_set(mode="OBJECT")
    assert "could not update" not in capsys.readouterr().out
    np.testing.assert_array_equal(evaluated_vertices(belt), before)  # the edit copy was not written under it
    np.testing.assert_allclose(evaluated_vertices(other), ribbon(other.qd, paced_states("k")[39].w), atol=2e-6)
    scene.frame_set(40)  # back in Object Mode it follows again
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, paced_states("i")[39].w), atol=2e-6)


def test_keying_q_alone_gives_the_shortest_belt(belt):
    belt.qd.q = (1.0, 0.0, 0.0, 0.0)
    belt.keyframe_insert("qd.q", frame=1)
    belt.qd.q = (0.0, 1.0, 0.0, 0.0)
    belt.keyframe_insert("qd.q", frame=20)
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, [math.pi / 2, 0, 0]), atol=2e-6)


def test_changing_the_tag_keeps_the_users_own_children(belt):
    tag = lookup.tag_of(belt)
    mine = bpy.data.objects.new("My Model", None)
    bpy.context.collection.objects.link(mine)
    mine.parent = tag
    belt.qd.tag_shape = "CUBE"
    belt.qd.half_width = 0.1
    assert mine.parent == tag and mine.name in bpy.data.objects
