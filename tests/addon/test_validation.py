"""Values however they arrive (the interface, Python, ID properties): refused where the add-on
reads them, named in the report, and nothing changes: keys, frame, state and meshes."""

import math

import bpy
import numpy as np
import pytest

from qd_addon.blender import animation
from qd_addon.kinds import dirac_rig
from tests.addon.helpers import evaluated_vertices


def keyed(obj):
    return {
        (c.data_path, c.array_index): [tuple(p.co) for p in c.keyframe_points] for c in animation.fcurve_collection(obj)
    }


@pytest.fixture
def programmed(belt):
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    return belt


def refused(operator, report_names, **arguments):
    """Run an operator that must be refused; the report it gave."""
    with pytest.raises(RuntimeError, match=report_names):  # bpy raises the operator's error report
        operator(**arguments)


@pytest.mark.parametrize(
    "name, value, named",
    [
        ("s_max", 1e-9, "s_max"),
        ("epsilon", 1e-6, "epsilon"),
        ("multiply_seconds", 0.0, "multiply_seconds"),
        ("hold_seconds", math.nan, "hold_seconds"),
        ("trick_seconds", -1.0, "trick_seconds"),
        ("reset_seconds", math.inf, "reset_seconds"),
    ],
)
@pytest.mark.parametrize(
    "operator, arguments",
    [
        (bpy.ops.qd.multiply, {"axis": "i"}),
        (bpy.ops.qd.run_program, {"program": "k k"}),
        (bpy.ops.qd.reset, {}),
    ],
)
def test_a_setting_out_of_range_cancels_every_operator_and_keeps_the_keys(
    programmed, name, value, named, operator, arguments
):
    scene = bpy.context.scene
    programmed.qd[name] = value  # an ID property: the property's range is skipped
    before, frame = keyed(programmed), scene.frame_current
    refused(operator, named, **arguments)
    assert keyed(programmed) == before and scene.frame_current == frame
    programmed.qd[name] = {
        "s_max": 0.1,
        "epsilon": 0.02,
        "multiply_seconds": 1.5,
        "hold_seconds": 2.5,
        "trick_seconds": 5.0,
        "reset_seconds": 1.2,
    }[name]
    assert operator(**arguments) == {"FINISHED"}  # nothing was left broken


def test_the_belt_trick_with_a_tiny_s_max_is_refused_at_once(belt):
    bpy.ops.qd.run_program(program="k k")
    belt.qd["s_max"] = 1e-9
    before = keyed(belt)
    refused(bpy.ops.qd.belt_trick, "s_max")
    assert keyed(belt) == before


@pytest.mark.parametrize("value", [(math.nan, 0.0, 0.0), (math.inf, 0.0, 0.0), (0.0, -math.inf, 1.0)])
def test_a_geodesic_that_is_not_finite_is_refused_and_the_state_kept(belt, value, capsys):
    belt.qd.w = (0.0, 0.0, 1.0)
    vertices = evaluated_vertices(belt)
    belt.qd.w = value
    assert list(belt.qd.w) == [0.0, 0.0, 1.0]
    np.testing.assert_allclose(belt.qd.q, [math.cos(1.0), 0, 0, math.sin(1.0)], atol=1e-7)
    np.testing.assert_array_equal(evaluated_vertices(belt), vertices)
    assert "(w)" in capsys.readouterr().out


def test_a_quaternion_that_is_not_a_number_is_refused_and_a_huge_one_normalised(belt, capsys):
    belt.qd.w = (0.0, 0.5, 0.0)
    belt.qd.q = (math.nan, 0.0, 0.0, 0.0)
    assert "(q)" in capsys.readouterr().out
    np.testing.assert_allclose(belt.qd.w, [0.0, 0.5, 0.0], atol=1e-7)
    np.testing.assert_allclose(belt.qd.q, [math.cos(0.5), 0, math.sin(0.5), 0], atol=1e-7)
    belt.qd.q = (1e30, 0.0, 1e30, 0.0)  # finite: a quarter turn about j, whatever the scale
    np.testing.assert_allclose(belt.qd.w, [0.0, math.pi / 4, 0.0], atol=1e-6)


def test_a_shape_out_of_range_leaves_the_belt_as_it_was_and_names_the_setting(belt, capsys):
    scene = bpy.context.scene
    bpy.ops.qd.multiply(axis="k")
    scene.frame_set(30)
    vertices = evaluated_vertices(belt)
    belt.qd.half_width = 3e38  # through the interface or Python: clamped to the range
    assert belt.qd.half_width == pytest.approx(5.0)
    assert np.isfinite(evaluated_vertices(belt)).all()
    belt.qd.half_width = 0.06
    belt.qd["half_width"] = 3e38  # an ID property: refused where the handler reads it
    scene.frame_set(31)
    np.testing.assert_allclose(evaluated_vertices(belt), vertices, atol=2e-6)
    assert "half_width" in capsys.readouterr().out


def test_a_rig_with_a_nan_radius_keeps_its_belts(empty_scene, capsys):
    bpy.ops.qd.add_dirac_belts(count=2)
    rig = bpy.context.active_object
    bpy.ops.qd.dirac_spin(frames=10)
    belts = dirac_rig.parts(rig)[0]
    empty_scene.frame_set(5)
    vertices = evaluated_vertices(belts)
    rig.qd_dirac["r0"] = math.nan
    empty_scene.frame_set(6)
    np.testing.assert_array_equal(evaluated_vertices(belts), vertices)
    assert len(belts.data.vertices) == len(vertices) and "r0" in capsys.readouterr().out


@pytest.mark.parametrize(
    "name, value",
    [("s", 5.0), ("t", math.nan), ("r0", 0.0), ("count", 1000), ("half_width", -1.0), ("radial", 1)],
)
@pytest.mark.parametrize("operator", [bpy.ops.qd.dirac_belt_trick, bpy.ops.qd.dirac_unfurl, bpy.ops.qd.dirac_spin])
def test_a_rig_setting_out_of_range_cancels_every_dirac_operator_and_keys_nothing(
    empty_scene, capsys, name, value, operator
):
    bpy.ops.qd.add_dirac_belts(count=2)
    rig = bpy.context.active_object
    assert bpy.ops.qd.dirac_spin(frames=4) == {"FINISHED"}
    rig.qd_dirac[name] = value  # an ID property (a saved file, a script): the property's range is skipped
    before, frame, mode = keyed(rig), empty_scene.frame_current, rig.qd_dirac.mode
    capsys.readouterr()
    refused(operator, f"\\({name}\\)", frames=4)
    assert keyed(rig) == before and empty_scene.frame_current == frame and rig.qd_dirac.mode == mode
    assert "Traceback" not in capsys.readouterr().err
