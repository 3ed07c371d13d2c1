"""Typeset maths: the fonts' metrics, bold imaginaries, raised exponents, a readout that holds still
without padding gaps."""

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
    text = glyphs if isinstance(glyphs, str) else "".join(glyph.character for glyph in glyphs).replace(MINUS, "-")
    return [float(sign + number) for sign, number in re.findall(r"([-+]?)\s*(\d+(?:\.\d+)?)", text)]


STATES = [
    np.array([-1e-9, 0, math.pi / 2]),
    np.array([math.pi / 2, 0, 0]),
    np.array([0, 0, 0.05]),
    np.array([0, 0, math.pi - 0.01]),
] + [
    v * u / np.linalg.norm(v)
    for v, u in zip(np.random.default_rng(11).normal(size=(40, 3)), np.linspace(0.01, 3.1, 40))
]
DEGREE_FIELD = 5  # the angle: four significant digits and its point


def lines(glyphs):
    """The glyphs on each baseline, in order along it."""
    found = {}
    for glyph in glyphs:
        found.setdefault(round(-glyph.y / typeset.LINE_SPACING), []).append(glyph)
    return [sorted(found[n], key=lambda g: g.x) for n in sorted(found)]


def angle_field(glyphs):
    """The indices of the angle's glyphs: those between the exponent's "(" and the degree sign."""
    start = next(n for n, g in enumerate(glyphs) if g.character == "(") + 1
    return range(start, start + DEGREE_FIELD)


def test_in_degrees_the_readout_shows_the_state_in_fields_of_one_width():
    reference = readout(STATES[0], angles="degrees")
    for w in STATES:
        glyphs = readout(w, angles="degrees")
        assert len(glyphs) == len(reference)
        field = angle_field(glyphs)
        assert glyphs[field[-1] + 1].character == "\u00b0"

        # nothing outside the angle moves; inside it only its point can
        def places(glyphs, field=field):
            return [(g.x, g.y, g.scale, g.style) for n, g in enumerate(glyphs) if n not in field]

        assert places(glyphs) == places(reference), w
        half = np.linalg.norm(w)
        u = w / half
        q = np.concatenate([[math.cos(half)], math.sin(half) * u])
        numbers = decode(glyphs)
        # q's four components, theta in degrees, the 2 of theta/2, u's components
        np.testing.assert_allclose(numbers[:4], q, atol=5e-4)
        theta = math.degrees(2 * half)
        assert numbers[4] == pytest.approx(theta, rel=5e-4) and numbers[5] == 2
        assert len(re.sub(r"\D", "", f"{numbers[4]}".rstrip("0"))) <= 4
        np.testing.assert_allclose(numbers[6:9], u, atol=5e-4)
        text = "".join(g.character for g in glyphs)
        assert MINUS + "0.000" not in text and "-" not in text


WORD_BREAKS = {("y", "a"), (",", "a"), ("s", "u")}  # "any axis", ", any axis u"


@pytest.mark.parametrize("angles", ["radians", "degrees"])
@pytest.mark.parametrize("w", [np.zeros(3), np.array([0, 0, math.pi]), *STATES])
def test_the_readout_has_no_padding_gaps(w, angles):
    """Between neighbours on a line the pen moves by a glyph's advance, or by one space (scaled
    with the text) around an operator or between words; the blanks, if any, come after the last
    glyph, and every readout has as many glyphs."""
    glyphs = readout(w, angles=angles)
    assert len(glyphs) == len(readout(STATES[0]))
    shown = [g for g in glyphs if g.character != " "]
    assert glyphs[: len(shown)] == tuple(shown)
    for line in lines(shown):
        for a, b in zip(line, line[1:]):
            gap = b.x - (a.x + a.advance)
            spaced = {a.character, b.character} & {"=", "+", MINUS} or (a.character, b.character) in WORD_BREAKS
            allowed = [0.0, typeset.advance(" ") * min(a.scale, b.scale)] if spaced else [0.0]
            assert min(abs(gap - width) for width in allowed) < 1e-9, (a, b)


PI = "\u03c0"
EXPONENTS = [  # (w, the exponent as a class writes it, e^{(theta/2)u} with theta/2 = |w|)
    ((0, 0, math.pi / 2), f"({PI}/2)k"),
    ((0, 0, -math.pi / 2), f"{MINUS}({PI}/2)k"),
    ((math.pi / 2, 0, 0), f"({PI}/2)i"),
    ((0, -math.pi / 4, 0), f"{MINUS}({PI}/4)j"),
    ((0, 0, 3 * math.pi / 4), f"(3{PI}/4)k"),
    ((0, 0, math.pi / 3), f"({PI}/3)k"),
    ((0, 0, 2 * math.pi / 5), f"(2{PI}/5)k"),
    ((0, 0, 5 * math.pi / 6), f"(5{PI}/6)k"),
    ((0, 0, 1.0), "1.000k"),
    ((0, 0, -3.0983), f"{MINUS}3.098k"),
    ((0.3, 0, 0.4), "0.500(+0.600i + 0.000j + 0.800k)"),
    ((0.6 * math.pi / 4, 0, -0.8 * math.pi / 4), f"({PI}/4)(+0.600i + 0.000j {MINUS} 0.800k)"),
    ((0, 0, 0), "0u"),
    ((0, math.pi, 0), f"{PI}u"),
]


@pytest.mark.parametrize("w, exponent", EXPONENTS)
def test_the_readout_writes_the_exponent_in_radians_as_a_class_does(w, exponent):
    """e^{(pi/2)k} for k, multiples of pi (to the readout's three places) as such, three places
    otherwise, a principal axis by its name with its sign in front, another in brackets; at +-1
    the exponent names no axis: q = e^{0u} = 1 and e^{pi u} = -1 for any axis u (section 2.1)."""
    second = typeset.text_of(readout(w)).split("\n")[1]
    tail = ", any axis u" if exponent.endswith("u") else ""
    braced = exponent if len(exponent) == 1 else "(" + exponent + ")"
    assert second == f"= e^{braced}{tail}"


@pytest.mark.parametrize("w", STATES)
def test_the_radians_exponent_reads_back_as_the_state(w):
    """The exponent's numbers, read back from the text, give theta/2 = |w| (to three places, or as
    the multiple of pi it shows) and the axis u = w/|w| (to three places)."""
    second = typeset.text_of(readout(w)).split("\n")[1].replace(MINUS, "-")
    found = re.fullmatch(r"= e\^\((-?)(?:\((\d*)" + PI + r"(?:/(\d))?\)|(\d\.\d{3}))(.*)\)", second)
    assert found, second
    sign, m, d, decimal, axis = found.groups()
    half = float(decimal) if decimal else int(m or 1) * math.pi / int(d or 1)
    assert half == pytest.approx(np.linalg.norm(w), abs=5e-4)
    u = np.asarray(w) / np.linalg.norm(w)
    if axis in ("i", "j", "k"):
        expected = np.eye(3)["ijk".index(axis)] * (-1 if sign else 1)
    else:
        assert not sign
        expected = decode(axis.replace(" ", ""))
    np.testing.assert_allclose(expected, u, atol=5e-4)


def test_at_plus_and_minus_one_the_readout_names_no_axis():
    """q = ±1 = e^{(theta/2)u} for every axis u (theta 0 or 360 degrees, section 2.1)."""
    assert typeset.text_of(readout((0.0, 0.0, 0.0))) == "q = +1.000 + 0.000i + 0.000j + 0.000k\n= e^(0u), any axis u"
    assert typeset.text_of(readout((0.0, -math.pi, 0.0))) == (
        f"q = {MINUS}1.000 + 0.000i + 0.000j + 0.000k\n= e^({PI}u), any axis u"
    )
    assert (
        typeset.text_of(readout((0.0, 0.0, 0.0), angles="degrees"))
        == "q = +1.000 + 0.000i + 0.000j + 0.000k\n= e^((0.000\u00b0/2)(any axis))"
    )
    assert typeset.text_of(readout((0.0, -math.pi, 0.0), angles="degrees")) == (
        f"q = {MINUS}1.000 + 0.000i + 0.000j + 0.000k\n= e^((360.0\u00b0/2)(any axis))"
    )
    assert len(readout((0.0, 0.0, 0.0))) == len(readout((0.0, 0.0, 1.0), angles="degrees"))


def test_readout_typography():
    glyphs = readout([0, 0, math.pi / 2])
    first_line = [g for g in glyphs if g.y == 0]
    exponent = [g for g in glyphs if g.scale != 1]
    assert "".join(g.character for g in first_line) == "q=+0.000+0.000i+0.000j+1.000k"
    assert "".join(g.character for g in exponent) == f"({PI}/2)k"
    in_degrees = [g for g in readout([0, 0, math.pi / 2], angles="degrees") if g.scale != 1]
    assert "".join(g.character for g in in_degrees) == "(180.0\u00b0/2)(+0.000i+0.000j+1.000k)"
    assert all(g.y == pytest.approx(-typeset.LINE_SPACING + typeset.SCRIPT_RAISE) for g in exponent)
    assert {g.style for g in glyphs if g.character in "ijk"} == {"bold"}
    base = [g for g in glyphs if g.y == -typeset.LINE_SPACING and g.character != " "]
    assert [g.character for g in base] == ["=", "e"] and base[0].x == first_line[1].x  # aligned equals signs
    assert exponent[0].x == pytest.approx(base[1].x + typeset.advance("e"))
    for a, b in zip(glyphs, glyphs[1:]):  # nothing overlaps on a line
        if a.y == b.y and " " not in (a.character, b.character):
            assert b.x >= a.x + a.advance - 1e-12
    angles = [
        "".join(g.character for g in readout([0, 0, half], angles="degrees") if g.scale != 1)[1:6]
        for half in (0.05, 0.8, 2.0)
    ]
    assert angles == ["5.730", "91.67", "229.2"]  # four significant digits: always one width
    with pytest.raises(ValueError, match=r"\|w\| <= pi"):
        readout([0, 0, 4.0])
    with pytest.raises(ValueError, match="angles must be one of radians, degrees, got 'gradians'"):
        readout([0, 0, 1.0], angles="gradians")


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
    assert typeset.text_of(readout((0.0, 0.0, math.pi - 0.01))) == (
        f"q = {MINUS}1.000 + 0.000i + 0.000j + 0.010k\n= e^(3.132k)"
    )
    assert typeset.text_of(readout((0.0, 0.0, math.pi - 0.01), angles="degrees")) == (
        f"q = {MINUS}1.000 + 0.000i + 0.000j + 0.010k\n= e^((358.9\u00b0/2)(+0.000i + 0.000j + 1.000k))"
    )


def test_subscripts_are_lowered_and_smaller():
    """The paper's B_t and B_{s,t} (eq. 10 and 11) written with Unicode's subscripts: lowered,
    smaller, the comma between two of them too; a comma elsewhere stays on the line."""
    glyphs = typeset.typeset("B\u209c and B\u209b,\u2081, x,y")
    lowered = [(g.character, g.scale) for g in glyphs if g.y == -typeset.SCRIPT_LOWER]
    assert lowered == [("t", typeset.SCRIPT_SCALE), ("s", typeset.SCRIPT_SCALE), (",", 0.7), ("1", 0.7)]
    assert [g.y for g in glyphs if g.character == ","][1:] == [0.0, 0.0]
    assert typeset.text_of(glyphs) == "B_t and B_s,1, x,y"
    b, t = glyphs[0], glyphs[1]
    assert t.x == pytest.approx(b.x + b.advance)  # right after the B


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


@pytest.mark.parametrize("words", ["w" * 40, "a few words then " + "m" * 45, "x" * 200])
def test_a_word_wider_than_a_line_is_named_as_such_and_the_count_is_true(words):
    with pytest.raises(ValueError, match="has a word wider than a line at 640x360") as error:
        typeset.fit_caption(words, (640, 360))
    word = max(words.split(), key=len)
    length, fit = map(int, re.search(r"\((\d+) characters; about (\d+) fit on a line\)", str(error.value)).groups())
    assert length == len(word) and fit < length  # no contradiction: fewer fit than the word has
    assert font_width(word[:fit]) <= typeset.caption_width((640, 360)) * 1.1  # about that many do fit


def test_a_caption_of_more_lines_than_a_caption_shows_says_so():
    with pytest.raises(ValueError, match="has 3 lines of its own, more than the 2 a caption shows"):
        typeset.fit_caption("one\ntwo\nthree", (1280, 720))
