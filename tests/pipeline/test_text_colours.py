"""The bold imaginaries teach their axes: i, j and k in captions and readouts in the hues of the
i, j and k axes (red, green, blue), each at least 4.5:1 against the backdrop (WCAG's ratio for
text): by their colours, and in a render."""

import numpy as np
import pytest

from qd_addon.blender import materials
from qd_addon.pipeline import engines, glyphs, output
from qd_addon.pipeline import scene as scene_module
from qd_addon.pipeline.contrast import contrast_ratio, relative_luminance
from tests.pipeline.conftest import read_png


def to_srgb(linear):
    """The sRGB encoding (IEC 61966-2-1) of scene linear values: what the Standard view shows."""
    linear = np.asarray(linear, dtype=float)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


@pytest.mark.parametrize("axis", "ijk")
def test_each_imaginary_is_its_axis_hue_and_reads_on_the_backdrop(axis):
    colour, axis_colour = np.array(glyphs.IMAGINARY_COLOURS[axis][:3]), np.array(materials.AXIS_COLOURS[axis][:3])
    assert np.argmax(colour) == np.argmax(axis_colour) == "ijk".index(axis)  # red, green, blue
    assert colour.max() > 4 * np.delete(colour, np.argmax(colour)).max()  # saturated like the axis
    ratio = contrast_ratio(relative_luminance(to_srgb(colour)), relative_luminance(to_srgb(engines.BACKGROUND)))
    assert ratio >= 4.5, ratio


def test_the_readouts_imaginaries_render_in_their_hues_at_4_5_to_1(tmp_path):
    """A 640x360 Workbench frame: in the readout's corner the red, green and blue ink each covers
    some pixels, and the most contrasted tenth of each reaches 4.5:1 against the backdrop."""
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="default", resolution=(640, 360)))
    output.render_still(built, 200, tmp_path / "frame.png")
    pixels = read_png(tmp_path / "frame.png")[:, :, :3]  # rows from the bottom
    backdrop = relative_luminance(pixels[-5, 5])
    corner = pixels[: int(0.22 * 360), : int(0.7 * 640)].reshape(-1, 3)
    for channel in range(3):
        others = np.delete(corner, channel, axis=1).max(axis=1)
        ink = corner[corner[:, channel] - others > 0.12]
        assert len(ink) >= 15, ("ijk"[channel], len(ink))
        ratios = np.sort(contrast_ratio(relative_luminance(ink), backdrop))[::-1]
        assert ratios[: max(1, len(ratios) // 10)].min() >= 4.5, ("ijk"[channel], ratios[:5])
