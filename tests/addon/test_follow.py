"""A belt on any object (kinds.follower, ui.follow_panel): the double cover of an object's rotation path,
and quaternion flips found and fixed, on animation written and read by Blender's glTF add-on."""

import json
import math
import struct

import addon_utils
import blf
import bpy
import numpy as np
import pytest
from mathutils import Euler, Quaternion

from qd_addon.blender import animation
from qd_addon.core import Demonstrator
from qd_addon.kinds import follower
from tests.addon.helpers import evaluated_vertices

AXIS = Quaternion((0.3, 0.2, 0.93), 1.0).axis  # a unit axis off the principal ones
PLANTED = (1, -1, -1, 1, 1, -1)  # the keys' signs: flips at keys 1, 3 and 5
KEY_FRAMES = (1, 11, 21, 31, 41, 51)


def linear(obj):
    for curve in animation.fcurve_collection(obj):
        for point in curve.keyframe_points:
            point.interpolation = "LINEAR"


def spinning_cube(scene, mode="XYZ", turns=2.0, frames=97):
    """A cube turning ``turns`` full turns about z at constant speed, in rotation mode ``mode``."""
    scene.frame_start, scene.frame_end = 1, frames
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    cube.rotation_mode = mode
    if mode == "QUATERNION":  # a key every 90 degrees, e^{n (pi/4) k}: each on the side of the one before
        step = int((frames - 1) // (4 * turns))
        for n in range(int(4 * turns) + 1):
            cube.rotation_quaternion = (math.cos(n * math.pi / 4), 0.0, 0.0, math.sin(n * math.pi / 4))
            cube.keyframe_insert("rotation_quaternion", frame=1 + n * step)
    for frame, angle in ((1, 0.0), (frames, 2 * math.pi * turns)) if mode != "QUATERNION" else ():
        if mode == "AXIS_ANGLE":
            cube.rotation_axis_angle = (angle, 0.0, 0.0, 1.0)
            cube.keyframe_insert("rotation_axis_angle", frame=frame)
        else:
            cube.rotation_euler = Euler((0.0, 0.0, angle), mode)
            cube.keyframe_insert("rotation_euler", frame=frame)
    linear(cube)
    return cube


def followers(scene):
    return [obj for obj in scene.objects if obj.qd.role == follower.ROLE]


def twist_degrees(belt, frame):
    return math.degrees(follower.state_at(belt, frame).twist)


@pytest.mark.parametrize("mode", ["XYZ", "ZXY", "AXIS_ANGLE", "QUATERNION"])
def test_the_belt_of_a_720_degree_spin_twists_fully_and_comes_back(empty_scene, mode):
    """Section 5.1: after 360 degrees a full twist, after 720 the automatic belt trick has untwisted it."""
    cube = spinning_cube(empty_scene, mode)
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(empty_scene)
    angles = np.radians(np.linspace(0.0, 720.0, 97))
    twists = [math.radians(twist_degrees(belt, frame)) for frame in range(1, 98)]
    if mode == "QUATERNION":  # linear keys every 90 degrees: not a constant speed, check the key frames
        angles, twists = angles[::12], twists[::12]
    np.testing.assert_allclose(twists, np.minimum(angles, 4 * math.pi - angles), atol=1e-4)
    assert cube.qd.role == "NONE"


def test_the_tag_turns_as_the_object_and_the_belt_is_the_demonstrators_fed_the_same(empty_scene):
    scene = empty_scene
    cube = spinning_cube(scene, "YZX", turns=1.5)
    cube.rotation_euler[0] = 0.4  # a tilted spin: the path misses -1
    cube.keyframe_insert("rotation_euler", index=0, frame=1)
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(scene)
    stand = belt.parent.matrix_world.to_quaternion()
    scene.frame_set(1)
    start = cube.matrix_world.to_quaternion().conjugated()
    rotations = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        tag = belt.qd.tag.matrix_world.to_quaternion()
        turned = cube.matrix_world.to_quaternion() @ start
        assert abs(tag.dot(turned @ stand)) == pytest.approx(1.0, abs=1e-6), frame
        rotations.append(stand.conjugated() @ turned @ stand)
    assert follower.state_at(belt, 1).twist == 0.0
    demonstrator = Demonstrator()
    for frame, (before, after) in enumerate(zip(rotations, rotations[1:]), start=2):
        if before.dot(after) < 0:
            after.negate()
        rotations[frame - 1] = after
        demonstrator.multiply_by(tuple(before.conjugated() @ after))
        np.testing.assert_allclose(follower.state_at(belt, frame).w, demonstrator.w, atol=1e-5)  # float32 rotations


def test_scrubbing_backwards_draws_the_belt_playing_forwards_drew(empty_scene):
    scene = empty_scene
    spinning_cube(scene, "XYZ")
    bpy.ops.qd.attach_belt()
    (belt,) = followers(scene)
    forwards = {}
    for frame in range(1, 98):
        scene.frame_set(frame)
        forwards[frame] = evaluated_vertices(belt)
    for frame in (97, 60, 49, 20, 3, 77):
        scene.frame_set(frame)
        np.testing.assert_array_equal(evaluated_vertices(belt), forwards[frame])


def test_world_rotation_includes_the_parent_and_local_does_not(empty_scene):
    scene = empty_scene
    cube = spinning_cube(scene, "XYZ", turns=0.25, frames=25)
    cube.location = (1.0, 2.0, 3.0)
    bpy.ops.object.empty_add()
    parent = bpy.context.active_object
    parent.rotation_euler = (0.0, math.pi / 2, 0.0)
    cube.parent = parent
    bpy.context.view_layer.objects.active = cube
    for space in ("WORLD", "LOCAL"):
        bpy.context.view_layer.objects.active = cube
        assert bpy.ops.qd.attach_belt(space=space, placement="ORIGIN") == {"FINISHED"}
    world, local = sorted(followers(scene), key=lambda belt: belt.qd.follow_space, reverse=True)
    scene.frame_set(1)
    starts = (cube.matrix_world.to_quaternion(), cube.matrix_basis.to_quaternion())
    scene.frame_set(25)
    stand = world.parent.matrix_world.to_quaternion()
    for belt, rotation, start in zip((world, local), (cube.matrix_world, cube.matrix_basis), starts):
        expected = rotation.to_quaternion() @ start.conjugated() @ stand
        assert abs(belt.qd.tag.matrix_world.to_quaternion().dot(expected)) == pytest.approx(1.0, abs=1e-6)
    assert tuple(world.parent.matrix_world.translation) == pytest.approx(tuple(cube.matrix_world.translation))


def test_a_pose_bone_is_followed_and_the_belt_is_at_the_objects_scale(empty_scene):
    scene = empty_scene
    scene.frame_start, scene.frame_end = 1, 49
    bpy.ops.object.armature_add()
    armature = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    bone = armature.pose.bones[0]
    bone.rotation_mode = "QUATERNION"
    for frame, n in ((1, 0), (13, 1), (25, 2), (37, 3), (49, 4)):
        bone.rotation_quaternion = (math.cos(n * math.pi / 4), math.sin(n * math.pi / 4), 0.0, 0.0)
        bone.keyframe_insert("rotation_quaternion", frame=frame)
    linear(armature)
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(scene)
    assert belt.qd.follow_bone == bone.name
    assert twist_degrees(belt, 49) == pytest.approx(360.0, abs=1e-3)
    assert tuple(belt.parent.scale) == pytest.approx((bone.length,) * 3)


def test_a_follower_is_baked_for_a_blender_without_the_add_on(empty_scene):
    from qd_addon.pipeline import bake

    spinning_cube(empty_scene, "XYZ", frames=25)
    bpy.ops.qd.attach_belt()
    (belt,) = followers(empty_scene)
    expected = {}
    for frame in (1, 13, 25):
        empty_scene.frame_set(frame)
        expected[frame] = evaluated_vertices(belt)
    bake.bake_scene(empty_scene)
    assert belt.qd.role == "NONE" and len(belt.data.shape_keys.key_blocks) == 26
    for frame in (25, 13, 1):
        empty_scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(belt), expected[frame], atol=1e-6)


@pytest.mark.parametrize("pose", [False, True])
def test_after_attach_belt_the_new_belt_is_selected_and_active(empty_scene, pose):
    """The panel then shows the belt's source and Update Belt Path, not Attach Belt again; from
    Pose Mode the armature is left in Object Mode, the belt an object of its own."""
    from qd_addon.ui import follow_panel

    if pose:
        bpy.ops.object.armature_add()
        bpy.ops.object.mode_set(mode="POSE")
    else:
        spinning_cube(empty_scene, frames=25)
    source = bpy.context.active_object
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(empty_scene)
    assert bpy.context.active_object == belt and bpy.context.selected_objects == [belt]
    assert bpy.context.mode == "OBJECT" and source.mode == "OBJECT"
    assert follow_panel.follower_of(bpy.context.active_object) == belt
    assert not bpy.ops.qd.attach_belt.poll()  # the panel offers it no more


def test_attach_without_an_object_of_ones_own_reports_and_adds_nothing(empty_scene):
    assert not bpy.ops.qd.attach_belt.poll()
    bpy.ops.qd.add_demonstrator()
    count = len(bpy.data.objects)
    assert not bpy.ops.qd.attach_belt.poll()
    assert len(bpy.data.objects) == count


# --- flips, on glTF files written and read by Blender's own glTF add-on -------------------


@pytest.fixture(scope="module")
def gltf():
    addon_utils.enable("io_scene_gltf2", default_set=False)
    assert hasattr(bpy.ops.import_scene, "gltf")


def keyed_with_flips(owner, path_owner, data_path="rotation_quaternion"):
    """Key a turn about AXIS by 1 radian a key, each key's sign as PLANTED: the rotations."""
    rotations = []
    for frame, sign, n in zip(KEY_FRAMES, PLANTED, range(len(KEY_FRAMES))):
        q = Quaternion(AXIS, 0.6 * n)  # below pi: mathutils wraps larger angles, flipping the sign
        rotations.append(q)
        path_owner.rotation_quaternion = [sign * c for c in q]
        owner.keyframe_insert(data_path, frame=frame)
    return rotations


def flipped_cube():
    """A cube keyed with PLANTED flips, linear (the glTF exporter then writes a LINEAR sampler)."""
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    cube.rotation_mode = "QUATERNION"
    keyed_with_flips(cube, cube)
    linear(cube)
    return cube


def glb_rotations(path):
    """The rotation samples (n, 4), w first, of the first rotation channel in a .glb, decoded here."""
    with open(path, "rb") as file:
        data = file.read()
    length = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20 : 20 + length])
    binary = data[20 + length + 8 :]
    (animation_,) = document["animations"]
    channel = next(c for c in animation_["channels"] if c["target"]["path"] == "rotation")
    accessor = document["accessors"][animation_["samplers"][channel["sampler"]]["output"]]
    view = document["bufferViews"][accessor["bufferView"]]
    start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    xyzw = np.frombuffer(binary, dtype="<f4", count=4 * accessor["count"], offset=start).reshape(-1, 4)
    return xyzw[:, [3, 0, 1, 2]]


def key_values(obj, data_path="rotation_quaternion"):
    curves = sorted(
        (c for c in animation.fcurve_collection(obj) if c.data_path == data_path), key=lambda c: c.array_index
    )
    return np.array([[point.co[1] for point in curve.keyframe_points] for curve in curves]).T


def blender_axes(file_quaternions):
    """glTF's Y-up (w, x, y, z) in Blender's Z-up: (w, x, -z, y)."""
    w, x, y, z = np.asarray(file_quaternions).T
    return np.stack([w, x, -z, y], axis=1)


def test_the_fix_agrees_with_the_gltf_exporters_and_importers_own(empty_scene, gltf, tmp_path):
    """Blender's glTF add-on makes quaternion keys continuous on the way out and again on the way
    in (the fix for glTF-Blender-IO #254): two independent references for ours."""
    cube = flipped_cube()
    path = str(tmp_path / "flips.glb")
    bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", export_force_sampling=False)
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"}
    flips = empty_scene.qd_flips
    assert [(flip.before, flip.frame, flip.far_side) for flip in flips] == [
        (KEY_FRAMES[n - 1], KEY_FRAMES[n], True) for n in (1, 3, 5)
    ]
    assert all(flip.turn > math.pi for flip in flips)
    assert bpy.ops.qd.make_quaternion_continuous() == {"FINISHED"}
    fixed = key_values(cube)
    np.testing.assert_allclose(fixed, blender_axes(glb_rotations(path)), atol=1e-6)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    imported = bpy.context.selected_objects[0]
    np.testing.assert_allclose(fixed, key_values(imported), atol=1e-6)
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"} and len(bpy.context.scene.qd_flips) == 0


def interpolated_turns(obj, data_path="rotation_quaternion"):
    """The angle each segment between keys turns, from the F-curves evaluated at 64 points a
    segment and mathutils' dot products (2 acos(q . q') between neighbours, signs counted)."""
    curves = sorted(
        (c for c in animation.fcurve_collection(obj) if c.data_path == data_path), key=lambda c: c.array_index
    )
    frames = [point.co[0] for point in curves[0].keyframe_points]
    turns = []
    for first, last in zip(frames, frames[1:]):
        samples = [
            Quaternion([curve.evaluate(f) for curve in curves]).normalized() for f in np.linspace(first, last, 65)
        ]
        turns.append(sum(2 * math.acos(min(1.0, a.dot(b))) for a, b in zip(samples, samples[1:])))
    return turns


@pytest.mark.parametrize("interpolation", ["LINEAR", "BEZIER"])
def test_after_the_fix_every_key_is_the_same_rotation_and_no_segment_turns_past_180(empty_scene, interpolation):
    scene = empty_scene
    cube = flipped_cube()
    for curve in animation.fcurve_collection(cube):
        for point in curve.keyframe_points:
            point.interpolation = interpolation
    before = []
    for frame in KEY_FRAMES:
        scene.frame_set(frame)
        before.append(cube.matrix_world.copy())
    assert max(interpolated_turns(cube)) > math.pi
    assert bpy.ops.qd.make_quaternion_continuous() == {"FINISHED"}
    for frame, matrix in zip(KEY_FRAMES, before):
        scene.frame_set(frame)
        assert max(abs(a - b) for row_a, row_b in zip(cube.matrix_world, matrix) for a, b in zip(row_a, row_b)) < 1e-6
    assert max(interpolated_turns(cube)) < math.pi
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"} and len(scene.qd_flips) == 0


def test_bones_flips_in_pose_mode_only_the_selected(empty_scene):
    bpy.ops.object.armature_add()
    armature = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    second = armature.data.edit_bones.new("Second")
    second.head, second.tail = (1, 0, 0), (1, 0, 1)
    bpy.ops.object.mode_set(mode="POSE")
    for bone in armature.pose.bones:
        bone.rotation_mode = "QUATERNION"
        keyed_with_flips(armature, bone, f'pose.bones["{bone.name}"].rotation_quaternion')
    for bone in armature.pose.bones:  # selection moved from Bone to PoseBone in Blender 5.0
        (bone if "select" in bone.bl_rna.properties else armature.data.bones[bone.name]).select = bone.name == "Second"
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"}
    assert {(flip.bone, flip.frame) for flip in empty_scene.qd_flips} == {("Second", KEY_FRAMES[n]) for n in (1, 3, 5)}
    assert bpy.ops.qd.make_quaternion_continuous() == {"FINISHED"}
    assert max(interpolated_turns(armature, 'pose.bones["Second"].rotation_quaternion')) < math.pi
    assert max(interpolated_turns(armature, 'pose.bones["Bone"].rotation_quaternion')) > math.pi


def test_a_key_missing_on_one_curve_is_refused_and_nothing_changes(empty_scene):
    cube = flipped_cube()
    x_curve = next(c for c in animation.fcurve_collection(cube) if c.array_index == 1)
    x_curve.keyframe_points.remove(x_curve.keyframe_points[1])
    before = {
        (c.array_index, n): tuple(p.co)
        for c in animation.fcurve_collection(cube)
        for n, p in enumerate(c.keyframe_points)
    }
    with pytest.raises(RuntimeError, match="frame 11 is not on all four"):
        bpy.ops.qd.make_quaternion_continuous()
    after = {
        (c.array_index, n): tuple(p.co)
        for c in animation.fcurve_collection(cube)
        for n, p in enumerate(c.keyframe_points)
    }
    assert after == before


def test_the_flip_list_jumps_between_the_keys(empty_scene):
    flipped_cube()
    bpy.ops.qd.find_quaternion_flips()
    assert bpy.ops.qd.jump_to_flip(index=1) == {"FINISHED"}
    assert empty_scene.frame_current == (KEY_FRAMES[2] + KEY_FRAMES[3]) // 2
    with pytest.raises(RuntimeError, match="No flip 9"):
        bpy.ops.qd.jump_to_flip(index=9)


def test_the_graph_editors_channel_menu_offers_the_fix(empty_scene):
    from qd_addon.ui import follow_panel

    assert follow_panel.menu_channel in bpy.types.GRAPH_MT_channel._dyn_ui_initialize()


def test_the_fix_is_undone_by_blenders_undo(empty_scene):
    bpy.ops.ed.undo_push(message="start")
    name = flipped_cube().name  # undo replaces the Python objects: look it up again by name
    bpy.ops.ed.undo_push(message="keyed")
    keyed = key_values(bpy.data.objects[name])
    assert bpy.ops.qd.make_quaternion_continuous("EXEC_DEFAULT", True) == {"FINISHED"}
    assert not np.array_equal(key_values(bpy.data.objects[name]), keyed)
    bpy.ops.ed.undo()
    np.testing.assert_array_equal(key_values(bpy.data.objects[name]), keyed)


def test_a_saved_follower_draws_the_same_belt_after_loading(empty_scene, tmp_path):
    spinning_cube(empty_scene, "XYZ", frames=49)
    bpy.ops.qd.attach_belt()
    empty_scene.frame_set(30)
    (belt,) = followers(empty_scene)
    drawn = evaluated_vertices(belt)
    path = str(tmp_path / "follower.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    scene = bpy.context.scene
    scene.frame_set(1)
    scene.frame_set(30)
    (belt,) = followers(scene)
    np.testing.assert_allclose(evaluated_vertices(belt), drawn, atol=1e-6)


def test_a_changed_animation_is_noticed_and_sampled_again(empty_scene):
    from qd_addon import follow_updates

    cube = spinning_cube(empty_scene, "XYZ", turns=1.0, frames=49)
    bpy.ops.qd.attach_belt()
    (belt,) = followers(empty_scene)
    empty_scene.frame_set(49)
    assert not follow_updates.is_stale(empty_scene, belt)
    assert twist_degrees(belt, 49) == pytest.approx(360.0, abs=1e-3)
    curve = next(c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_euler" and c.array_index == 2)
    curve.keyframe_points[-1].co[1] = 4 * math.pi  # now two full turns
    curve.update()
    empty_scene.frame_set(48)
    assert follow_updates.is_stale(empty_scene, belt)
    assert follow_updates.resample_stale() is None  # no window plays the animation: done at once
    assert not follow_updates.is_stale(empty_scene, belt)
    assert twist_degrees(belt, 25) == pytest.approx(360.0, abs=1e-3)
    assert twist_degrees(belt, 49) == pytest.approx(0.0, abs=1e-3)


def half_turn_parent(scene, last=49):
    """An empty at the origin turning about x from 0 (frame 1) to 180 degrees (frame ``last``)."""
    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    for frame, angle in ((1, 0.0), (last, math.pi)):
        empty.rotation_euler = (angle, 0.0, 0.0)
        empty.keyframe_insert("rotation_euler", frame=frame)
    linear(empty)
    return empty


def last_key_to_one_turn(cube, scene):
    """The issue's edit: the last key from 720 to 360 degrees (the same rotation at frame 49)."""
    curve = next(c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_euler" and c.array_index == 2)
    curve.keyframe_points[-1].co[1] = 2 * math.pi
    curve.update()


def limit_that_frame_49_keeps(cube, scene):
    """A constraint that leaves frame 49's rotation (identity) as it was, and not frame 25's."""
    limit = cube.constraints.new("LIMIT_ROTATION")
    limit.use_limit_z, limit.min_z, limit.max_z = True, -0.5, 0.5


def parent_still_at_frame_1(cube, scene):
    """A parent whose own rotation is the identity at frame 1, not later."""
    empty = half_turn_parent(scene)
    bpy.context.view_layer.objects.active = cube
    cube.parent = empty


def keys_of_the_parent(cube, scene):
    """The parent's last key from 180 to 360 degrees: the same rotation at frame 1."""
    curve = next(c for c in animation.fcurve_collection(cube.parent) if c.data_path == "rotation_euler")
    curve.keyframe_points[-1].co[1] = 2 * math.pi
    curve.update()


def stored_rotation(belt, frame):
    start = 4 * (frame - belt[follower.FIRST])
    return Quaternion(belt[follower.PATH][start : start + 4])


@pytest.mark.parametrize(
    "edit, frame, parented",
    [
        (last_key_to_one_turn, 49, False),
        (limit_that_frame_49_keeps, 49, False),
        (parent_still_at_frame_1, 1, False),
        (keys_of_the_parent, 1, True),
    ],
)
@pytest.mark.parametrize("noticed_by", ["edit", "frame change"])
def test_an_edit_that_leaves_the_current_rotation_as_it_was_is_noticed(empty_scene, edit, frame, parented, noticed_by):
    """Keys, constraints and parents: an edit of any marks the follower stale, also when the
    rotation at the current frame (all that the check compared before) is unchanged; noticed
    after the edit (Blender's depsgraph update) or at the next frame change, whichever comes
    first. Sampled again, the path is the edited one (at frame 13, where the edit shows)."""
    from qd_addon import follow_updates

    scene = empty_scene
    cube = spinning_cube(scene, "XYZ", turns=2.0, frames=49)
    if parented:
        cube.parent = half_turn_parent(scene)
        bpy.context.view_layer.objects.active = cube
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(scene)
    scene.frame_set(frame)
    before = cube.matrix_world.to_quaternion()
    edit(cube, scene)
    if noticed_by == "edit":
        bpy.context.view_layer.update()
    else:
        scene.frame_set(frame)
    assert abs(before.dot(cube.matrix_world.to_quaternion())) == pytest.approx(1.0, abs=1e-6)  # unchanged here
    assert follow_updates.is_stale(scene, belt)
    scene.frame_set(13)
    edited = cube.matrix_world.to_quaternion()
    assert abs(stored_rotation(belt, 13).dot(edited)) < 0.99  # the edit shows at frame 13
    assert follow_updates.resample_stale() is None
    assert abs(stored_rotation(belt, 13).dot(edited)) == pytest.approx(1.0, abs=1e-6)
    assert not follow_updates.is_stale(scene, belt)


def test_frame_changes_selections_and_animated_settings_leave_a_follower_fresh(empty_scene):
    """What changes no path marks no follower stale: scrubbing, selecting, a constraint's keyed
    influence (its keys count, not its value at the frame)."""
    from qd_addon import follow_updates

    scene = empty_scene
    cube = spinning_cube(scene, "XYZ", turns=2.0, frames=49)
    limit = cube.constraints.new("LIMIT_ROTATION")
    limit.use_limit_x = True
    for frame, influence in ((1, 0.0), (49, 1.0)):
        limit.influence = influence
        cube.keyframe_insert(f'constraints["{limit.name}"].influence', frame=frame)
    assert bpy.ops.qd.attach_belt() == {"FINISHED"}
    (belt,) = followers(scene)
    for frame in (1, 13, 30, 49, 7):
        scene.frame_set(frame)
        cube.select_set(frame % 2 == 0)
        bpy.context.view_layer.update()
        assert not follow_updates.is_stale(scene, belt), frame


def test_a_new_file_forgets_the_stale_followers_of_the_file_before(empty_scene):
    """Stale followers are known by name: a new file's follower of the same names is not stale."""
    from qd_addon import follow_updates

    def stale_follower(scene):
        cube = spinning_cube(scene, "XYZ", turns=1.0, frames=49)
        bpy.ops.qd.attach_belt()
        (belt,) = followers(scene)
        curve = next(c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_euler")
        curve.keyframe_points[-1].co[1] += math.pi
        curve.update()
        scene.frame_set(48)
        return belt

    belt = stale_follower(empty_scene)
    assert follow_updates.is_stale(empty_scene, belt)
    names = empty_scene.name, belt.name
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    spinning_cube(scene, "XYZ", turns=1.0, frames=49)
    bpy.ops.qd.attach_belt()
    (belt,) = followers(scene)
    scene.frame_set(49)
    assert (scene.name, belt.name) == names and not follow_updates.is_stale(scene, belt)


def recorded(draw_function):
    """The calls a draw function makes on a recording layout (the bpy module has no window)."""
    import types

    from tests.addon.test_panel import RecordingLayout

    calls = []
    draw_function(types.SimpleNamespace(layout=RecordingLayout(calls)), bpy.context)
    return calls


def check_icons_and_operators(calls):
    """Every icon is one this Blender has, every operator one that is registered."""
    known = bpy.types.UILayout.bl_rna.functions["operator"].parameters["icon"].enum_items.keys()
    icons = [kwargs["icon"] for _, _, kwargs in calls if isinstance(kwargs, dict) and "icon" in kwargs]
    assert icons and all(icon in known for icon in icons), icons
    for name, args, _ in calls:
        if name == "operator":
            module, operator = args[0].split(".")
            getattr(getattr(bpy.ops, module), operator).get_rna_type()  # KeyError if not registered


def test_the_panel_lists_each_flip_with_a_jump_to_it(empty_scene):
    from qd_addon.ui import follow_panel

    flipped_cube()
    bpy.ops.qd.find_quaternion_flips()
    calls = recorded(follow_panel.QD_PT_follow.draw)
    operators = [args[0] for name, args, _ in calls if name == "operator"]
    assert (
        operators
        == ["qd.attach_belt", "qd.find_quaternion_flips", "qd.make_quaternion_continuous"] + ["qd.jump_to_flip"] * 3
    )
    assert [value for name, attribute, value in calls if name == "set" and attribute == "index"] == [0, 1, 2]
    rows = [kwargs["text"] for name, args, kwargs in calls if name == "operator" and args[0] == "qd.jump_to_flip"]
    assert rows[0] == "Cube  1-11  far side 326\u00b0"  # 0.6 rad apart, the long way: 360 - 34.4 degrees
    check_icons_and_operators(calls)
    check_icons_and_operators(recorded(follow_panel.menu_channel))


def test_a_followers_panel_names_its_source_and_says_when_it_is_stale(empty_scene):
    from qd_addon.ui import follow_panel

    cube = spinning_cube(empty_scene, "XYZ", turns=1.0, frames=25)
    bpy.ops.qd.attach_belt()
    (belt,) = followers(empty_scene)
    bpy.context.view_layer.objects.active = belt
    calls = recorded(follow_panel.QD_PT_follow.draw)
    assert [args[1] for name, args, _ in calls if name == "prop"] == ["follow_source", "follow_space"]
    check_icons_and_operators(calls)
    next(c for c in animation.fcurve_collection(cube) if c.array_index == 2).keyframe_points[-1].co[1] = 1.0
    empty_scene.frame_set(24)
    labels = [kwargs.get("text") for name, _, kwargs in recorded(follow_panel.QD_PT_follow.draw) if name == "label"]
    assert " ".join(labels).split() == "The animation changed: the belt follows when playback stops".split()
    blf.size(0, 11)
    assert max(blf.dimensions(0, label)[0] for label in labels) <= 215  # the room in the sidebar (test_panel.ROOM)


def test_a_constraint_turns_the_world_belt_and_not_the_local_one(empty_scene):
    scene = empty_scene
    scene.frame_start, scene.frame_end = 1, 25
    target = half_turn_parent(scene, last=25)
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    cube.constraints.new("COPY_ROTATION").target = target
    for space in ("WORLD", "LOCAL"):
        bpy.context.view_layer.objects.active = cube
        assert bpy.ops.qd.attach_belt(space=space) == {"FINISHED"}
    twists = {belt.qd.follow_space: twist_degrees(belt, 25) for belt in followers(scene)}
    assert twists == pytest.approx({"WORLD": 180.0, "LOCAL": 0.0}, abs=1e-3)


def test_a_path_too_long_for_the_demonstrator_is_refused_and_adds_nothing(empty_scene, monkeypatch):
    from qd_addon.core import demonstrator

    spinning_cube(empty_scene, "XYZ", frames=25)
    monkeypatch.setattr(demonstrator, "MAX_STEPS", 50)  # two full turns take more steps than this
    count = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="the rotation path could take up to"):
        bpy.ops.qd.attach_belt()
    assert len(bpy.data.objects) == count


# --- degenerate keys: q and -q, keys that are no rotation, the largest floats, flips stored bad ---


def keyed_cube(quaternions, interpolation="BEZIER"):
    """A cube keyed with ``quaternions`` (w, x, y, z), ten frames apart from frame 1, written
    straight into the F-curves (mathutils would normalise them)."""
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    cube.rotation_mode = "QUATERNION"
    cube.keyframe_insert("rotation_quaternion", frame=1)
    curves = sorted(
        (c for c in animation.fcurve_collection(cube) if c.data_path == "rotation_quaternion"),
        key=lambda c: c.array_index,
    )
    for curve in curves:
        curve.keyframe_points.clear()
        for n, q in enumerate(quaternions):
            point = curve.keyframe_points.insert(1 + 10 * n, q[curve.array_index])
            point.interpolation = interpolation
        curve.update()
    return cube


def key_points(obj):
    """Every key of every F-curve as it is, (value, both handles), as text: to compare before and
    after (a NaN reads as itself)."""
    return repr(
        [
            [(tuple(p.co), tuple(p.handle_left), tuple(p.handle_right)) for p in curve.keyframe_points]
            for curve in animation.fcurve_collection(obj)
        ]
    )


GENERAL = tuple(Quaternion(AXIS, 2.0))  # off every principal axis


@pytest.mark.parametrize(
    "keys",
    [
        [(1, 0, 0, 0), (-1, 0, 0, 0)],  # 1 to -1: a full turn keyed in quaternions
        [(0, 0, 0, 1), (0, 0, 0, -1)],  # k to -k
        [GENERAL, tuple(-c for c in GENERAL)],  # any q to -q
        [(1, 0, 0, 0), (-1, 0, 0, 0), (1, 0, 0, 0)],  # and back
    ],
    ids=["1 to -1", "k to -k", "q to -q", "1 to -1 to 1"],
)
@pytest.mark.parametrize("interpolation", ["LINEAR", "BEZIER"])
def test_keys_q_and_minus_q_are_found_as_full_turns_and_fixed(empty_scene, keys, interpolation):
    cube = keyed_cube(keys, interpolation)
    before = []
    for n in range(len(keys)):
        empty_scene.frame_set(1 + 10 * n)
        before.append(cube.matrix_world.copy())
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"}
    flips = [(flip.before, flip.frame, flip.far_side) for flip in empty_scene.qd_flips]
    assert flips == [(1 + 10 * n, 11 + 10 * n, True) for n in range(len(keys) - 1)]
    first, second = Quaternion(keys[0]), Quaternion(keys[1])
    assert first.dot(second) == pytest.approx(-1.0)  # mathutils: the far side, yet one rotation
    assert max(abs(a - b) for u, v in zip(first.to_matrix(), second.to_matrix()) for a, b in zip(u, v)) < 1e-6
    # the components pass through zero half-way: a whole turn on S^3, at once
    assert all(flip.turn == pytest.approx(2 * math.pi, abs=1e-4) for flip in empty_scene.qd_flips)
    assert bpy.ops.qd.make_quaternion_continuous() == {"FINISHED"}
    values = key_values(cube)
    np.testing.assert_allclose(values, [keys[0]] * len(keys), atol=1e-7)  # each key now on the first's side
    for n, matrix in enumerate(before):
        empty_scene.frame_set(1 + 10 * n)
        assert max(abs(a - b) for row_a, row_b in zip(cube.matrix_world, matrix) for a, b in zip(row_a, row_b)) < 1e-6
    assert bpy.ops.qd.find_quaternion_flips() == {"FINISHED"} and len(empty_scene.qd_flips) == 0


NO_ROTATION = {  # an F-curve stores inf and the largest double as the largest float, a rotation
    "zero": (0.0, 0.0, 0.0, 0.0),
    "minus zero": (-0.0, -0.0, -0.0, -0.0),
    "NaN": (math.nan, 0.0, 0.0, 0.0),
    "NaN in z": (0.0, 0.0, 1.0, math.nan),
}


@pytest.mark.parametrize("bad", sorted(NO_ROTATION))
@pytest.mark.parametrize("operator", ["find_quaternion_flips", "make_quaternion_continuous"])
def test_a_key_that_is_no_rotation_is_reported_by_its_frame_and_nothing_changes(empty_scene, bad, operator):
    cube = keyed_cube([(1, 0, 0, 0), (-0.6, 0.8, 0, 0), NO_ROTATION[bad], (0, 0, 1, 0)])
    empty_scene.qd_flips.add().frame = 7.0  # a list from before: kept as it is
    keys = key_points(cube)
    with pytest.raises(RuntimeError, match=r"Cube: the key at frame 21 is no rotation"):
        getattr(bpy.ops.qd, operator)()
    assert key_points(cube) == keys
    assert [flip.frame for flip in empty_scene.qd_flips] == [7.0]


@pytest.mark.parametrize(
    "big",
    [float(np.finfo(np.float32).max), -float(np.finfo(np.float32).max), math.inf, float(np.finfo(np.float64).max)],
    ids=["the largest float", "its negative", "inf", "the largest double"],  # the last two stored as the first
)
def test_keys_at_the_largest_float_are_fixed_with_every_rotation_kept_and_undone(empty_scene, big):
    bpy.ops.ed.undo_push(message="start")
    name = keyed_cube([(1, 0, 0, 0), (-0.6, 0.8, 0, 0), (big, 0, 0, 0), (-1, 0, 0, 0)]).name
    bpy.ops.ed.undo_push(message="keyed")
    keyed = key_values(bpy.data.objects[name])
    assert bpy.ops.qd.find_quaternion_flips("EXEC_DEFAULT", True) == {"FINISHED"}
    assert bpy.ops.qd.make_quaternion_continuous("EXEC_DEFAULT", True) == {"FINISHED"}
    fixed = key_values(bpy.data.objects[name])
    signs = np.sign(fixed[:, 0] * keyed[:, 0] + fixed[:, 1] * keyed[:, 1])
    np.testing.assert_array_equal(fixed, keyed * signs[:, None])  # each key its own rotation, some negated
    assert np.all(np.einsum("ij,ij->i", fixed[1:], fixed[:-1]) >= 0)  # each on the side of the one before
    bpy.ops.ed.undo()
    np.testing.assert_array_equal(key_values(bpy.data.objects[name]), keyed)


@pytest.mark.parametrize("stored", [math.nan, math.inf, -math.inf, 1e30])
def test_a_flip_stored_at_no_frame_is_reported_and_the_frame_stays(empty_scene, stored):
    flipped_cube()
    bpy.ops.qd.find_quaternion_flips()
    empty_scene.frame_set(5)
    empty_scene.qd_flips[1].frame = stored
    with pytest.raises(RuntimeError, match="Flip 1 lies between frames 21 and .*: find the flips again"):
        bpy.ops.qd.jump_to_flip(index=1)
    assert empty_scene.frame_current == 5
    assert bpy.ops.qd.jump_to_flip(index=2) == {"FINISHED"}  # the next works
