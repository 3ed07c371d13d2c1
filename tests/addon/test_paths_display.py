"""Quaternion paths in the viewport: the curve is the core path on the S^2 slice, frame by frame."""

import bpy
import numpy as np

from qd_addon import paths_display
from qd_addon.core import paths
from tests.addon.helpers import expected_states


def curve_points(display):
    curve, marker = paths_display.parts(display)
    points = np.empty(4 * paths_display.SAMPLES)
    curve.data.splines[0].points.foreach_get("co", points)
    return points.reshape(-1, 4)[:, :3], np.array(marker.matrix_basis.translation)


def test_a_belts_geodesic_fig7(empty_scene):
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    bpy.ops.qd.run_program(program="i j")
    bpy.ops.qd.add_quaternion_paths()
    display = next(o for o in bpy.context.scene.objects if o.qd.role == "PATHS")
    states = expected_states("i j")  # one a frame from frame 1, by the core demonstrator
    for frame in (1, 40, 120):
        bpy.context.scene.frame_set(frame)
        points, marker = curve_points(display)
        w = states[min(frame - 1, len(states) - 1)].w
        expected = paths.to_slice(paths.belt_path(w, paths_display.SAMPLES)) * paths_display.RADIUS
        np.testing.assert_allclose(points, expected, atol=1e-5)
        np.testing.assert_allclose(marker, expected[-1], atol=1e-5)
    np.testing.assert_allclose(points[0], [0, 0, paths_display.RADIUS], atol=1e-6)  # every path starts at 1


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
        np.testing.assert_allclose(points, paths.to_slice(paths.unfurling_path(s, t, paths_display.SAMPLES))
                                   * paths_display.RADIUS, atol=1e-6)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.qd.dirac_belt_trick(frames=10)
    scene.frame_set(scene.frame_current - 5)
    points, _ = curve_points(display)
    np.testing.assert_allclose(points, paths.to_slice(paths.belt_trick_path(0.5, paths_display.SAMPLES))
                               * paths_display.RADIUS, atol=1e-6)
