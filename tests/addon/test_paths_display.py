"""Quaternion paths in the viewport: the curve is the core path on the S^2 slice, frame by frame."""

import bpy
import numpy as np
from mathutils import Quaternion, Vector

from qd_addon.core import paths
from qd_addon.kinds import paths_display
from tests.addon.helpers import label_vertices, paced_states


def curve_points(display):
    curve, marker = paths_display.parts(display)
    points = np.empty(4 * paths_display.SAMPLES)
    curve.data.splines[0].points.foreach_get("co", points)
    return points.reshape(-1, 4)[:, :3], np.array(marker.matrix_basis.translation)


def test_a_belts_geodesic_fig7(empty_scene):
    bpy.ops.qd.add_demonstrator()
    bpy.ops.qd.run_program(program="i j")
    bpy.ops.qd.add_quaternion_paths()
    display = next(o for o in bpy.context.scene.objects if o.qd.role == "PATHS")
    states = paced_states("i j")  # a state a frame from frame 1, by the core pacing
    for frame in (1, 40, 120):
        bpy.context.scene.frame_set(frame)
        points, marker = curve_points(display)
        w = states[min(frame - 1, len(states) - 1)].w
        expected = paths.to_slice(paths.belt_path(w, paths_display.SAMPLES)) * paths_display.RADIUS
        np.testing.assert_allclose(points, expected, atol=1e-5)
        np.testing.assert_allclose(marker, expected[-1], atol=1e-5)
    np.testing.assert_allclose(points[0], [0, paths_display.RADIUS, 0], atol=1e-6)  # every path starts at 1


def test_a_rigs_unfurling_fig6_and_belt_trick_fig4(empty_scene):
    bpy.ops.qd.add_dirac_belts(count=2)
    rig = bpy.context.active_object
    bpy.ops.qd.dirac_unfurl(frames=10)
    bpy.ops.qd.add_quaternion_paths()
    display = next(o for o in bpy.context.scene.objects if o.qd.role == "PATHS")
    scene = bpy.context.scene
    for frame, s, t in ((1, -1.0, 0.0), (11, 1.0, 0.0), (16, 1.0, 0.5)):
        scene.frame_set(frame)
        points, _ = curve_points(display)
        np.testing.assert_allclose(
            points, paths.to_slice(paths.unfurling_path(s, t, paths_display.SAMPLES)) * paths_display.RADIUS, atol=1e-6
        )
    bpy.context.view_layer.objects.active = rig
    bpy.ops.qd.dirac_belt_trick(frames=10)
    scene.frame_set(scene.frame_current - 5)
    points, _ = curve_points(display)
    np.testing.assert_allclose(
        points, paths.to_slice(paths.belt_trick_path(0.5, paths_display.SAMPLES)) * paths_display.RADIUS, atol=1e-6
    )


def world(display, local):
    return np.array(display.matrix_world @ Vector(local))


def test_the_slice_has_the_demonstrators_orientation_and_labels(empty_scene):
    """Seen as the demonstrator is: i to the right and k towards the viewer along the stand's own
    i and k axes, 1 at the top where the stand has j; 1, -1, i, k and the slice's name labelled."""
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    bpy.ops.qd.add_quaternion_paths()
    display = next(o for o in bpy.context.scene.objects if o.qd.role == "PATHS")
    stand = belt.parent.matrix_world.to_3x3()
    centre = world(display, (0, 0, 0))
    for q, stand_axis in (((0, 1, 0, 0), (1, 0, 0)), ((1, 0, 0, 0), (0, 1, 0)), ((0, 0, 0, 1), (0, 0, 1))):
        point = world(display, paths.to_slice(np.array(q)) * paths_display.RADIUS) - centre
        np.testing.assert_allclose(point / paths_display.RADIUS, np.array(stand @ Vector(stand_axis)), atol=1e-6)
    holder = next(child for child in display.children if child.name.startswith("Paths Labels"))
    labels = {group.name: label_vertices(holder, group.name) - centre for group in holder.vertex_groups}
    plates = labels.pop(paths_display.PLATE)
    assert set(labels) == {"1", "\u22121", "i", "k", "the j = 0 slice"}
    middle = {name: vertices.mean(axis=0) for name, vertices in labels.items()}
    up, right = np.array(stand @ Vector((0, 1, 0))), np.array(stand @ Vector((1, 0, 0)))
    towards = np.array(stand @ Vector((0, 0, 1)))
    assert middle["1"] @ up > paths_display.RADIUS and middle["\u22121"] @ up < -paths_display.RADIUS
    assert middle["i"] @ right > paths_display.RADIUS
    assert middle["the j = 0 slice"] @ up < middle["\u22121"] @ up
    for vertices in labels.values():  # each label lies flat, facing the stand's viewer (its +k)
        assert np.ptp(vertices @ towards) < 1e-5 and np.ptp(vertices @ right) > 0.004
        behind = plates[np.abs(plates @ towards - (vertices @ towards)[0] + 0.002) < 1e-5]  # its plate, just behind
        for axis in (right, up):
            assert (behind @ axis).min() < (vertices @ axis).min() and (behind @ axis).max() > (vertices @ axis).max()
    assert len(plates) == 4 * len(labels)
    assert not [
        f for f in bpy.data.fonts if f.filepath.endswith(paths_display.LABEL_FONT.split("/")[-1])
    ]  # meshes: no font needed


def test_the_marker_is_at_the_tags_q_every_frame(empty_scene):
    """The marker sits at q, the tag's orientation as Blender evaluates it (the sign of q from the
    keyed state: q and -q turn the tag alike)."""
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    bpy.ops.qd.run_program(program="i j -k")
    bpy.ops.qd.add_quaternion_paths()
    display = next(o for o in bpy.context.scene.objects if o.qd.role == "PATHS")
    _, marker = paths_display.parts(display)
    tag = belt.qd.tag
    scene = bpy.context.scene
    for frame in range(1, scene.frame_end + 1, 7):
        scene.frame_set(frame)
        q = np.array(belt.qd.q)
        turned = Quaternion(q.tolist()).to_matrix()
        np.testing.assert_allclose(np.array(tag.matrix_basis.to_3x3()), np.array(turned), atol=1e-5)
        expected = world(display, np.array([q[1], q[0], q[3]]) * paths_display.RADIUS)
        np.testing.assert_allclose(np.array(marker.matrix_world.translation), expected, atol=1e-5)
