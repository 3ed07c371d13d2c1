"""Dirac belts in Blender: the driven belts are the core deformation of the undeformed belts."""

import math

import bpy
import numpy as np
import pytest

from qd_addon import dirac_rig
from qd_addon.core import dirac, quat
from tests.addon.helpers import evaluated_vertices


@pytest.fixture
def rig(empty_scene):
    assert bpy.ops.qd.add_dirac_belts(count=8, r0=0.3, inner="CUBE") == {"FINISHED"}
    return bpy.context.active_object


def belts_of(rig):
    belts, inner, outer = dirac_rig.parts(rig)
    return belts, inner, outer


def expected(rig, mode, s, t):
    settings = rig.qd_dirac
    points = dirac.belt_points(settings.count, settings.half_width, settings.r0, settings.radial, settings.across)
    return dirac.deform(points, mode, s, t, settings.r0)


def test_the_rig_has_belts_an_inner_cube_and_a_see_through_shell(rig):
    belts, inner, outer = belts_of(rig)
    settings = rig.qd_dirac
    assert len(belts.data.vertices) == settings.count * settings.radial * settings.across
    assert len(inner.data.vertices) == 8  # the cube
    assert outer.data.materials[0].diffuse_color[3] < 0.5
    np.testing.assert_allclose(np.linalg.norm(np.array([v.co for v in outer.data.vertices]), axis=1), 1.0, atol=1e-6)


def test_unfurling_follows_the_core_at_every_phase(rig):
    scene = bpy.context.scene
    bpy.ops.qd.dirac_unfurl(frames=20)
    assert scene.frame_current == 41
    belts, inner, _ = belts_of(rig)
    for frame, s, t in ((1, -1.0, 0.0), (6, -0.5, 0.0), (11, 0.0, 0.0), (21, 1.0, 0.0), (26, 1.0, 0.25), (41, 1.0, 1.0)):
        scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(belts), expected(rig, "unfurl", s, t).reshape(-1, 3), atol=2e-6)
        q = dirac.inner_rotation("unfurl", s, t, rig.qd_dirac.r0)
        np.testing.assert_allclose(np.array(inner.matrix_basis.to_3x3()), quat.to_matrix(q), atol=1e-5)


def test_the_ends_stay_on_their_spheres_the_outer_end_fixed(rig):
    scene = bpy.context.scene
    bpy.ops.qd.dirac_spin(frames=24)
    settings = rig.qd_dirac
    shape = (settings.count, settings.radial, settings.across, 3)
    rest = expected(rig, "spin", 0, 0.0)
    belts, _, _ = belts_of(rig)
    for frame in (1, 5, 13, 20, 25):
        scene.frame_set(frame)
        points = evaluated_vertices(belts).reshape(shape)
        np.testing.assert_allclose(np.linalg.norm(points[:, 0], axis=-1), settings.r0, atol=1e-5)
        np.testing.assert_allclose(points[:, -1], rest[:, -1], atol=1e-5)
    np.testing.assert_allclose(points, rest, atol=1e-5)  # after 720 degrees the belts are untangled


def test_the_spin_turns_the_inner_object_720_degrees(rig):
    scene = bpy.context.scene
    bpy.ops.qd.dirac_spin(frames=40)
    _, inner, _ = belts_of(rig)
    angles = []
    for frame in range(1, 42):
        scene.frame_set(frame)
        m = inner.matrix_basis
        angles.append(math.atan2(m[1][0], m[0][0]))  # the turn about k
    assert np.unwrap(angles)[-1] - angles[0] == pytest.approx(4 * math.pi, abs=1e-4)


def test_belt_trick_keys_t(rig):
    bpy.ops.qd.dirac_belt_trick(frames=10)
    scene = bpy.context.scene
    belts, _, _ = belts_of(rig)
    scene.frame_set(6)
    np.testing.assert_allclose(evaluated_vertices(belts), expected(rig, "trick", 0, 0.5).reshape(-1, 3), atol=2e-6)


def test_settings_rebuild_the_belts(rig):
    rig.qd_dirac.count = 3
    belts, _, _ = belts_of(rig)
    assert len(belts.data.vertices) == 3 * rig.qd_dirac.radial * rig.qd_dirac.across


def test_wrong_context_reports_and_changes_nothing(empty_scene):
    names = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match="Dirac belts rig"):
        bpy.ops.qd.dirac_unfurl()
    with pytest.raises(RuntimeError, match="Select a mesh object"):
        bpy.ops.qd.add_dirac_belts(inner="SELECTED")
    assert sorted(o.name for o in bpy.data.objects) == names


def test_any_selected_mesh_can_be_the_inner_object(empty_scene):
    bpy.ops.mesh.primitive_monkey_add()
    monkey = bpy.context.active_object
    bpy.ops.qd.add_dirac_belts(inner="SELECTED", r0=0.3)
    rig = bpy.context.active_object
    _, inner, _ = belts_of(rig)
    assert inner == monkey and max(monkey.dimensions) == pytest.approx(0.48, rel=1e-3)


def test_each_sequence_keeps_its_own_deformation(rig):
    """Keying a spin after an unfurling leaves the unfurling's frames as they were."""
    scene = bpy.context.scene
    bpy.ops.qd.dirac_unfurl(frames=20)
    bpy.ops.qd.dirac_spin(frames=20)
    belts, _, _ = belts_of(rig)
    scene.frame_set(6)
    np.testing.assert_allclose(evaluated_vertices(belts), expected(rig, "unfurl", -0.5, 0.0).reshape(-1, 3), atol=2e-6)
    scene.frame_set(51)
    np.testing.assert_allclose(evaluated_vertices(belts), expected(rig, "spin", 0, 0.5).reshape(-1, 3), atol=2e-6)
