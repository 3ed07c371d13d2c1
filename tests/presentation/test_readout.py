"""The readout's text: q and its exponential form, as the paper's qd prints them."""

import math

from qd_addon.presentation.readout import readout_text


def test_the_readout_of_one_and_of_a_half_turn_about_k():
    assert readout_text((0.0, 0.0, 0.0)) == "q = 1.000 + 0.000i + 0.000j + 0.000k\n    e^{0u}, any axis u"
    assert readout_text((0.0, 0.0, math.pi / 2)) == "q = 0.000 + 0.000i + 0.000j + 1.000k\n    e^{(\u03c0/2)k}"
    assert readout_text((0.0, 0.0, 0.0), "degrees") == (
        "q = 1.000 + 0.000i + 0.000j + 0.000k\n    e^{(0.0\u00b0/2)(any axis)}"
    )
    assert readout_text((0.0, 0.0, math.pi / 2), "degrees") == (
        "q = 0.000 + 0.000i + 0.000j + 1.000k\n    e^{(180.0\u00b0/2)(0.000i + 0.000j + 1.000k)}"
    )


def test_negative_parts_read_as_subtractions():
    assert readout_text((0.0, -math.pi / 4, 0.0)).split("\n")[0] == "q = 0.707 + 0.000i - 0.707j + 0.000k"
