"""Materials are shared by name, and a file saved with an older look is repainted."""

import bpy
import pytest

from qd_addon.blender import materials


def base_colour(mat):
    node = next(node for node in mat.node_tree.nodes if node.type == "BSDF_PRINCIPLED")
    return tuple(node.inputs["Base Color"].default_value)


def test_one_material_per_name():
    first = materials.material("QD Test", (0.2, 0.3, 0.4, 1.0))
    assert materials.material("QD Test", (0.2, 0.3, 0.4, 1.0)) == first
    assert sum(mat.name.startswith("QD Test") for mat in bpy.data.materials) == 1


def test_an_old_look_saved_in_a_file_is_repainted():
    """A material made by an older qd (no look stamp, another colour) takes the current look."""
    old = bpy.data.materials.new("QD Tag")
    if not getattr(old, "node_tree", None):  # Blender 4.x makes it on request
        old.use_nodes = True
    old.diffuse_color = (0.9, 0.9, 0.1, 1.0)
    mat = materials.material("QD Tag", (0.035, 0.012, 0.075, 1.0), roughness=0.7, specular=0.1)
    assert mat == old
    assert base_colour(mat) == pytest.approx((0.035, 0.012, 0.075, 1.0))
    assert tuple(mat.diffuse_color) == pytest.approx((0.035, 0.012, 0.075, 1.0))


def test_a_users_edit_of_the_current_look_is_kept():
    mat = materials.flat("QD Label", (0.9, 0.9, 0.9, 1.0))
    mat.diffuse_color = (1.0, 0.0, 0.0, 1.0)  # the user's own colour
    assert tuple(materials.flat("QD Label", (0.9, 0.9, 0.9, 1.0)).diffuse_color) == pytest.approx((1.0, 0.0, 0.0, 1.0))
    assert tuple(materials.flat("QD Label", (0.2, 0.2, 0.2, 1.0)).diffuse_color) == pytest.approx((0.2, 0.2, 0.2, 1.0))
