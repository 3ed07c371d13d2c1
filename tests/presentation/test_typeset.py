"""Typeset maths: the fonts' metrics, bold imaginaries, raised exponents, a readout that holds still."""

import math
import os
import re

import numpy as np
import pytest

from qd_addon.presentation import typeset
from qd_addon.presentation.typeset import ADVANCES, FONTS, GLYPH_SET, MINUS, glyph_indices, layout, readout

from .truetype import advances

REPOSITORY = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FONT_FOLDERS = (os.path.join(REPOSITORY, "assets", "fonts"), "/usr/share/fonts/truetype/dejavu")


def font_path(name):
    for folder in FONT_FOLDERS:
        if os.path.exists(os.path.join(folder, name)):
            return os.path.join(folder, name)
    raise AssertionError(f"{name} is in neither {FONT_FOLDERS} (Debian: apt-get install fonts-dejavu-core)")


@pytest.mark.parametrize("style", ["regular", "bold"])
def test_advances_are_the_fonts_own(style):
    characters = [character for character, key_style in ADVANCES if key_style == style]
    measured = advances(font_path(FONTS[style]), characters)
    for character in characters:
        assert ADVANCES[character, style] == measured[character], character
    if style == "regular":
        assert len({measured[digit] for digit in "0123456789"}) == 1  # tabular figures
        assert measured["+"] == measured[MINUS] == measured["\u00d7"]


def decode(glyphs):
    """The numbers a readout shows, read back from its characters (each led by its sign or operator)."""
    text = "".join(glyph.character for glyph in glyphs).replace(MINUS, "-")
    return [float(sign + number) for sign, number in re.findall(r"([-+]?)\s*(\d+(?:\.\d+)?)", text)]


def test_readout_shows_the_state_in_fixed_places():
    rng = np.random.default_rng(11)
    states = [
        np.zeros(3),
        np.array([0, 0, math.pi]),
        np.array([-1e-9, 0, math.pi / 2]),
        np.array([math.pi / 2, 0, 0]),
    ] + [v * rng.uniform(0, math.pi) / np.linalg.norm(v) for v in rng.normal(size=(40, 3))]
    places = None
    for w in states:
        glyphs = readout(w)
        layout_of = [(g.x, g.y, g.scale, g.style) for g in glyphs]
        places = layout_of if places is None else places
        assert layout_of == places, w
        half = np.linalg.norm(w)
        u = w / half if half else np.array([0, 0, 1.0])
        q = np.concatenate([[math.cos(half)], math.sin(half) * u])
        numbers = decode(glyphs)
        # q's four components, theta in degrees, the 2 of theta/2, u's components
        np.testing.assert_allclose(numbers[:4], q, atol=5e-4)
        assert numbers[4] == pytest.approx(math.degrees(2 * half), abs=0.05) and numbers[5] == 2
        np.testing.assert_allclose(numbers[6:9], u, atol=5e-4)
        text = "".join(g.character for g in glyphs)
        assert MINUS + "0.000" not in text and "-" not in text


def test_readout_typography():
    glyphs = readout([0, 0, math.pi / 2])
    first_line = [g for g in glyphs if g.y == 0]
    exponent = [g for g in glyphs if g.scale != 1]
    assert "".join(g.character for g in first_line) == "q= 0.000+0.000i+0.000j+1.000k"
    assert "".join(g.character for g in exponent) == "(180.0\u00b0/2)( 0.000i+0.000j+1.000k)"
    assert all(g.y == pytest.approx(-typeset.LINE_SPACING + typeset.SCRIPT_RAISE) for g in exponent)
    assert {g.style for g in glyphs if g.character in "ijk"} == {"bold"}
    base = [g for g in glyphs if g.y == -typeset.LINE_SPACING]
    assert [g.character for g in base] == ["=", "e"] and base[0].x == first_line[1].x  # aligned equals signs
    assert exponent[0].x == pytest.approx(base[1].x + typeset.advance("e"))
    for a, b in zip(glyphs, glyphs[1:]):  # nothing overlaps on a line
        if a.y == b.y:
            assert b.x >= a.x + a.advance - 1e-12
    angle = "".join(g.character for g in readout([0, 0, 0.05]) if g.scale != 1)
    assert angle.startswith("(  5.7\u00b0/2)")  # leading digits blank, the point in place
    with pytest.raises(ValueError, match=r"\|w\| <= pi"):
        readout([0, 0, 4.0])


def test_captions_are_typeset():
    glyphs = typeset.typeset("belt trick: k\u00b2 = (-k)\u00b2 i j")
    assert [(g.character, g.style) for g in glyphs if g.character in "ijk"] == [
        ("i", "regular"),
        ("k", "regular"),
        ("k", "bold"),
        ("k", "bold"),
        ("i", "bold"),
        ("j", "bold"),
    ]
    squares = [g for g in glyphs if g.character == "2"]
    assert len(squares) == 2 and all(g.scale == typeset.SCRIPT_SCALE and g.y == typeset.SCRIPT_RAISE for g in squares)
    assert MINUS in [g.character for g in glyphs] and "-" not in [g.character for g in glyphs]
    assert [g.character for g in typeset.typeset("q = -1 (-i)")] == ["q", "=", MINUS, "1", "(", MINUS, "i", ")"]
    assert [g.character for g in typeset.typeset("well-known")] == list("well-known")  # a hyphen
    with pytest.raises(ValueError, match=r"'\u2603' \(U\+2603\)"):
        typeset.typeset("snow \u2603")


def test_layout_lines_and_centering():
    glyphs = layout("i j = k\nback to 1", align="center")
    lines = sorted({round(g.y, 9) for g in glyphs if g.scale == 1})
    assert lines == [round(-typeset.LINE_SPACING, 9), 0.0]
    for y in lines:
        line = [g for g in glyphs if round(g.y, 9) == y]
        assert line[0].x == pytest.approx(-(line[-1].x + line[-1].advance))
    with pytest.raises(ValueError, match="align"):
        layout("x", align="right")


def test_glyph_indices():
    glyphs = readout([0.3, -0.2, 1.0])
    indices = glyph_indices(glyphs)
    assert [GLYPH_SET[n] for n in indices] == [(g.character, g.style) for g in glyphs]
    assert GLYPH_SET[0] == (" ", "regular") and len(set(GLYPH_SET)) == len(GLYPH_SET)
    with pytest.raises(ValueError, match="not in the glyph set"):
        glyph_indices(glyphs, glyph_set=GLYPH_SET[:5])


def test_the_readout_as_text_reads_as_the_paper_prints_it():
    import math

    from qd_addon.presentation.typeset import readout, text_of

    assert text_of(readout((0.0, 0.0, math.pi))) == (
        "q = \u22121.000 + 0.000i + 0.000j + 0.000k\n= e^(360.0\u00b0/2)(0.000i + 0.000j + 1.000k)"
    )


def font_width(line):
    """A line's width in ems from the DejaVu Sans file's own advances (a regular face throughout:
    the bold i, j and k are wider, so the margin is checked with the typeset glyphs too)."""
    widths = advances(font_path(FONTS["regular"]), set(line))
    return sum(widths[character] for character in line)


NINETY = "multiplying by k turns the tag a half turn about the belt; the twist tells k from minus k"


@pytest.mark.parametrize("resolution", [(640, 360), (1280, 720), (320, 240)])
def test_a_caption_wraps_inside_the_frames_margins(resolution):
    """A line at most 90% of the frame's width at a 0.05-frame-high em: 32 ems at 16:9."""
    ems_across = 0.9 * resolution[0] / resolution[1] / 0.05
    lines = typeset.fit_caption(NINETY, resolution).split("\n")
    assert " ".join(lines) == NINETY and len(lines) == 2
    for line in lines:
        assert font_width(line) <= ems_across and typeset.width(typeset.typeset(line)) <= ems_across
    assert font_width(NINETY) > ems_across  # one line would not do
    longer = max(font_width(line) for line in lines)
    words = lines[0].split(" ")
    moved = font_width(" ".join(words[:-1])), font_width(f"{words[-1]} {lines[1]}")
    assert max(moved) >= longer  # balanced: moving a word down makes the longer line no shorter


def test_a_caption_that_cannot_fit_in_two_lines_says_how_many_characters_do():
    text = " ".join(["a caption far too long for a frame"] * 4)  # 139 characters
    with pytest.raises(
        ValueError, match=r"\(139 characters\) does not fit in 2 lines at 640x360: about (\d+)"
    ) as error:
        typeset.fit_caption(text, (640, 360))
    fit = int(re.search(r"about (\d+)", str(error.value)).group(1))
    mean = font_width(text) / len(text)
    assert fit == math.floor(2 * 32 / mean) and 90 <= fit < 139
    assert typeset.fit_caption(text[: fit - 12], (640, 360))  # a little less fits
    with pytest.raises(ValueError, match="does not fit"):
        typeset.fit_caption("w" * 40, (640, 360))  # one word wider than the frame
