"""New rigs stand clear of the others, and a demonstrator is first seen from the paper's eyepoint."""

import math
import types

import bpy
import numpy as np
from mathutils import Quaternion, Vector

from qd_addon.blender import placement
from tests.addon.helpers import ViewportContext
from tests.blender_binary.screen import rig_points


def world_points(root):
    """Every vertex of a rig's meshes in world space, from the evaluated meshes."""
    return rig_points(root, bpy.context.evaluated_depsgraph_get())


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


#: States whose belt and tag swing far: 1, the imaginaries (the tag at -i swung down under
#: the header before), the full twists, a belt trick's half way, and states off the axes.
STATES = [
    (0, 0, 0),
    *[tuple(sign * math.pi / 2 * (n == axis) for n in range(3)) for axis in range(3) for sign in (1, -1)],
    (math.pi, 0, 0),
    (0, math.pi, 0),
    (0, 0, math.pi),
    tuple(math.pi * np.array([-1, 0, -1]) / math.sqrt(2)),
    (1.2, -0.8, 2.1),
    (-2.0, 1.5, 0.9),
    (0.4, 2.6, -1.1),
    (2.2, 2.2, 0.1),
]


def states_points(belt, states=STATES):
    """The evaluated vertices of the demonstrator (stand, belt, tag) in each state, in the world."""
    points = []
    for w in states:
        belt.qd.w = w
        bpy.context.view_layer.update()  # the tag's world matrix, as a redraw sees it
        points.append(world_points(belt.parent))
    belt.qd.w = (0, 0, 0)
    bpy.context.view_layer.update()
    return np.concatenate(points)


def pixels_from(view, points, size=(1050, 600), lens=50.0):
    """Where ``points`` land in a view of ``size`` pixels (y up), by the pinhole of Blender's
    viewport: a ``lens`` mm lens seeing as a camera's on 72 mm across the longer side (the
    viewport's view plane is twice a camera's); and the eye."""
    rotation = Quaternion(view.view_rotation)
    eye = Vector(view.view_location) + rotation @ Vector((0, 0, view.view_distance))
    focal = lens / 72 * max(size)
    view_points = (np.asarray(points) - np.array(eye)) @ np.array(rotation.inverted().to_matrix()).T
    assert (view_points[:, 2] < 0).all()  # in front of the eye
    pixels = np.array(size) / 2 + focal * view_points[:, :2] / -view_points[:, 2:]
    return pixels, eye


def inside(pixels, clear):
    x0, y0, x1, y1 = clear
    return (
        pixels[:, 0].min() >= x0 and pixels[:, 0].max() <= x1 and pixels[:, 1].min() >= y0 and pixels[:, 1].max() <= y1
    )


def test_the_view_frames_every_place_the_belt_and_tag_reach():
    """From the eye the view makes, every vertex of the demonstrator in every state of STATES
    projects inside the part of a 1050x600 viewport that a 260-pixel sidebar and a 26-pixel
    header leave clear, with Blender's default 50 mm lens (a viewport's: 72 mm across the longer side); the
    eye lies in the root's positive j-k quadrant (the paper's section 2.2; the root's frame is
    the paper's: i, j, k its x, y, z), wherever the root stands and however it is turned; and
    the states fill the clear part (no sliver)."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    root = belt.parent
    root.location = (1.0, 2.0, 0.5)
    root.rotation_euler.z += 0.7
    bpy.context.view_layer.update()
    view = types.SimpleNamespace()
    clear = (0, 0, 790, 574)
    placement.view_from_eyepoint(view, root, 50.0, (1050, 600), clear)
    pixels, eye = pixels_from(view, states_points(belt))
    local_eye = root.matrix_world.inverted() @ eye
    assert local_eye.y > 0 and local_eye.z > 0  # j > 0 and k > 0
    assert inside(pixels, clear)
    assert np.ptp(pixels[:, 1]) > 0.55 * 574 or np.ptp(pixels[:, 0]) > 0.55 * 790


def test_the_reach_holds_every_state_and_the_tags_turns():
    """Every vertex of belt and tag in every state of STATES, the cube tag's too, lies within the
    reach points' rings about the belt's k axis: below the top ring, above the bottom one, and
    no farther from the axis than the rings around its height."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    for shape in ("TAG", "CUBE"):
        belt.qd.tag_shape = shape
        inverse = np.array(belt.matrix_world.inverted())
        reach = placement.reach_points(belt) @ inverse[:3, :3].T + inverse[:3, 3]
        points = []
        for w in STATES:
            belt.qd.w = w
            bpy.context.view_layer.update()
            points.append(world_points(belt))
        points = np.concatenate(points) @ inverse[:3, :3].T + inverse[:3, 3]
        assert reach[:, 2].min() <= points[:, 2].min() and points[:, 2].max() <= reach[:, 2].max(), shape
        heights = np.unique(reach[:, 2])
        for point in points[:: max(1, len(points) // 2000)]:
            nearest = heights[heights >= point[2]].min(), heights[heights <= point[2]].max()  # the rings around it
            rings = reach[np.isin(reach[:, 2], nearest)]
            assert np.hypot(*point[:2]) <= np.hypot(rings[:, 0], rings[:, 1]).max(), (shape, point)


def test_added_in_the_startup_scene_the_demonstrator_stands_clear_of_the_cube_camera_and_light():
    """Blender's startup scene has a Cube at the cursor: the demonstrator stands beside it, and in
    no state does its belt or tag come within the gap of the Cube's box."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    cube = bpy.data.objects["Cube"]
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    points = states_points(belt)
    low, high = world_points(cube).min(axis=0), world_points(cube).max(axis=0)
    gap = np.maximum(low - points, points - high).max(axis=1)  # how far outside the cube's box on its farthest axis
    assert gap.min() >= placement.GAP - 1e-6
    for other in ("Camera", "Light"):
        where = np.array(bpy.data.objects[other].matrix_world.translation)
        assert np.abs(points - where).max(axis=1).min() >= placement.MARKER_HALF_SIZE


def projected_size(view, points, size=(1050, 600), lens=50.0):
    """The larger side, in pixels, of the points' projection in a view (72 mm across the longer side)."""
    rotation = Quaternion(view.view_rotation)
    eye = Vector(view.view_location) + rotation @ Vector((0, 0, view.view_distance))
    focal = lens / 72 * max(size)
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


#: The clear part of the stand-in viewport (tests/addon/helpers.py: the real binary's startup
#: layout): right of the toolbar, left of the open sidebar, below the headers, in its pixels.
CLEAR = (58, 0, 756, 565)


def add_in_viewport(operator, **settings):
    """Run an Add operator's execute as from the viewport (a stand-in with the real layout)."""
    context = ViewportContext()
    assert operator.execute(types.SimpleNamespace(**settings) if settings else operator, context) == {"FINISHED"}
    return context.region_data


def test_add_in_the_startup_scene_frames_every_state_clear_of_the_sidebar_and_header():
    """Add from the viewport of the startup scene (the Cube at the cursor): the demonstrator is
    beside the Cube, and in every state every vertex of it lies in the part of the view that the
    toolbar, the headers and the open sidebar leave clear, from the paper's eyepoint."""
    from qd_addon.ui import operators

    bpy.ops.wm.read_homefile(use_factory_startup=True)
    view = add_in_viewport(operators.QD_OT_add_demonstrator)
    belt = bpy.context.active_object
    pixels, eye = pixels_from(view, states_points(belt), size=view.size)
    assert inside(pixels, CLEAR)
    assert np.ptp(pixels[:, 1]) > 0.45 * (CLEAR[3] - CLEAR[1])  # framed below the readout and the text info
    local_eye = belt.parent.matrix_world.inverted() @ eye
    assert local_eye.y > 0 and local_eye.z > 0


def test_new_dirac_belts_and_paths_are_placed_clear_and_framed():
    """Added from the viewport, Dirac belts stand clear of the demonstrator and are framed; the
    quaternion paths stand clear of both and are framed with their demonstrator, none of it
    behind the sidebar or the headers."""
    from qd_addon.ui import operators

    add_in_viewport(operators.QD_OT_add_demonstrator)
    belt = bpy.context.active_object
    view = add_in_viewport(operators.QD_OT_add_dirac_belts, inner="SPHERE", count=8, r0=0.3)
    rig = bpy.context.active_object
    assert inside(pixels_from(view, world_points(rig), size=view.size)[0], CLEAR)
    bpy.context.view_layer.objects.active = belt
    view = add_in_viewport(operators.QD_OT_add_quaternion_paths)
    display = next(obj for obj in bpy.context.scene.objects if obj.qd.role == "PATHS")
    boxes = [placement.world_box(root) for root in (belt.parent, rig, display)]
    assert not any(placement.overlaps(a, b, gap=0.0) for n, a in enumerate(boxes) for b in boxes[n + 1 :])
    points = np.concatenate([states_points(belt), world_points(display)])
    assert inside(pixels_from(view, points, size=view.size)[0], CLEAR)
