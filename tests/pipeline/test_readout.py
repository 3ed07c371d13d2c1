"""The movies' typeset readout and captions: Blender's evaluated glyph instances spell the state."""

import re

import bpy
import numpy as np
import pytest

from qd_addon.blender.materials import material
from qd_addon.pipeline import glyphs, readout_glyphs
from qd_addon.presentation import typeset
from tests.addon.helpers import paced_states

MINUS = "\u2212"


def instanced(text_object):
    """(line, x, character, style, scale, y) of each glyph Blender instances on a text, in reading
    order (line: the nearest baseline, from 0 at the top)."""
    found = []
    for instance in bpy.context.evaluated_depsgraph_get().object_instances:
        if instance.is_instance and instance.parent and instance.parent.original == text_object:
            local = text_object.matrix_world.inverted() @ instance.matrix_world
            character, style = glyphs.character_of(instance.object.original.name)
            y = local.translation.y
            found.append(
                (
                    round(-y / typeset.LINE_SPACING),
                    round(local.translation.x, 4),
                    character,
                    style,
                    round(local.to_scale().x, 3),
                    round(y, 4),
                )
            )
    return sorted(found)


def spelled(text_object):
    """The characters instanced on a text, each line's in order, blanks left out."""
    lines = {}
    for line, _, character, *_ in instanced(text_object):
        if character != " ":
            lines.setdefault(line, []).append(character)
    return ["".join(characters) for _, characters in sorted(lines.items())]


@pytest.fixture
def shown():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    return belt, readout_glyphs.attach(belt, bpy.context.scene, material("QD Readout", (0, 0, 0, 1)))


def test_the_readout_spells_the_quaternion_frame_by_frame(shown):
    belt, display = shown
    scene = bpy.context.scene
    bpy.ops.qd.run_program(program="-j")
    scene.frame_set(1)
    assert spelled(display) == ["q=+1.000+0.000i+0.000j+0.000k", "=e0u,anyaxisu"]
    scene.frame_set(scene.frame_end)
    assert spelled(display) == [f"q=+0.000+0.000i{MINUS}1.000j+0.000k", f"=e{MINUS}(\u03c0/2)j"]
    belt.qd.readout_angles = "degrees"  # the belt's setting, read at each frame
    scene.frame_set(scene.frame_end - 1)
    scene.frame_set(scene.frame_end)
    assert spelled(display) == [
        f"q=+0.000+0.000i{MINUS}1.000j+0.000k",
        f"=e(180.0\u00b0/2)(+0.000i{MINUS}1.000j+0.000k)",
    ]
    belt.qd.readout_angles = "radians"
    states = paced_states("-j")  # a state a frame from frame 1, by the core pacing
    for frame in (8, 16, 24):
        scene.frame_set(frame)
        numbers = re.findall(f"([+{MINUS}]?)(\\d\\.\\d{{3}})", spelled(display)[0][2:])
        values = [float(number) * (-1 if sign == MINUS else 1) for sign, number in numbers]
        np.testing.assert_allclose(values, states[frame - 1].q, atol=1.5e-3)


def test_the_readout_is_typeset_and_holds_still_without_gaps(shown):
    """Blender's instances: from frame to frame only the characters change, and the angle's
    point inside its field (four digits and a point); blanks only after the last glyph."""
    belt, display = shown
    belt.qd.readout_angles = "degrees"  # its angle's field has one width
    scene = bpy.context.scene
    bpy.ops.qd.run_program(program="i j")
    angle = slice(3, 8)  # after "=", "e", "(" on the second line
    places = None
    for frame in (5, 12, 20, 33, 40):
        scene.frame_set(frame)
        placed = instanced(display)
        second = [entry for entry in placed if entry[0] == 1]
        assert [entry[2] for entry in second[:3]] == ["=", "e", "("] and second[angle.stop][2] == "\u00b0"
        kept = [(line, x) for line, x, *_ in placed if not (line == 1 and entry_in(second[angle], line, x))]
        places = kept if places is None else places
        assert kept == places, frame
        shown = [entry for entry in placed if entry[2] != " "]
        assert all(entry[2] == " " for entry in placed[len(shown) :])  # instances come sorted: blanks last
    styles = {character: style for _, _, character, style, *_ in placed if character in "ijk"}
    assert styles == {"i": "bold", "j": "bold", "k": "bold"}
    degree = next(entry for entry in placed if entry[2] == "\u00b0")
    base = next(entry for entry in placed if entry[2] == "e")
    assert degree[0] == base[0] == 1 and degree[4] == pytest.approx(typeset.SCRIPT_SCALE)  # the exponent: smaller
    assert degree[5] - base[5] == pytest.approx(typeset.SCRIPT_RAISE, abs=1e-3)  # and raised


def entry_in(entries, line, x):
    return any(entry[0] == line and entry[1] == x for entry in entries)


def test_a_glyph_is_one_em_of_the_font():
    """DejaVu Sans's digits are 0.729 em tall (1493 of 2048 units) and 0.636 em wide apart."""
    collection = glyphs.glyph_collection(material("QD Readout", (0, 0, 0, 1)))
    zero = collection.objects[f"QD Glyph {typeset.GLYPH_SET.index(('0', 'regular')):03d}"]
    heights = [vertex.co.y for vertex in zero.data.vertices]
    assert max(heights) - min(heights) == pytest.approx(1493 / 2048 + 2 * 29 / 2048, abs=0.01)  # with overshoot
