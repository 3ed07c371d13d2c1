"""Depth: the belt's twist reads as 3D, its shading varying across the twist in every engine.

Measured on the belt's front (amber) face at a twisted state (hold-k at frame 130, the belt
half a turn twisted and curled): the ratio of the bright to the dark end of its relative
luminance (the 95th over the 5th percentile) among the face's core pixels (all eight
neighbours the face too, so its anti-aliased rim does not count). A flat render (Workbench's
flat light, no cavity, no shadow) of the same frame is the reference: there the ratio is 1.
"""

import numpy as np
import pytest

from qd_addon.pipeline import scene
from qd_addon.pipeline.contrast import _projected, _render, relative_luminance

SIZES = {"workbench": (320, 180), "cycles": (320, 180), "eevee": (160, 90)}  # EEVEE is slow here
SHADED = {"workbench": 1.35, "cycles": 1.35, "eevee": 1.25}  # the least ratio read as lit and curved (flat: 1.0)
SAMPLES = {"workbench": 2, "cycles": 8, "eevee": 8}  # Workbench's 2: FXAA, as its final renders


def face_luminance_ratio(built, belt, path):
    pixels = _render(built, path)
    amber = (pixels[..., 0] - pixels[..., 2] > 0.35) & _projected(built, [belt], pixels.shape[:2], padding=0)
    core = amber.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            core &= np.roll(np.roll(amber, dy, axis=0), dx, axis=1)
    luminance = relative_luminance(pixels[core])
    assert len(luminance) >= 10, len(luminance)  # the face is in view
    return float(np.percentile(luminance, 95) / np.percentile(luminance, 5))


def twisted(engine):
    built, _, animated = scene.build_scene(
        scene.SceneOptions(program="hold-k", engine=engine, resolution=SIZES[engine], samples=SAMPLES[engine])
    )
    built.frame_set(130)
    return built, animated.belts[0]


@pytest.mark.parametrize("engine", sorted(SIZES))
def test_the_twisted_belt_is_shaded_across_its_face(tmp_path, engine):
    built, belt = twisted(engine)
    ratio = face_luminance_ratio(built, belt, tmp_path / "frame.png")
    assert ratio >= SHADED[engine], ratio


def test_the_measure_finds_a_flat_render_flat(tmp_path):
    built, belt = twisted("workbench")
    shading = built.display.shading
    shading.light, shading.show_cavity, shading.show_shadows = "FLAT", False, False
    assert face_luminance_ratio(built, belt, tmp_path / "flat.png") < 1.1
