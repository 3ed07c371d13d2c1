"""The kinds of driven object: each satisfies the Kind protocol, and the handlers and the bake
loop over exactly them."""

import bpy

from qd_addon import handlers, kinds, properties
from qd_addon.kinds import demonstrator_rig, dirac_rig, follower, paths_display


def test_every_kind_satisfies_the_protocol_with_a_role_of_its_own():
    found = kinds.all_kinds()
    assert set(found) == {demonstrator_rig, dirac_rig, paths_display, follower}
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
