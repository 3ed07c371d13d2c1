"""The belt's frame along its spine (figure 8): arrows t, b, n where R(gamma(s)) puts t0, b0, n0."""

import bpy
import numpy as np
from mathutils import Quaternion, Vector

from qd_addon.blender import belt_frame
from qd_addon.core import belt as core_belt
from qd_addon.kinds import demonstrator_rig
from tests.addon.helpers import evaluated_vertices

START = {"t": (0, 0, 1), "b": (1, 0, 0), "n": (0, 1, 0)}  # section 4.2: t0 = k, b0 = i, n0 = j


def arrows(frame_object):
    """Each arrow's (base, tip) from the evaluated mesh, in the belt's frame: (stations, 3, 2, 3)."""
    template, _ = belt_frame.arrow_template()
    vertices = evaluated_vertices(frame_object).reshape(belt_frame.STATIONS, 3, len(template), 3)
    tip = int(np.argmax(template[:, 2]))
    base = np.nonzero(np.all(np.abs(template) < 1e-9, axis=1))[0][0]  # the centre of the shaft's base
    return np.stack([vertices[:, :, base], vertices[:, :, tip]], axis=2)


def test_the_arrows_follow_the_frame_along_the_spine(belt):
    bpy.ops.qd.run_program(program="i j")
    belt.qd.show_frame = True
    shown = belt_frame.find(belt)
    assert shown is not None and shown.parent == belt
    assert [m.name for m in shown.data.materials] == ["QD Axis k", "QD Axis i", "QD Axis j"]  # t, b, n
    samples, length = belt.qd.samples, belt.qd.length
    for frame in (1, 30, 61, bpy.context.scene.frame_end):
        bpy.context.scene.frame_set(frame)
        w = np.array(belt.qd.w)
        placed = arrows(shown)
        corners = evaluated_vertices(belt).reshape(samples, 4, 3)
        t, b, n = core_belt.frames(w, samples)
        for station, k in enumerate(belt_frame.stations(samples)):
            s = k / (samples - 1)
            angle = 2 * s * np.linalg.norm(w)  # gamma(s) = e^(s w) turns by 2 s |w| about w
            turn = Quaternion(Vector(w).normalized(), angle) if angle > 0 else Quaternion()
            for (_, start), (arrow_base, arrow_tip), core in zip(START.items(), placed[station], (t, b, n)):
                direction = (arrow_tip - arrow_base) / np.linalg.norm(arrow_tip - arrow_base)
                np.testing.assert_allclose(direction, np.array(turn @ Vector(start)), atol=1e-4)
                np.testing.assert_allclose(direction, core[k], atol=1e-4)  # the belt's float32 corners
                np.testing.assert_allclose(
                    np.linalg.norm(arrow_tip - arrow_base), belt_frame.ARROW_LENGTH * length, rtol=1e-4
                )
            top_middle = corners[k, :2].mean(axis=0)  # corners 0 and 1: the top face's edges (+n)
            np.testing.assert_allclose(placed[station, 0, 0], top_middle, atol=2e-5)  # on the top face
    np.testing.assert_allclose(
        placed[0, :, 1] - placed[0, :, 0], belt_frame.ARROW_LENGTH * length * np.array(list(START.values())), atol=2e-6
    )


def test_the_frame_is_baked_and_goes_when_switched_off(belt):
    bpy.ops.qd.run_program(program="k")
    belt.qd.show_frame = True
    shown = belt_frame.find(belt)
    assert shown in demonstrator_rig.bake_targets(belt)[0]
    belt.qd.show_frame = False
    assert belt_frame.find(belt) is None and not any(m.name.startswith("QD Belt Frame") for m in bpy.data.meshes)
    assert demonstrator_rig.bake_targets(belt)[0] == [belt]
