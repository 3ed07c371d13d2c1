"""Files saved by qd 0.1 (tests/data, made by that version) open and play with this one.

The files were made by qd 0.1 (commit eac5caa) under bpy 4.2, the oldest supported Blender, so
that every supported version reads them. qd 0.1 recorded an object's kind twice (``role`` and the flags ``is_belt`` and ``is_rig``);
now ``role`` alone says it. A live demonstrator, Dirac rig and paths display keep playing;
a baked belt (its flag off) is left to its shape keys.
"""

from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.blender import animation, lookup
from qd_addon.core import dirac
from qd_addon.kinds import dirac_rig
from tests.addon.helpers import evaluated_vertices, expected_states, ribbon

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture
def opened():
    def open_file(name):
        bpy.ops.wm.open_mainfile(filepath=str(DATA / name))
        return bpy.context.scene

    return open_file


def test_a_live_file_plays(opened):
    scene = opened("qd-0.1-live.blend")
    belt = lookup.belts(scene)[0]
    assert belt.qd.samples == 32
    scene.frame_set(50)  # "i j" was keyed from frame 1, a step a frame
    np.testing.assert_allclose(evaluated_vertices(belt), ribbon(belt.qd, expected_states("i j")[49].w), atol=2e-6)
    rig = next(o for o in scene.objects if o.qd.role == "DIRAC_RIG")
    settings = rig.qd_dirac
    belts = next(child for child in rig.children if child.qd.role == "DIRAC_BELTS")
    start = animation.fcurve_collection(rig).find("qd_dirac.t").keyframe_points[0].co[0]
    scene.frame_set(int(start) + 10)  # the spin was keyed over 20 frames: half way, t = 0.5
    points = dirac.slab_points(
        settings.count,
        settings.half_width,
        dirac_rig.THICKNESS * settings.half_width,
        settings.r0,
        settings.radial,
        settings.across,
    )  # the old strip rebuilt as a solid
    np.testing.assert_allclose(
        evaluated_vertices(belts), dirac.deform(points, "spin", 0.0, 0.5, settings.r0).reshape(-1, 3), atol=2e-6
    )
    assert [m.name for m in belts.data.materials] == [m.name for m in dirac_rig.belt_materials()]
    assert lookup.find_rig(belts) == rig
    display = next(o for o in scene.objects if o.qd.role == "PATHS")
    assert display.qd.paths_source == belt


def test_a_baked_file_is_left_to_its_shape_keys(opened):
    scene = opened("qd-0.1-baked.blend")
    assert lookup.belts(scene) == []  # the baked belt was migrated: no longer driven
    baked = next(o for o in scene.objects if o.name.startswith("QD Belt"))
    assert baked.qd.role == "NONE" and baked.data.shape_keys is not None
    for frame in (1, 6, 12):
        scene.frame_set(frame)
        np.testing.assert_allclose(evaluated_vertices(baked), ribbon(baked.qd, _baked_state(frame).w), atol=2e-6)
    assert not any(o.qd.role == "DIRAC_RIG" for o in scene.objects)  # a baked rig is not offered as a rig


def _baked_state(frame):
    """The state of the baked file's belt ("i" at 8 steps a frame from frame 1) at ``frame``."""
    states = expected_states("i")
    return states[min(8 * (frame - 1), len(states) - 1)]
