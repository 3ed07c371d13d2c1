"""Dirac belts in Blender: the driven belts are the core deformation of the undeformed belts."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Vector

from qd_addon.core import dirac, quat
from qd_addon.kinds import dirac_rig
from tests.addon.helpers import evaluated_vertices

AXIS_DIRECTIONS = {"i": (1.0, 0.0, 0.0), "j": (0.0, 1.0, 0.0), "k": (0.0, 0.0, 1.0)}


@pytest.fixture
def rig(empty_scene):
    assert bpy.ops.qd.add_dirac_belts(count=8, r0=0.3, inner="CUBE") == {"FINISHED"}
    return bpy.context.active_object


def belts_of(rig):
    belts, inner, outer = dirac_rig.parts(rig)
    return belts, inner, outer


def expected(rig, mode, s, t):
    settings = rig.qd_dirac
    points = dirac.slab_points(
        settings.count,
        settings.half_width,
        dirac_rig.THICKNESS * settings.half_width,
        settings.r0,
        settings.radial,
        settings.across,
    )
    return dirac.deform(points, mode, s, t, settings.r0)


def test_the_rig_has_belts_an_inner_cube_and_a_see_through_shell(rig):
    belts, inner, outer = belts_of(rig)
    settings = rig.qd_dirac
    assert len(belts.data.vertices) == 2 * settings.count * settings.radial * settings.across  # top and bottom
    assert len(inner.data.vertices) == 8  # the cube
    assert outer.data.materials[0].diffuse_color[3] < 0.5
    np.testing.assert_allclose(np.linalg.norm(np.array([v.co for v in outer.data.vertices]), axis=1), 1.0, atol=1e-6)


def test_unfurling_follows_the_core_at_every_phase(rig):
    scene = bpy.context.scene
    bpy.ops.qd.dirac_unfurl(frames=20)
    assert scene.frame_current == 41
    belts, inner, _ = belts_of(rig)
    for frame, s, t in (
        (1, -1.0, 0.0),
        (6, -0.5, 0.0),
        (11, 0.0, 0.0),
        (21, 1.0, 0.0),
        (26, 1.0, 0.25),
        (41, 1.0, 1.0),
    ):
        scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(belts), expected(rig, "unfurl", s, t).reshape(-1, 3), atol=2e-6)
        q = dirac.inner_rotation("unfurl", s, t, rig.qd_dirac.r0)
        np.testing.assert_allclose(np.array(inner.matrix_basis.to_3x3()), quat.to_matrix(q), atol=1e-5)


def test_the_ends_stay_on_their_spheres_the_outer_end_fixed(rig):
    scene = bpy.context.scene
    bpy.ops.qd.dirac_spin(frames=24)
    settings = rig.qd_dirac
    shape = (2, settings.count, settings.radial, settings.across, 3)
    rest = expected(rig, "spin", 0, 0.0)
    belts, _, _ = belts_of(rig)
    for frame in (1, 5, 13, 20, 25):
        scene.frame_set(frame)
        points = evaluated_vertices(belts).reshape(shape)
        np.testing.assert_allclose(np.linalg.norm(points[:, :, 0], axis=-1), settings.r0, atol=1e-5)
        np.testing.assert_allclose(points[:, :, -1], rest[:, :, -1], atol=1e-5)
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
    assert len(belts.data.vertices) == 2 * 3 * rig.qd_dirac.radial * rig.qd_dirac.across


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


def world_faces(obj):
    """(centres, normals, material names) of an object's evaluated faces, in the rig's frame (the
    paper's: i, j, k along its x, y, z)."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    matrix = obj.parent.matrix_world.inverted() @ evaluated.matrix_world
    centres = np.array([tuple(matrix @ p.center) for p in mesh.polygons])
    normals = np.array([tuple((matrix.to_3x3() @ p.normal).normalized()) for p in mesh.polygons])
    names = [mesh.materials[p.material_index].name for p in mesh.polygons]
    evaluated.to_mesh_clear()
    return centres, normals, names


def cap_direction(inner, axis):
    """Where the inner object's cap in the colour of ``axis`` points, from the rig's centre."""
    centres, _, names = world_faces(inner)
    centre = centres[[name == f"QD Axis {axis}" for name in names]].mean(axis=0)
    return centre / np.linalg.norm(centre)


def test_the_belts_top_and_bottom_faces_differ_in_colour_through_the_unfurling(empty_scene):
    """Amber where the belt's normal n points, blue the other side, as the demonstrator's belt;
    the faces keep their sides as the belt twists: each amber face is the outer side of the solid
    above its blue twin (their centres apart along its normal), facing the way the deformation
    turns n."""
    bpy.ops.qd.add_dirac_belts(count=1, r0=0.3)
    rig = bpy.context.active_object
    bpy.ops.qd.dirac_unfurl(frames=8)
    belts, _, _ = belts_of(rig)
    top, bottom, edge = belts.data.materials
    assert np.abs(np.subtract(top.diffuse_color, bottom.diffuse_color)).max() > 0.4
    for frame, s, t in ((1, -1.0, 0.0), (5, 0.0, 0.0), (13, 1.0, 0.5)):
        bpy.context.scene.frame_set(frame)
        centres, normals, names = world_faces(belts)
        rotation = quat.to_matrix(dirac.rotation(centres, "unfurl", s, t, rig.qd_dirac.r0))
        n = rotation @ np.array([0.0, 1.0, 0.0])  # the single belt along k, across i: n = j
        along = np.einsum("fk,fk->f", normals, n)
        faces = {name: np.array([face == name for face in names]) for name in (top.name, bottom.name)}
        for name, sign in ((top.name, 1), (bottom.name, -1)):
            assert faces[name].sum() == (rig.qd_dirac.radial - 1) * (rig.qd_dirac.across - 1)
            assert np.all(sign * along[faces[name]] > (0.9 if frame == 1 else 0.0))
        apart = centres[faces[top.name]] - centres[faces[bottom.name]]  # twins: the same grid quad
        assert np.all(np.einsum("fk,fk->f", apart, normals[faces[top.name]]) > 0)


@pytest.mark.parametrize("shape", ["SPHERE", "CUBE"])
def test_the_inner_objects_marks_turn_720_degrees_and_end_where_they_started(empty_scene, shape):
    """The caps in the axes' colours sit at +i, +j, +k at rest, turn with the belts' inner end
    (the rotation core.dirac.inner_rotation gives, checked here by mathutils) and are back after
    the 720-degree turn of the unfurling (s from -1 to 1)."""
    from mathutils import Quaternion

    bpy.ops.qd.add_dirac_belts(count=1, r0=0.3, inner=shape)
    rig = bpy.context.active_object
    bpy.ops.qd.dirac_unfurl(frames=16)
    _, inner, _ = belts_of(rig)
    for axis, direction in AXIS_DIRECTIONS.items():
        bpy.context.scene.frame_set(1)
        np.testing.assert_allclose(cap_direction(inner, axis), direction, atol=1e-6)
    seen = []
    for frame in (1, 3, 5, 9, 13, 17):
        bpy.context.scene.frame_set(frame)
        s = -1.0 + 2.0 * (frame - 1) / 16
        turned = Quaternion(dirac.inner_rotation("unfurl", s, 0.0, rig.qd_dirac.r0).tolist())
        for axis, direction in AXIS_DIRECTIONS.items():
            np.testing.assert_allclose(cap_direction(inner, axis), turned @ Vector(direction), atol=1e-5)
        seen.append(cap_direction(inner, "i"))
    assert min(np.dot(direction, (1, 0, 0)) for direction in seen) < -0.99  # half way (360 degrees) at -i
    np.testing.assert_allclose(seen[-1], (1, 0, 0), atol=1e-6)  # back where it started
    np.testing.assert_allclose(np.array(inner.matrix_local.to_3x3()), np.eye(3), atol=1e-6)


def test_the_inner_marks_turn_with_the_belts_inner_end(empty_scene):
    """The +i cap points along the belt's width at its inner end (the belt's own deformed vertices)."""
    bpy.ops.qd.add_dirac_belts(count=1, r0=0.3)
    rig = bpy.context.active_object
    bpy.ops.qd.dirac_unfurl(frames=16)
    belts, inner, _ = belts_of(rig)
    settings = rig.qd_dirac
    for frame in (4, 8, 11, 20, 28):
        bpy.context.scene.frame_set(frame)
        grid = evaluated_vertices(belts).reshape(2, 1, settings.radial, settings.across, 3)
        width = grid[0, 0, 0, -1] - grid[0, 0, 0, 0]
        np.testing.assert_allclose(cap_direction(inner, "i"), width / np.linalg.norm(width), atol=1e-4)


def test_the_ball_stands_as_the_demonstrator_does(rig):
    """j up (Blender's z) and k towards the front (-y), as the demonstrator's root turns the
    paper's frame, so that the same camera sees both the same way; the axes' labels face k."""
    bpy.ops.qd.add_demonstrator()
    root = bpy.context.active_object.parent
    np.testing.assert_allclose(np.array(rig.matrix_world.to_3x3()), np.array(root.matrix_world.to_3x3()), atol=1e-9)
    np.testing.assert_allclose(rig.matrix_world.to_3x3() @ Vector((0, 1, 0)), (0, 0, 1), atol=1e-6)
    np.testing.assert_allclose(rig.matrix_world.to_3x3() @ Vector((0, 0, 1)), (0, -1, 0), atol=1e-6)
    axes = next(child for child in rig.children if child.name.startswith("Dirac Axes"))
    for axis in "ijk":
        group = axes.vertex_groups[f"QD Axis Label {axis}"].index
        label = np.array([tuple(v.co) for v in axes.data.vertices if group in {g.group for g in v.groups}])
        extent = label.max(axis=0) - label.min(axis=0)
        assert extent[2] < 1e-6 and max(extent[:2]) > 0.05  # flat across k: it faces the front


def test_the_rig_has_i_j_k_axes_in_their_colours(rig):
    axes = next(child for child in rig.children if child.name.startswith("Dirac Axes"))
    centres, _, names = world_faces(axes)
    origin = centres.mean(axis=0)
    assert np.linalg.norm(origin) > 1.0  # beside the ball, outside the outer sphere
    for axis, direction in AXIS_DIRECTIONS.items():
        faces = centres[[name == f"QD Axis {axis}" for name in names]]
        extent = faces.max(axis=0) - faces.min(axis=0)
        assert np.argmax(extent) == np.argmax(direction)  # each arrow (and its label) along its axis
        assert axes.data.materials[f"QD Axis {axis}"].diffuse_color[:3] == pytest.approx(
            bpy.data.materials[f"QD Axis {axis}"].diffuse_color[:3]
        )


def test_the_inner_spheres_caps_are_round_and_face_outwards(empty_scene):
    """Each cap's edge is a circle about its axis (no staircase), and every face of the inner
    sphere and its caps is wound outwards."""
    bpy.ops.qd.add_dirac_belts(count=1, r0=0.3)
    _, inner, _ = belts_of(bpy.context.active_object)
    centres, normals, names = world_faces(inner)
    assert np.all(np.einsum("fk,fk->f", normals, centres) > 0)
    for axis, direction in AXIS_DIRECTIONS.items():
        cap = centres[[name == f"QD Axis {axis}" for name in names]]
        cosines = cap @ direction / np.linalg.norm(cap, axis=1)
        outermost = cosines[cosines < cosines.min() + 0.01]  # the outer ring of faces, all at one angle
        assert len(outermost) >= 32 and np.ptp(outermost) < 1e-3
