"""The kinds of driven object: each satisfies the Kind protocol, and the handlers and the bake
loop over exactly them."""

import ast
from pathlib import Path

import bpy
import numpy as np

from qd_addon import handlers, kinds, properties
from qd_addon.blender import belt_frame, roles
from qd_addon.kinds import ball_display, demonstrator_rig, dirac_rig, follower, paths_display
from tests.addon.helpers import evaluated_vertices


def test_every_kind_satisfies_the_protocol_with_a_role_of_its_own():
    found = kinds.all_kinds()
    assert set(found) == {demonstrator_rig, dirac_rig, paths_display, follower, ball_display}
    assert all(isinstance(kind, kinds.Kind) for kind in found)
    assert len({kind.ROLE for kind in found}) == len(found)
    assert {kind.ROLE for kind in found} <= {identifier for identifier, *_ in properties.ROLES}


def test_a_module_without_the_interface_is_not_a_kind():
    assert not isinstance(handlers, kinds.Kind)


def test_the_handlers_drive_each_kind(empty_scene):
    assert handlers.KINDS == kinds.all_kinds()
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert bpy.ops.qd.add_dirac_belts() == {"FINISHED"}
    found = handlers.driven(empty_scene)
    assert [len(found[kind.ROLE]) for kind in (demonstrator_rig, dirac_rig)] == [1, 1]


def test_each_kinds_mesh_shapes_are_the_vertices_blender_evaluates_once_the_frame_is_set(empty_scene):
    """``shape_state`` and ``mesh_shapes``, computed while the scene stays at frame 1, are the
    vertices of Blender's evaluated meshes at each frame once it is set: a belt, its frame's
    arrows, a follower's belt and a Dirac rig's belts, moving and held."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    belt.qd.show_frame = True
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    assert bpy.ops.qd.add_dirac_belts(count=4, r0=0.3) == {"FINISHED"}
    rig = next(obj for obj in empty_scene.objects if obj.qd.role == dirac_rig.ROLE)
    empty_scene.frame_set(1)
    assert bpy.ops.qd.dirac_belt_trick(frames=30) == {"FINISHED"}  # from frame 1
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    for frame, turn in ((1, 0.0), (40, 3.0)):
        cube.rotation_euler.z = turn
        cube.keyframe_insert("rotation_euler", index=2, frame=frame)
    empty_scene.frame_end = 60
    follows = follower.attach(bpy.context, cube)
    driven = [(demonstrator_rig, belt), (dirac_rig, rig), (follower, follows)]
    frames = [1, 9, 23, 30, 60]
    empty_scene.frame_set(1)
    expected = {
        frame: {
            shape.name: vertices
            for kind, obj in driven
            for shape, vertices in kind.mesh_shapes(obj, kind.shape_state(obj, frame)).items()
        }
        for frame in frames
    }
    assert empty_scene.frame_current == 1
    assert set(expected[1]) == {belt.name, belt_frame.find(belt).name, dirac_rig.parts(rig)[0].name, follows.name}
    for frame in frames:
        empty_scene.frame_set(frame)
        for name, vertices in expected[frame].items():
            assert vertices.dtype == np.float32
            assert np.array_equal(evaluated_vertices(bpy.data.objects[name]), vertices), (frame, name)
    for obj in (belt, dirac_rig.parts(rig)[0], follows):  # each moved
        assert not np.array_equal(expected[1][obj.name], expected[30][obj.name]), obj.name


def test_the_handlers_are_alike_for_every_kind():
    """No kind named in the handlers: what they do for one kind they do for all (the follower's
    check and the render stamp read the kinds' members)."""
    source = open(handlers.__file__).read()
    assert not [kind.__name__ for kind in kinds.all_kinds() if kind.__name__.rpartition(".")[2] in source]
    assert [kind for kind in kinds.all_kinds() if kind.STAMPED] == [demonstrator_rig]


def edit_mode(obj):
    """Put ``obj`` alone in Edit Mode."""
    for other in bpy.context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")


def test_an_object_is_not_refreshed_while_one_it_writes_is_in_edit_mode(empty_scene):
    """The Edit Mode rule (``kinds.being_edited``), alike for a belt with its frame's arrows and a
    Dirac rig: nothing of it refreshed while an object it writes is edited; an object it only
    moves (the tag, the inner object) is no hindrance."""
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    belt.qd.show_frame = True
    assert bpy.ops.qd.run_program(program="i") == {"FINISHED"}
    assert bpy.ops.qd.add_dirac_belts() == {"FINISHED"}
    rig = bpy.context.active_object
    empty_scene.frame_set(1)
    assert bpy.ops.qd.dirac_belt_trick() == {"FINISHED"}
    belts, inner, _ = dirac_rig.parts(rig)
    for edited, written, watched in (
        (belt_frame.find(belt), True, belt),
        (belts, True, belts),
        (belt.qd.tag, False, belt),
        (inner, False, belts),
    ):
        empty_scene.frame_set(1)
        before = evaluated_vertices(watched)
        edit_mode(edited)
        empty_scene.frame_set(20)
        bpy.ops.object.mode_set(mode="OBJECT")
        assert kinds.being_edited(demonstrator_rig, belt) is False
        unchanged = np.array_equal(evaluated_vertices(watched), before)
        assert unchanged == written, (edited.name, watched.name)


def test_the_roles_are_the_kinds_own_with_the_numbers_files_store():
    """``obj.qd.role``'s items come from the kinds, each number once and in order, each kind's ROLE
    among its own; the numbers are the ones qd 0.1 stored (its files open with the roles they had:
    ``test_saved_files``)."""
    items = properties.ROLES
    assert [number for *_, number in items] == list(range(len(items)))
    assert len({identifier for identifier, *_ in items}) == len(items)
    assert all(kind.ROLE in [identifier for identifier, *_ in kind.ROLES] for kind in kinds.all_kinds())
    enum = bpy.types.Object.bl_rna.properties["qd"].fixed_type.bl_rna.properties["role"]
    assert [(item.identifier, item.value) for item in enum.enum_items] == [(i, n) for i, _, _, n in items]
    stored = {"NONE": 0, "ROOT": 1, "BELT": 2, "TAG": 3, "PART": 4, "DIRAC_RIG": 5, "FOLLOWER": 13, "BALL_MARKER": 16}
    assert {identifier: number for identifier, *_, number in items if identifier in stored} == stored


def role_literals(source):
    """The string literals in ``source`` spelling a role identifier where no role is meant: none
    but the tag's shape "TAG" (``tag_shape``, its property and its comparisons) and GPU state."""
    identifiers = {value for name, value in vars(roles).items() if name.isupper()}
    tree = ast.parse(source)
    meant_otherwise = set()
    for node in ast.walk(tree):
        compared = isinstance(node, ast.Compare) and any(
            isinstance(side, ast.Attribute) and side.attr == "tag_shape" for side in (node.left, *node.comparators)
        )
        shape = isinstance(node, ast.AnnAssign) and getattr(node.target, "id", None) == "tag_shape"
        gpu = isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "blend_set"
        if compared or shape or gpu:
            meant_otherwise.update(id(inner) for inner in ast.walk(node))
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and node.value in identifiers and id(node) not in meant_otherwise
    ]


def test_each_role_is_named_once_in_roles_and_nowhere_spelled_out():
    """``obj.qd.role``'s identifiers are exactly ``blender.roles``' constants, and no module of
    the add-on spells one out: they all name it by the constant."""
    constants = {name: value for name, value in vars(roles).items() if name.isupper()}
    assert all(name == value for name, value in constants.items())
    assert sorted(identifier for identifier, *_ in properties.ROLES) == sorted(constants.values())
    package = Path(roles.__file__).parents[1]
    spelled = {
        str(path.relative_to(package)): found
        for path in sorted(package.rglob("*.py"))
        if path != Path(roles.__file__) and (found := role_literals(path.read_text(encoding="utf-8")))
    }
    assert spelled == {}


def test_role_literals_finds_a_role_spelled_out_but_not_the_tag_shape():
    source = """
belt.qd.role = "BELT"
if obj.qd.tag_shape == "TAG" and obj.qd.role in ("PART", roles.TAG):
    gpu.state.blend_set("NONE")
"""
    assert role_literals(source) == [(2, "BELT"), (3, "PART")]
