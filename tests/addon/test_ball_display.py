"""The rotation ball in the viewport: its marker and its path, as Blender evaluates them, against the
core's ball of the paced states and the tag's own evaluated rotation; the toggle, its poll, undo,
keys edited and a saved file."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Vector

from qd_addon.core import rotation_ball
from qd_addon.kinds import ball_display
from tests.addon.helpers import paced_states

SCALE = ball_display.RADIUS / math.pi  # the display's units of a ball point (pi: RADIUS)


def ball_of(scene):
    return next(obj for obj in scene.objects if obj.qd.role == ball_display.ROLE)


def local(ball, world):
    """A world point in the ball's own units, divided back to axis times angle."""
    return np.array(ball.matrix_world.inverted() @ Vector(world)) / SCALE


def rodrigues(p):
    """The rotation matrix of the ball point p = theta n (from nothing of qd's)."""
    theta = float(np.linalg.norm(p))
    if theta == 0.0:
        return np.eye(3)
    x, y, z = p / theta
    cross = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(theta) * cross + (1 - math.cos(theta)) * cross @ cross


def shown(belt, program):
    """The belt keyed with ``program`` from frame 1 and its ball shown; (ball, the core's ball path
    of the paced states, a state a frame from frame 1)."""
    bpy.ops.qd.run_program(program=program)
    assert bpy.ops.qd.rotation_ball() == {"FINISHED"}
    reference = rotation_ball.path([state.q for state in paced_states(program)])
    return ball_of(bpy.context.scene), reference


@pytest.mark.parametrize("program", ["k k k k", "i j -k", "i i j j"])
def test_the_marker_is_the_cores_point_and_turns_as_the_tag_does(belt, program):
    """At every 5th frame the marker stands at the core's ball point of the paced state at that
    frame (to single precision, keys being float32), and that point, read as a rotation
    (Rodrigues' formula), is the tag's rotation in its stand as Blender evaluates it."""
    ball, reference = shown(belt, program)
    _, marker = ball_display.parts(ball)
    scene = bpy.context.scene
    for frame in range(1, scene.frame_end + 1, 5):
        scene.frame_set(frame)
        point = local(ball, marker.matrix_world.translation)
        expected = reference.points[min(frame, len(reference.points)) - 1]
        np.testing.assert_allclose(point, expected, atol=2e-5, err_msg=f"frame {frame}")
        tag = belt.qd.tag.evaluated_get(bpy.context.evaluated_depsgraph_get())
        np.testing.assert_allclose(rodrigues(point), np.array(tag.matrix_basis.to_3x3()), atol=1e-4)


def evaluated_path(ball):
    """The path's evaluated mesh (its modifier applied): vertex positions in ball points, and
    how many faces of each material (the path's tube, the jumps' dots)."""
    path, _ = ball_display.parts(ball)
    evaluated = path.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.data
    vertices = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", vertices)
    index = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("material_index", index)
    faces = {mat.name: int(np.sum(index == n)) for n, mat in enumerate(mesh.materials) if mat is not None}
    return vertices.reshape(-1, 3).astype(float) / SCALE, faces


def distance_to_segments(points, polyline):
    """Each point's distance to the nearest segment of ``polyline`` (k, 3)."""
    if len(polyline) == 1:
        return np.linalg.norm(points - polyline[0], axis=1)
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(
        np.einsum("pkj,kj->pk", points[:, None] - a, ab) / np.maximum(np.einsum("kj,kj->k", ab, ab), 1e-30), 0, 1
    )
    nearest = a + t[..., None] * ab
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def test_the_path_so_far_is_the_cores_path_up_to_the_frame_its_jumps_dotted(belt):
    """k k k k: at frames before, at and after each jump, every evaluated vertex lies within the
    tube's radius of the core's pieces of the path up to that frame, or on a dot at one of its
    exits or entries; the tube reaches the marker; the dots (faces in the jump's material) are
    two a jump passed, none before."""
    ball, _ = shown(belt, "k k k k")
    _, marker = ball_display.parts(ball)
    scene = bpy.context.scene
    states = [state.q for state in paced_states("k k k k")]
    crossings = rotation_ball.path(states).crossings + 1  # scene frames
    assert len(crossings) == 2
    tube, dot = ball_display.PATH_RADIUS / SCALE + 1e-5, ball_display.JUMP_RADIUS / SCALE + 1e-5
    per_dot = set()
    for frame in (2, crossings[0] - 1, crossings[0], crossings[0] + 7, crossings[1] + 1, scene.frame_end):
        scene.frame_set(frame)
        so_far = rotation_ball.path(states[:frame])
        vertices, faces = evaluated_path(ball)
        passed = int(np.sum(crossings <= frame))
        assert passed == len(so_far.crossings)
        jump_faces = faces.get("QD Ball Jump", 0)
        if passed:
            per_dot.add(jump_faces / (2 * passed))
        else:
            assert jump_faces == 0, (frame, faces)
        nearest = np.min([distance_to_segments(vertices, piece) for piece in so_far.pieces()], axis=0)
        on_tube = nearest <= tube
        if passed:
            dots = np.concatenate([so_far.exits, -so_far.exits])
            on_tube |= np.linalg.norm(vertices[:, None] - dots[None], axis=2).min(axis=1) <= dot
        assert on_tube.all(), (frame, float(nearest[~on_tube].min()))
        end = local(ball, marker.matrix_world.translation)
        assert np.linalg.norm(vertices - end, axis=1).min() <= tube, frame
    assert len(per_dot) == 1 and per_dot.pop() >= 8


def ball_data():
    """The names of the meshes and curves of a ball's parts in the file."""
    return sorted(d.name for d in (*bpy.data.meshes, *bpy.data.curves) if d.name.startswith("Ball"))


def test_the_toggle_shows_the_ball_beside_the_demonstrator_turned_as_its_stand_and_hides_it(belt):
    stand = belt.parent
    stand.rotation_euler.z = 0.4  # the ball's i, j, k follow the stand's
    bpy.context.view_layer.update()
    assert bpy.ops.qd.rotation_ball() == {"FINISHED"}
    ball = ball_of(bpy.context.scene)
    assert ball.qd.ball_source == belt and bpy.context.active_object == belt
    np.testing.assert_allclose(np.array(ball.matrix_world.to_3x3()), np.array(stand.matrix_world.to_3x3()), atol=1e-6)
    assert (ball.matrix_world.translation - stand.matrix_world.translation).length > 1.0
    labels = next(child for child in ball.children if child.name.startswith("Ball Labels"))
    assert sorted(group.name for group in labels.vertex_groups) == ["i", "j", "k", "plate"]
    assert ball_data()
    assert bpy.ops.qd.rotation_ball() == {"FINISHED"}  # again: hidden, its data gone
    assert not [obj for obj in bpy.context.scene.objects if obj.qd.role.startswith(("ROTATION_BALL", "BALL_"))]
    assert ball_data() == []


def test_the_toggle_needs_a_demonstrator_and_object_mode(belt):
    bpy.context.view_layer.objects.active = None
    assert not bpy.ops.qd.rotation_ball.poll()
    bpy.context.view_layer.objects.active = belt
    bpy.ops.object.mode_set(mode="EDIT")  # the belt's mesh in Edit Mode
    assert bpy.context.mode == "EDIT_MESH" and not bpy.ops.qd.rotation_ball.poll()
    bpy.ops.object.mode_set(mode="OBJECT")
    assert bpy.ops.qd.rotation_ball.poll()


def tag_quaternions(belt, frames):
    """The tag's rotation in its stand as Blender evaluates it (mathutils, either sign), frame by frame."""
    scene, found = bpy.context.scene, []
    for frame in frames:
        scene.frame_set(frame)
        tag = belt.qd.tag.evaluated_get(bpy.context.evaluated_depsgraph_get())
        found.append(tuple(tag.matrix_basis.to_quaternion()))
    return np.array(found)


def jump_dots(ball):
    return evaluated_path(ball)[1].get("QD Ball Jump", 0)


def test_new_keys_draw_a_new_path_and_its_jumps_are_those_of_the_tags_evaluated_rotations(belt):
    ball, _ = shown(belt, "k k")
    scene = bpy.context.scene
    path, _ = ball_display.parts(ball)
    before = path.data[ball_display.SIGNATURE]
    scene.frame_set(scene.frame_end)
    one_jump = jump_dots(ball)
    assert one_jump > 0
    bpy.ops.qd.run_program(program="i i")  # from the end of k k: k k i i = 1, another jump
    assert path.data[ball_display.SIGNATURE] != before
    scene.frame_set(scene.frame_end)
    evaluated = rotation_ball.path(tag_quaternions(belt, range(1, scene.frame_end + 1)))
    assert len(evaluated.crossings) == 2 and jump_dots(ball) == 2 * one_jump
    _, marker = ball_display.parts(ball)
    np.testing.assert_allclose(local(ball, marker.matrix_world.translation), evaluated.points[-1], atol=2e-5)


def test_undo_and_redo_take_the_ball_away_and_bring_it_back(empty_scene):
    bpy.ops.ed.undo_push(message="start")
    bpy.ops.qd.add_demonstrator("EXEC_DEFAULT", True)
    bpy.ops.qd.run_program("EXEC_DEFAULT", True, program="k k")
    bpy.ops.qd.rotation_ball("EXEC_DEFAULT", True)
    scene = bpy.context.scene
    scene.frame_set(scene.frame_end)
    dots = jump_dots(ball_of(scene))
    bpy.ops.ed.undo()
    assert not [obj for obj in bpy.context.scene.objects if obj.qd.role == ball_display.ROLE]
    bpy.ops.ed.redo()
    scene = bpy.context.scene
    scene.frame_set(scene.frame_end)
    ball = ball_of(scene)  # undo replaced the Python objects
    assert ball.qd.ball_source.qd.role == "BELT" and jump_dots(ball) == dots > 0
    _, marker = ball_display.parts(ball)
    assert local(ball, marker.matrix_world.translation) == pytest.approx([0, 0, 0], abs=1e-5)  # back at 1


def test_a_saved_file_opens_with_its_ball_drawn(belt, tmp_path):
    ball, reference = shown(belt, "k k")
    path = tmp_path / "ball.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    ball = ball_of(scene)
    _, marker = ball_display.parts(ball)
    for frame in (30, 60, scene.frame_end):
        scene.frame_set(frame)
        np.testing.assert_allclose(
            local(ball, marker.matrix_world.translation),
            reference.points[min(frame, len(reference.points)) - 1],
            atol=2e-5,
        )
    assert jump_dots(ball) > 0


def test_the_panel_draws_the_toggle_beside_quaternion_paths_pressed_while_the_ball_is_shown(belt):
    from qd_addon.ui import panel
    from tests.addon.test_panel import draw

    def toggle():
        calls = draw(panel.QD_PT_demonstrator)
        names = [args[0] if name == "operator" else name for name, args, _ in calls]
        at = names.index("qd.rotation_ball")
        assert names[at - 1] == "qd.add_quaternion_paths"  # in the same row, right after it
        return calls[at][2]["depress"]

    assert toggle() is False
    bpy.ops.qd.rotation_ball()
    assert toggle() is True
