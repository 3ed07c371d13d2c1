"""Figure 7 in the movies: the belt beside its geodesic on the j = 0 slice, in sync, also baked."""

import bpy
import numpy as np
from mathutils import Quaternion, Vector

from qd_addon.blender import lookup
from qd_addon.kinds import paths_display
from qd_addon.pipeline import bake, scene


def marker_and_expected(display, belt):
    """The marker's world position, and where q (the belt's keyed state, its tag turned by it)
    puts it on the slice: (x, r, z) = (i part, real part, k part) in the display's frame."""
    q = np.array(belt.qd.q)
    np.testing.assert_allclose(
        np.array(lookup.tag_of(belt).matrix_basis.to_3x3()), np.array(Quaternion(q.tolist()).to_matrix()), atol=1e-5
    )
    expected = display.matrix_world @ Vector(
        (q[1] * paths_display.RADIUS, q[0] * paths_display.RADIUS, q[3] * paths_display.RADIUS)
    )
    return np.array(marker_position(display)), np.array(expected)


def marker_position(display):
    marker = next(child for child in display.children if child.name.startswith("Paths Marker"))
    return marker.matrix_world.translation


def test_fig7_the_marker_is_at_the_tags_q_every_frame_also_baked():
    built, _, animated = scene.build_scene(scene.SceneOptions(program="fig7", resolution=(64, 36), samples=1, fps=10))
    (belt,) = animated.belts
    display = next(o for o in built.objects if o.qd.role == paths_display.ROLE)
    assert display.qd.paths_source == belt
    frames = range(built.frame_start, built.frame_end + 1, 5)
    expected = {}
    for frame in frames:
        built.frame_set(frame)
        marker, expected[frame] = marker_and_expected(display, belt)
        np.testing.assert_allclose(marker, expected[frame], atol=1e-5)
    right = np.array(belt.parent.matrix_world.to_3x3() @ Vector((1, 0, 0)))
    assert (
        max((expected[f] - np.array(display.matrix_world.translation)) @ right for f in frames)
        > 0.95 * paths_display.RADIUS * display.scale[0]
    )  # at q = i the marker is on the right, like the stand's i
    bake.bake_scene(built)
    assert not any(o.qd.role == paths_display.ROLE for o in built.objects)  # no longer driven
    for frame in frames:
        built.frame_set(frame)
        np.testing.assert_allclose(np.array(marker_position(display)), expected[frame], atol=1e-5)
    bpy.ops.wm.read_homefile(use_empty=True)
