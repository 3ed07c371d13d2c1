"""New rigs stand clear of the others, and a demonstrator is first seen from the paper's eyepoint."""

import types

import bpy
import numpy as np
from mathutils import Quaternion, Vector

from qd_addon.blender import placement


def world_points(root):
    """Every vertex of a rig's meshes in world space, from the evaluated meshes."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points = []
    for obj in (root, *root.children_recursive):
        if obj.type == "MESH":
            evaluated = obj.evaluated_get(depsgraph)
            points += [evaluated.matrix_world @ v.co for v in evaluated.data.vertices]
    return np.array(points)


def test_a_second_demonstrator_at_the_same_cursor_stands_beside_the_first():
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    first = bpy.context.active_object.parent
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    second = bpy.context.active_object.parent
    assert bpy.ops.qd.add_dirac_belts() == {"FINISHED"}
    rig = bpy.context.active_object
    boxes = [world_points(root) for root in (first, second, rig)]
    for a, b in zip(boxes, boxes[1:]):
        assert a[:, 0].max() + placement.GAP <= b[:, 0].min() + 1e-6


def test_a_rig_already_clear_stays_where_it_was_put():
    bpy.context.scene.cursor.location = (0, 0, 0)
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    bpy.context.scene.cursor.location = (10, 0, 0)
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert tuple(bpy.context.active_object.parent.location) == (10, 0, 0)


def test_the_view_sees_the_demonstrator_from_the_positive_j_k_quadrant():
    """From the eye the view makes, every vertex of the demonstrator projects inside the part of a
    1050x600 viewport that a 260-pixel sidebar and a 26-pixel header leave clear, with
    Blender's default 50 mm lens (36 mm across the longer side), and the eye lies in the root's
    positive j-k quadrant (the paper's section 2.2; the root's frame is the paper's: i, j, k its
    x, y, z), wherever the root stands and however it is turned."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    root = belt.parent
    root.location = (1.0, 2.0, 0.5)
    root.rotation_euler.z += 0.7
    bpy.context.view_layer.update()
    view = types.SimpleNamespace()
    size, clear = (1050, 600), (0, 0, 790, 574)
    placement.view_from_eyepoint(view, root, 50.0, size, clear)
    rotation = Quaternion(view.view_rotation)
    eye = Vector(view.view_location) + rotation @ Vector((0, 0, view.view_distance))
    local_eye = root.matrix_world.inverted() @ eye
    assert local_eye.y > 0 and local_eye.z > 0  # j > 0 and k > 0
    to_view = rotation.inverted()
    focal = 50 / 36 * 1050  # pixels
    pixels = []
    for point in world_points(root):
        x, y, z = to_view @ (Vector(point) - eye)
        assert z < 0
        pixels.append((525 + focal * x / -z, 300 + focal * y / -z))
    pixels = np.array(pixels)
    assert (
        pixels[:, 0].min() >= 0 and pixels[:, 0].max() <= 790 and pixels[:, 1].min() >= 0 and pixels[:, 1].max() <= 574
    )
    assert pixels[:, 1].max() - pixels[:, 1].min() > 0.45 * 574  # it fills the clear part: no sliver


def projected_size(view, points, size=(1050, 600), lens=50.0):
    """The larger side, in pixels, of the points' projection in a view (36 mm across the longer side)."""
    rotation = Quaternion(view.view_rotation)
    eye = Vector(view.view_location) + rotation @ Vector((0, 0, view.view_distance))
    focal = lens / 36 * max(size)
    projected = []
    for point in points:
        x, y, z = rotation.inverted() @ (Vector(point) - eye)
        projected.append((focal * x / -z, focal * y / -z))
    return np.ptp(np.array(projected), axis=0).max()


def group_points(obj, name):
    index = obj.vertex_groups[name].index
    return [obj.matrix_world @ v.co for v in obj.data.vertices if any(g.group == index for g in v.groups)]


def test_labels_read_at_the_first_view_of_their_rig():
    """Seen as Add shows a rig (from the paper's eyepoint, in a 1050x600 viewport less a sidebar),
    every number on a cube tag and every label of a paths display spans at least 14 pixels."""
    view, size, clear = types.SimpleNamespace(), (1050, 600), (0, 0, 790, 574)
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    belt.qd.tag_shape = "CUBE"
    placement.view_from_eyepoint(view, belt.parent, 50.0, size, clear)
    tag = belt.qd.tag
    assert {group.name for group in tag.vertex_groups} == {"1", "2", "3", "4", "5", "6"}
    for group in tag.vertex_groups:
        assert projected_size(view, group_points(tag, group.name)) >= 14, group.name
    assert bpy.ops.qd.add_quaternion_paths() == {"FINISHED"}
    display = next(obj for obj in bpy.context.scene.objects if obj.qd.role == "PATHS")
    placement.view_from_eyepoint(view, display, 50.0, size, clear)
    labels = next(child for child in display.children if child.name.startswith("Paths Labels"))
    for group in labels.vertex_groups:
        assert projected_size(view, group_points(labels, group.name)) >= 14, group.name
