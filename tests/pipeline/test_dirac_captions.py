"""The Dirac belts' and the solids' captions follow their steps: the shown caption names B_t or
B_{s,t} (typeset with a lowered subscript), the values shown at the readout's place are those of
t and s Blender's evaluated rig has, and a solid's belt trick is named while it runs."""

import math
import re

import pytest

from qd_addon.kinds import dirac_rig
from qd_addon.pipeline import scene as scene_module
from qd_addon.presentation.typeset import MINUS


def build(program):
    built, _, animated = scene_module.build_scene(scene_module.SceneOptions(program=program, resolution=(64, 36)))
    return built, animated


def shown(built, frame, key="qd_caption"):
    """The caption objects (or with ``key`` "qd_value", the values) shown at ``frame``: (the
    cue's text, the typeset text) of each."""
    built.frame_set(frame)
    return [(obj[key], obj["qd_text"]) for obj in built.objects if key in obj and not obj.hide_render]


def rig_of(built):
    return next(obj for obj in built.objects if obj.qd.role == dirac_rig.ROLE)


def value_of(text, name):
    found = re.search(f"{name} = ([+{MINUS}]?)(\\d\\.\\d)", text)
    return float(found.group(2)) * (-1 if found.group(1) == MINUS else 1)


@pytest.mark.parametrize(
    "program, name, step, formula",
    [("belt-trick", "t", 0.1, "B_t"), ("unfurl", "s", 0.2, "B_s,0"), ("unfurl", "t", 0.1, "B_1,t")],
)
def test_a_dirac_movie_shows_where_its_deformation_is(program, name, step, formula):
    """The caption names the step while it runs; the value beside it, at the readout's place, is
    the one Blender's evaluated rig has, to a tenth of t (a fifth of s)."""
    built, _ = build(program)
    rig, seen = rig_of(built), set()
    for frame in range(built.frame_start, built.frame_end + 1, 3):
        ((cue, typeset_text),) = shown(built, frame)
        ((value_text, _),) = shown(built, frame, "qd_value")
        if formula not in typeset_text:
            continue
        assert "_" not in cue and " = " not in cue  # Unicode's subscripts in the subtitles; no value
        value = getattr(rig.qd_dirac, name)  # Blender's evaluated property, from the rig's F-curves
        assert value_of(value_text, name) == pytest.approx(math.floor(value / step + 1e-6) * step, abs=1e-9)
        seen.add(value_of(value_text, name))
    assert len(seen) >= (1.0 / step if name == "t" else 2.0 / step)  # the value shown as it runs


def test_a_dirac_movies_values_stay_at_the_readouts_place_one_at_a_time():
    built, animated = build("belt-trick")
    assert len(animated.values) >= 11 and min(cue.end - cue.start for cue in animated.values) >= 300
    assert len(animated.cues) == 2  # the lead-in's caption, then the trick's, each long enough to read
    for frame in (1, built.frame_end // 2, built.frame_end):
        assert len(shown(built, frame, "qd_value")) == 1


@pytest.mark.parametrize("solid", ["cube", "tetrahedron"])
def test_a_solids_belt_trick_is_named_while_it_runs(solid):
    built, animated = build(solid)
    tricks = [(a, min(b, segment.still)) for segment in animated.schedule.segments for a, b in segment.tricks]
    assert tricks
    for a, b in tricks:  # lesson frames from 0 at scene frame 1
        ((during, _),) = shown(built, 1 + (a + b) // 2)
        assert "belt trick" in during and solid in during
        ((before, _),) = shown(built, 1 + a - 20)
        assert "belt trick" not in before


@pytest.mark.parametrize("program, least", [("belt-trick", 5.0), ("unfurl", 10.0), ("entanglement", 10.0)])
def test_a_dirac_movie_takes_a_classs_time(program, least):
    """The Dirac belt trick lasts at least the class pace's 5 s (the unfurling's two phases and
    the 720-degree spin twice that), read from the rig's evaluated s and t frame by frame."""
    built, _ = build(program)
    rig = rig_of(built)
    fps = built.render.fps / built.render.fps_base
    states = [dirac_rig.parameters_at(rig, frame)[1:] for frame in range(built.frame_start, built.frame_end + 1)]
    moving = [n for n in range(1, len(states)) if states[n] != states[n - 1]]
    assert moving and (moving[-1] - moving[0] + 1) / fps >= least


def test_a_still_of_the_trick_is_the_middle_of_the_lessons_first_belt_trick(tmp_path, capsys):
    """``--still-frame trick``: the frame halfway through the first belt trick, where the tag sits
    at -1 while the belt's w slides (read from Blender's evaluated belt); refused, in one line, for
    a lesson without one."""
    from qd_addon.pipeline import presets
    from qd_addon.pipeline import render as render_movie

    built, animated = build("hold-k")
    frame = presets.key_frames(built, animated, presets.PRESETS["hold-k"])["trick"]
    (belt,) = animated.belts
    built.frame_set(frame - 1)
    before = list(belt.qd.w)
    built.frame_set(frame)
    assert list(belt.qd.q) == pytest.approx([-1, 0, 0, 0], abs=1e-6) and list(belt.qd.w) != before
    assert render_movie.main(["--program", "ijk", "--still-frame", "trick", "--out", str(tmp_path / "s.png")]) == 2
    assert "trick (one with a belt trick)" in capsys.readouterr().err
