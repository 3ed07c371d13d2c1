"""The movies' glyph readout: Blender's evaluated instances spell the belt's quaternion."""

import re

import bpy
import numpy as np

from qd_addon.materials import material
from scripts.qd_pipeline import readout
from tests.addon.helpers import expected_states


def instanced_glyphs(display):
    """The characters Blender instances on the readout, in slot order (blanks left out)."""
    glyph_of = {f"QD Glyph {n:03d}": c for n, c in enumerate(readout.CHARACTERS)}
    found = []
    for instance in bpy.context.evaluated_depsgraph_get().object_instances:
        if instance.is_instance and instance.parent and instance.parent.original == display:
            local = display.matrix_world.inverted() @ instance.matrix_world.translation
            found.append((-round(local.y, 3), round(local.x, 3), glyph_of[instance.object.original.name]))
    return "".join(c for _, _, c in sorted(found) if c != " ")


def test_the_readout_spells_the_quaternion_frame_by_frame():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    scene = bpy.context.scene
    display = readout.attach(belt, scene, material("QD Readout", (0, 0, 0, 1)))
    bpy.ops.qd.run_program(program="-j")
    states = expected_states("-j")  # one a frame from frame 1, by the core demonstrator
    scene.frame_set(1)
    assert readout.text_of(display) == "q = 1.000 + 0.000i + 0.000j + 0.000k\n    e^{(0.0\u00b0/2)(0.000i + 0.000j + 1.000k)}"
    scene.frame_set(scene.frame_end)
    assert readout.text_of(display) == "q = 0.000 + 0.000i - 1.000j + 0.000k\n    e^{(180.0\u00b0/2)(0.000i - 1.000j + 0.000k)}"
    for frame in (1, 20, 40, scene.frame_end):
        scene.frame_set(frame)
        shown = readout.text_of(display)
        assert instanced_glyphs(display) == shown.replace(" ", "").replace("\n", "")
        q_line = shown.split("\n")[0]
        numbers = [float(a.replace(" ", "")) for a in re.findall(r"([+-]? ?\d\.\d{3})", q_line.replace("q = ", "+"))]
        q = states[min(frame - 1, len(states) - 1)].q
        np.testing.assert_allclose(numbers, q, atol=1.5e-3)


def test_unknown_characters_are_blank_and_long_lines_are_cut():
    indices = readout.glyph_indices("q = \u00e9" + "1" * 60 + "\nk")
    assert indices[3] == 0 and indices[4] == 0  # the space and the unknown character
    assert list(indices[5:readout.COLUMNS]) == [readout.CHARACTERS.index("1")] * (readout.COLUMNS - 5)
    assert indices[readout.COLUMNS] == readout.CHARACTERS.index("k")
