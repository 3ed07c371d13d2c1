"""The N-panel's draw code runs against a recording layout (the bpy module has no window)."""

import math
import types

import blf
import bpy
import pytest

from qd_addon.core import binary_groups
from qd_addon.ui import panel


class RecordingLayout:
    """Stands in for bpy's UILayout: every call is recorded and returns another layout."""

    def __init__(self, calls):
        self.__dict__["calls"] = calls

    def __getattr__(self, name):
        def record(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return RecordingLayout(self.calls)

        return record

    def __setattr__(self, name, value):
        self.calls.append(("set", name, value))


def draw(panel_class):
    calls = []
    panel_class.draw(types.SimpleNamespace(layout=RecordingLayout(calls)), bpy.context)
    return calls


def texts(calls):
    return [kwargs.get("text", "") for name, _, kwargs in calls if name == "label"]


def operators(calls):
    return [args[0] for name, args, _ in calls if name == "operator"]


def test_without_a_demonstrator_the_panel_offers_to_add_one():
    assert operators(draw(panel.QD_PT_demonstrator)) == ["qd.add_demonstrator"]
    assert not panel.QD_PT_settings.poll(bpy.context)


#: What a label has in a box of the sidebar at a UI scale of 1, measured in the real binary
#: (Blender 5.2.2, UI scale 1.0417, the startup file's 292-pixel sidebar): a label 224 pixels wide
#: fits, 231 is cut: 224 / 1.0417 at a scale of 1.
ROOM = 215


def ui_width(text):
    """A label's width in pixels in the interface's font at its widget size (11 points, scale 1)."""
    blf.size(0, 11)
    return blf.dimensions(0, text)[0]


def test_the_panel_reads_the_state_at_a_glance(belt):
    """The readout as the movies print it (true minus signs, no braces), wrapped so that no line
    is cut at the sidebar's width, the twist, and at -1 that a belt trick is possible."""
    bpy.ops.qd.run_program(program="k k")
    calls = draw(panel.QD_PT_demonstrator)
    labels = texts(calls)
    joined = " ".join(labels)
    assert joined.startswith("q = \u22121.000 + 0.000") and "= e^(\u03c0u), any axis u" in joined
    belt.qd.readout_angles = "degrees"
    assert "e^((360.0\u00b0/2)(any axis))" in " ".join(texts(draw(panel.QD_PT_demonstrator)))
    assert "{" not in joined and "Twist 360.0\u00b0" in labels
    assert "At \u22121: a belt trick is possible" in labels
    assert max(ui_width(label) for label in labels) <= ROOM
    assert operators(calls).count("qd.multiply") == 6
    assert {"qd.reset", "qd.belt_trick", "qd.run_program", "qd.interactive", "qd.add_quaternion_paths"} <= set(
        operators(calls)
    )


def test_the_readout_box_keeps_one_height_in_every_state(belt):
    """At 1 ("any axis"), after i, at -1 (a belt trick possible), off the axes: the box has as
    many lines, and the buttons below it come after as many rows, so that a second click on the
    same spot hits the same button; no line is wider than the room."""
    shapes = set()
    for w in [(0, 0, 0), (math.pi / 2, 0, 0), (0, 0, math.pi), (-1.2, -0.8, -2.1), (0.3, 0.0, 0.0), (-math.pi, 0, 0)]:
        belt.qd.w = w
        calls = draw(panel.QD_PT_demonstrator)
        names = [name for name, _, _ in calls if name in ("label", "operator", "prop")]
        shapes.add(tuple(names[: names.index("operator")]))
        assert max(ui_width(label) for label in texts(calls)) <= ROOM, w
    assert len(shapes) == 1


def properties(calls):
    return [args[1] for name, args, _ in calls if name == "prop"]


#: Settings of ``obj.qd`` that no subpanel shows as a field: the role, the links and the state
#: another control sets (the tag, the sources a display or follower reads, the program and its
#: recording: the main panel's buttons; q and w, tag_shape: the State and Symmetry subpanels',
#: checked below).
NOT_SETTINGS = {"rna_type", "name", "role", "tag", "paths_source", "ball_source", "follow_source", "follow_bone"}
NOT_SETTINGS |= {"follow_space", "w", "q", "program", "record", "tag_shape"}


def test_the_settings_subpanel_shows_every_setting_once(belt):
    """The Belt Settings subpanel draws its own field list (``panel.SETTINGS``), a separator
    between its groups, each field a property of ``obj.qd`` drawn on the belt's settings; with
    what other controls set, that is every property the settings' class has."""
    assert panel.QD_PT_settings.poll(bpy.context)
    calls = draw(panel.QD_PT_settings)
    drawn = [name for name, _, _ in calls if name in ("prop", "separator")]
    assert drawn == ["prop"] * len(panel.SETTINGS[0]) + ["separator"] + ["prop"] * len(panel.SETTINGS[1])
    shown = properties(calls)
    assert shown == [name for group in panel.SETTINGS for name in group] and len(set(shown)) == len(shown)
    assert all(args[0] == belt.qd for name, args, _ in calls if name == "prop")
    defined = {prop.identifier for prop in belt.qd.bl_rna.properties}
    assert set(shown) <= defined and set(shown) | NOT_SETTINGS == defined, set(shown) ^ (defined - NOT_SETTINGS)


@pytest.mark.parametrize(
    "panel_class, shown", [(panel.QD_PT_state, ["q"] * 4 + ["w"] * 3), (panel.QD_PT_symmetry, ["tag_shape"])]
)
def test_subpanels_show_their_settings(belt, panel_class, shown):
    assert panel_class.poll(bpy.context)
    calls = draw(panel_class)
    assert properties(calls) == shown
    assert all(args[0] == belt.qd for name, args, _ in calls if name == "prop")


def test_the_state_subpanel_shows_a_component_a_row_under_short_labels(belt):
    """q's and w's components each on a row of their own, its label short enough for the label
    column of a split row (two fifths of the room), its field the rest: nothing cut ("Quate…",
    "-1 | 0. | 0.0")."""
    calls = draw(panel.QD_PT_state)
    rows = [(args[1], kwargs["index"], kwargs["text"]) for name, args, kwargs in calls if name == "prop"]
    assert [(path, index) for path, index, _ in rows] == [("q", n) for n in range(4)] + [("w", n) for n in range(3)]
    assert max(ui_width(text) for _, _, text in rows) <= 0.4 * ROOM
    assert ("set", "use_property_split", True) in calls


def test_the_symmetry_panel_offers_the_tags_generators(belt):
    calls = draw(panel.QD_PT_symmetry)
    offered = [value for name, attribute, value in calls if name == "set" and attribute == "generator"]
    assert offered == list(binary_groups.generators("tag"))
    assert texts(calls)[0] == "Element 0 of 8" or texts(calls)[0].endswith(" of 8")


def test_the_symmetry_panel_names_the_element(belt):
    belt.qd.tag_shape = "CUBE"
    bpy.ops.qd.multiply_generator(generator="face4")
    calls = draw(panel.QD_PT_symmetry)
    assert operators(calls) == ["qd.multiply_generator", "qd.multiply_generator"]
    labels = texts(calls)
    assert labels[0].startswith("Element ") and labels[0].endswith(" of 48")
    assert labels[1] == "Word: face4"


def test_the_dirac_panel(empty_scene):
    bpy.ops.qd.add_dirac_belts()
    assert panel.QD_PT_dirac.poll(bpy.context)
    assert {"qd.dirac_belt_trick", "qd.dirac_unfurl", "qd.dirac_spin"} <= set(operators(draw(panel.QD_PT_dirac)))
