"""Typeset mathematics for the readout and the captions: placed glyphs, not strings.

The paper sets the imaginaries in bold (**i**, **j**, **k**, section 2.2); numbers and signs are
upright, with the true minus sign U+2212 (as wide as "+", so a sign change moves nothing).
Text is laid out as a tuple of ``Glyph`` (a character, its style, its pen position x in ems
from the line's start, its baseline shift y in ems and its scale), which maps onto glyph
instancing: one point a glyph at (x, y) with a scale and an integer glyph index (see
``glyph_indices``).

Fonts (the DejaVu fonts, Debian's fonts-dejavu-core 2.37, under the free Bitstream Vera /
DejaVu licence): "regular" is DejaVu Sans (DejaVuSans.ttf), "bold" DejaVu Sans Bold
(DejaVuSans-Bold.ttf, only i, j and k are needed). The advance widths below are the fonts'
own (units of 1/2048 em), so a layout needs no font at hand. DejaVu Sans's digits share one
width (tabular figures): fixed-width numeric fields keep every column still from frame to
frame, and ``readout``'s fields keep one width whatever the state.
"""

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..core import quat
from ..core.quat import VectorLike

FONTS = {"regular": "DejaVuSans.ttf", "bold": "DejaVuSans-Bold.ttf"}
MINUS, TIMES, DOT, DEGREE = "\u2212", "\u00d7", "\u00b7", "\u00b0"
SCRIPT_SCALE = 0.7  # an exponent's size
SCRIPT_RAISE = 0.42  # its baseline above the line's, ems
LINE_SPACING = 1.3  # ems from one baseline to the next
SUPERSCRIPT_DIGITS = "\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
SCRIPT_LOWER = 0.22  # a subscript's baseline below the line's, ems
#: Unicode's subscript characters a caption may hold (B\u209c, B\u209b,\u209c: the paper's B_t, B_{s,t}),
#: set as lowered smaller letters and digits; a comma between two of them is lowered with them.
SUBSCRIPTS = {
    **{chr(0x2080 + n): str(n) for n in range(10)},
    "\u208a": "+",
    "\u208b": MINUS,
    "\u2090": "a",
    "\u2091": "e",
    "\u2092": "o",
    "\u2093": "x",
    "\u2095": "h",
    "\u2096": "k",
    "\u2097": "l",
    "\u2098": "m",
    "\u2099": "n",
    "\u209a": "p",
    "\u209b": "s",
    "\u209c": "t",
}

_UNITS_PER_EM = 2048
_REGULAR_WIDTHS = {
    563: "'",
    569: "ijl",
    604: "IJ",
    651: " ,.\u00b7",
    690: "/:;\\|",
    721: "f",
    739: "-",
    799: "()[]",
    803: "t",
    821: "!",
    842: "r",
    942: '"',
    1024: "*_`\u00b0",
    1067: "s",
    1075: "z",
    1087: "?",
    1126: "c",
    1141: "L",
    1178: "F",
    1186: "k",
    1212: "vxy",
    1233: "\u03c0",
    1235: "P",
    1251: "TY",
    1253: "o",
    1255: "a",
    1260: "e",
    1294: "E",
    1298: "hnu",
    1300: "Sbdgpq",
    1303: "$0123456789{}",
    1343: "K",
    1401: "AV",
    1403: "XZ",
    1405: "B",
    1423: "R",
    1430: "C",
    1499: "U",
    1532: "N",
    1540: "H",
    1577: "D",
    1587: "G",
    1597: "&",
    1612: "OQ",
    1675: "w",
    1716: "#+<=>^~\u2212\u00d7",
    1767: "M",
    1946: "%",
    1995: "m",
    2025: "W",
    2048: "@",
}
_BOLD_WIDTHS = {702: "ij", 1362: "k"}
ADVANCES = {
    **{
        (character, "regular"): width / _UNITS_PER_EM
        for width, characters in _REGULAR_WIDTHS.items()
        for character in characters
    },
    **{
        (character, "bold"): width / _UNITS_PER_EM
        for width, characters in _BOLD_WIDTHS.items()
        for character in characters
    },
}
#: Every (character, style) a layout can hold, the blank first: the glyph set to build.
GLYPH_SET = (" ", "regular"), *sorted(key for key in ADVANCES if key[0] != " ")


@dataclass(frozen=True)
class Glyph:
    """A placed glyph: ``character`` in ``style`` with its origin at (x, y) ems, ``scale`` times the size."""

    character: str
    style: str
    x: float
    y: float = 0.0
    scale: float = 1.0

    @property
    def advance(self) -> float:
        return advance(self.character, self.style) * self.scale


def advance(character: str, style: str = "regular") -> float:
    """The advance width of a character in ems; ValueError for one the fonts' table lacks."""
    try:
        return ADVANCES[character, style]
    except KeyError:
        raise ValueError(
            f"no {style} glyph for {character!r} (U+{ord(character):04X}) in the typeset fonts; "
            f"characters: printable ASCII and {MINUS}{TIMES}{DOT}{DEGREE}{quat.PI}, bold i, j, k"
        ) from None


def width(glyphs: Iterable[Glyph]) -> float:
    """The width of a line of glyphs in ems (to the end of its last advance)."""
    return max((glyph.x + glyph.advance for glyph in glyphs), default=0.0)


class _Pen:
    def __init__(self):
        self.x, self.glyphs = 0.0, []

    def put(self, character, style="regular", y=0.0, scale=1.0, slot=None):
        """Set ``character`` (blank if " ") at the pen, advancing by the widest of ``slot``'s characters."""
        self.glyphs.append(Glyph(character, style, self.x, y, scale))
        self.x += max(advance(c, style) for c in (slot or character)) * scale


def _is_letter(character):
    return character.isalpha()


def _style(text, index):
    """Bold for an i, j or k standing alone (the imaginaries), not for one inside a word."""
    character = text[index]
    alone = not (index > 0 and _is_letter(text[index - 1])) and not (
        index + 1 < len(text) and _is_letter(text[index + 1])
    )
    return "bold" if character in "ijk" and alone else "regular"


def _lowered_comma(text, index):
    return text[index] == "," and 0 < index < len(text) - 1 and {text[index - 1], text[index + 1]} <= SUBSCRIPTS.keys()


def typeset(text: str) -> tuple[Glyph, ...]:
    """One line of text as glyphs: bold imaginaries, superscript digits as raised smaller digits,
    subscripts (``SUBSCRIPTS``) as lowered smaller characters, an ASCII '-' as a true minus
    before a letter, digit or '(' unless it joins a word (a hyphen). Spaces advance the pen and
    leave no glyph."""
    pen = _Pen()
    for index, character in enumerate(text):
        if character in SUPERSCRIPT_DIGITS:
            pen.put(str(SUPERSCRIPT_DIGITS.index(character)), y=SCRIPT_RAISE, scale=SCRIPT_SCALE)
        elif character in SUBSCRIPTS or _lowered_comma(text, index):
            pen.put(SUBSCRIPTS.get(character, character), y=-SCRIPT_LOWER, scale=SCRIPT_SCALE)
        elif character == " ":
            pen.x += advance(" ")
        else:
            following, preceding = text[index + 1 : index + 2], text[index - 1 : index] if index else ""
            if character == "-" and (following.isalnum() or following == "(") and not _is_letter(preceding):
                character = MINUS
            pen.put(character, _style(text, index))
    return tuple(pen.glyphs)


def layout(text: str, align: str = "left") -> tuple[Glyph, ...]:
    """Lines of text (split at newlines) as glyphs, each line LINE_SPACING below the one before
    (y of the first baseline 0), aligned "left" or "center" (about x = 0)."""
    if align not in ("left", "center"):
        raise ValueError(f"align must be 'left' or 'center', got {align!r}")
    placed = []
    for number, line in enumerate(text.split("\n")):
        glyphs = typeset(line)
        shift = -0.5 * width(glyphs) if align == "center" else 0.0
        placed += [Glyph(g.character, g.style, g.x + shift, g.y - number * LINE_SPACING, g.scale) for g in glyphs]
    return tuple(placed)


# --- captions: wrapped to the frame --------------------------------------------------------

CAPTION_HEIGHT = 0.05  # a caption's em, as a fraction of the frame's height
CAPTION_MARGIN = 0.05  # the frame's width kept clear at each side of a caption
CAPTION_LINES = 2  # the most lines a caption may wrap to


def caption_width(resolution: tuple[int, int], height: float = CAPTION_HEIGHT, margin: float = CAPTION_MARGIN) -> float:
    """How many ems of caption fit across a frame of ``resolution`` (width, height in pixels)
    inside its margins, the em ``height`` of the frame's height."""
    frame_width, frame_height = resolution
    return (1.0 - 2.0 * margin) * frame_width / frame_height / height


@functools.lru_cache(maxsize=4096)
def set_width(text: str) -> float:
    """The width in ems of ``text`` set as one line (``width(typeset(text))``), remembered:
    wrapping measures the same candidate lines again at every width it tries."""
    return width(typeset(text))


def _greedy(words, line_width):
    """Words filled into lines no wider than ``line_width`` ems (a word wider stays whole)."""
    lines, line = [], ""
    for word in words:
        longer = f"{line} {word}" if line else word
        if line and set_width(longer) > line_width:
            lines.append(line)
            line = word
        else:
            line = longer
    return lines + [line]


def wrap(text: str, line_width: float) -> list[str]:
    """The lines of ``text`` (its own lines, each broken at spaces where wider than
    ``line_width`` ems, as ``typeset`` sets them), balanced: a paragraph that needs n lines is
    set in the narrowest width that still takes n, so no word is left alone on a last line."""
    lines = []
    for paragraph in text.split("\n"):
        words = paragraph.split(" ")
        greedy = _greedy(words, line_width)
        narrow, wide = max(set_width(word) for word in words), line_width
        for _ in range(24):  # bisection on the width: 24 halvings settle it far below a glyph
            middle = 0.5 * (narrow + wide)
            narrow, wide = (narrow, middle) if len(_greedy(words, middle)) <= len(greedy) else (middle, wide)
        lines += _greedy(words, wide) if len(greedy) > 1 else greedy
    return lines


def fit_caption(text: str, resolution: tuple[int, int], lines: int = CAPTION_LINES) -> str:
    """``text`` wrapped to the frame of ``resolution`` (its lines joined by newlines); ValueError
    saying why it does not fit: a word wider than a line (how many characters fit on one), more
    lines of its own than ``lines``, or more characters than ``lines`` lines take (how many fit)."""
    line_width = caption_width(resolution)
    wrapped = wrap(text, line_width)
    if len(wrapped) <= lines and all(set_width(line) <= line_width for line in wrapped):
        return "\n".join(wrapped)
    quoted = repr(text[:40] + "..." if len(text) > 40 else text)
    size = f"{resolution[0]}x{resolution[1]}"
    wide = next((word for word in text.split() if set_width(word) > line_width), None)
    if wide is not None:
        fit = math.floor(line_width / (set_width(wide) / len(wide)))
        raise ValueError(
            f"the caption {quoted} has a word wider than a line at {size}: {wide[:20] + '...' if len(wide) > 20 else wide!r} "
            f"({len(wide)} characters; about {fit} fit on a line)"
        )
    paragraphs = text.count("\n") + 1
    if paragraphs > lines:
        raise ValueError(
            f"the caption {quoted} has {paragraphs} lines of its own, more than the {lines} a caption shows"
        )
    characters = text.replace("\n", "")
    fit = math.floor(lines * line_width / (set_width(characters) / max(1, len(characters))))
    raise ValueError(
        f"the caption {quoted} ({len(characters)} characters) does not fit in {lines} lines at {size}: "
        f"about {fit} characters fit"
    )


# --- the readout: fixed-width fields, no padding -------------------------------------------


def _signed(pen, value, digits, y=0.0, scale=1.0):
    """A signed number, its sign always shown ("+" and "−" are equally wide, the digits all one
    width): the same width whatever the value. A value that rounds to zero is "+0.000"."""
    text = f"{abs(value):.{digits}f}"
    pen.put(MINUS if value < 0 and float(text) != 0.0 else "+", y=y, scale=scale)
    for character in text:
        pen.put(character, y=y, scale=scale)


def _significant(pen, value, figures, y=0.0, scale=1.0):
    """A number in [0, 10**figures) to ``figures`` significant digits ("5.730", "90.00", "360.0"):
    always ``figures`` digits and a point, so always the same width, with no blank padding."""
    decimals = figures - 1
    while decimals > 0 and round(value, decimals) >= 10 ** (figures - decimals):
        decimals -= 1
    end = pen.x + (figures * advance("0") + advance(".")) * scale
    for character in f"{value:.{decimals}f}":
        pen.put(character, y=y, scale=scale)
    pen.x = end  # exactly, whichever digit the point follows


def _sum(pen, values, units, digits, y=0.0, scale=1.0):
    """±a ± b i ± c j ...: the first sign shown, then "+" or "−" between spaced terms."""
    for n, (value, unit) in enumerate(zip(values, units)):
        if n:
            text = f"{abs(value):.{digits}f}"
            pen.x += advance(" ") * scale
            pen.put(MINUS if value < 0 and float(text) != 0.0 else "+", y=y, scale=scale)
            pen.x += advance(" ") * scale
            for character in text:
                pen.put(character, y=y, scale=scale)
        else:
            _signed(pen, value, digits, y=y, scale=scale)
        if unit:
            pen.put(unit, "bold", y=y, scale=scale)


def _readout_lines(w, digits, angle_figures, angles):
    x, y, z = (float(c) for c in w)
    half = math.hypot(x, y, z)
    if not (math.isfinite(half) and half <= math.pi * (1 + 1e-12)):
        raise ValueError(f"a readout needs a finite geodesic with |w| <= pi, got {[x, y, z]}")
    if angles not in quat.ANGLES:
        raise ValueError(f"angles must be one of {', '.join(quat.ANGLES)}, got {angles!r}")
    sine = math.sin(half) / half if half > 0 else 1.0
    pen = _Pen()
    pen.put("q")
    pen.x += advance(" ")
    equals = pen.x
    pen.put("=")
    pen.x += advance(" ")
    _sum(pen, (math.cos(half), sine * x, sine * y, sine * z), ("", "i", "j", "k"), digits)
    line_one = tuple(pen.glyphs)
    pen = _Pen()
    pen.x = equals
    pen.put("=")
    pen.x += advance(" ")
    pen.put("e")
    if angles == "degrees":
        _degrees_exponent(pen, (x, y, z), half, digits, angle_figures)
    else:
        _radians_exponent(pen, (x, y, z), half, digits)
    line_two = tuple(Glyph(g.character, g.style, g.x, g.y - LINE_SPACING, g.scale) for g in pen.glyphs)
    return line_one, line_two


_RAISED = {"y": SCRIPT_RAISE, "scale": SCRIPT_SCALE}


def _degrees_exponent(pen, w, half, digits, angle_figures):
    """(theta°/2)(±u_x i ± u_y j ± u_z k), raised: theta in degrees to ``angle_figures``
    significant digits, its field of one width; "(any axis)" at ±1."""
    no_axis = quat.any_axis(w, digits)
    pen.put("(", **_RAISED)
    angle = (0.0 if math.cos(half) > 0 else 360.0) if no_axis else math.degrees(2 * half)
    _significant(pen, angle, angle_figures, **_RAISED)
    for character in DEGREE + "/2)(":
        pen.put(character, **_RAISED)
    if no_axis:
        for n, word in enumerate(("any", "axis")):
            pen.x += advance(" ") * SCRIPT_SCALE if n else 0.0
            for character in word:
                pen.put(character, **_RAISED)
    else:
        _sum(pen, [c / half for c in w], ("i", "j", "k"), digits, **_RAISED)
    pen.put(")", **_RAISED)


def _radians_exponent(pen, w, half, digits):
    """theta/2 u, raised, as a class writes it (``quat.format_exponential``): theta/2 in radians,
    a multiple of pi as such ("(π/2)", "(3π/4)") and three places otherwise, a principal axis
    by its name with its sign in front ("−(π/2)k"), another as ±u_x i ± u_y j ± u_z k in
    brackets; at ±1 "0u" or "πu" and, on the line, ", any axis u"."""
    if quat.any_axis(w, digits):
        pen.put(quat.PI if math.cos(half) < 0 else "0", **_RAISED)
        pen.put("u", **_RAISED)
        pen.put(",")
        for word in ("any", "axis", "u"):
            pen.x += advance(" ")
            for character in word:
                pen.put(character)
        return
    u = [c / half for c in w]
    principal = quat.principal_axis(u, digits)
    if principal is not None and principal[1] < 0:
        pen.put(MINUS, **_RAISED)
    fraction = quat.pi_fraction(half)
    for character in f"({quat.pi_text(*fraction)})" if fraction else f"{half:.3f}":
        pen.put(character, **_RAISED)
    if principal is not None:
        pen.put("ijk"[principal[0]], "bold", **_RAISED)
        return
    pen.put("(", **_RAISED)
    _sum(pen, u, ("i", "j", "k"), digits, **_RAISED)
    pen.put(")", **_RAISED)


def readout(w: VectorLike, digits: int = 3, angle_figures: int = 4, angles: str = "radians") -> tuple[Glyph, ...]:
    """The readout of the state with geodesic w (|w| <= pi), as two lines of glyphs:

    q = ±r ± x i ± y j ± z k              (the tag's quaternion e^w, eq. 4)
      = e^{(theta/2)u}                    (eq. 5-6, the exponent raised and smaller)

    ``angles`` "radians" writes the exponent as a class does (``quat.format_exponential``):
    e^{(π/2)k}, e^{−(π/2)k}, e^{1.234(+0.600i + 0.000j + 0.800k)}, and at ±1 (``quat.any_axis``)
    e^{0u} or e^{πu}, ", any axis u". "degrees" writes (theta°/2)(±u_x i ± u_y j ± u_z k), theta in
    degrees to ``angle_figures`` significant digits in a field of one width ("any axis" at ±1).
    The first line's fields have one width whatever the value, and nothing is padded with
    blanks: from state to state only the characters change. The glyph count is always the same
    (blanks after the end where a form is shorter), as glyph instancing needs."""
    line_one, line_two = _readout_lines(w, digits, angle_figures, angles)
    full = _readout_glyph_count(digits, angle_figures)
    end = line_two[-1].x + line_two[-1].advance
    blanks = full - len(line_one) - len(line_two)
    return line_one + line_two + tuple(Glyph(" ", "regular", end, -LINE_SPACING) for _ in range(blanks))


@functools.cache
def _readout_glyph_count(digits, angle_figures):
    """How many glyphs every readout has: as many as the longest form (an axis, not a principal
    one, in degrees or in radians with a multiple of pi)."""
    longest = (0.0, 5 * math.pi / 6 * 0.6, 5 * math.pi / 6 * 0.8)
    return max(
        sum(map(len, _readout_lines(w, digits, angle_figures, angles)))
        for w in ((0.0, 0.0, 1.0), longest)
        for angles in quat.ANGLES
    )


def text_of(glyphs: Iterable[Glyph]) -> str:
    """Placed glyphs as plain text, a line each: a space where the pen skipped a gap (a blank or
    a space), "^" before a raised run (an exponent; in brackets when it has more than one glyph),
    "_" before a lowered one (a subscript). The readout's text for a web page, the panel or a
    test: 'q = +0.000 + 0.000i + 0.000j + 1.000k' and '= e^((π/2)k)'."""
    lines: dict[int, list[Glyph]] = {}
    for glyph in glyphs:
        lines.setdefault(round(-glyph.y / LINE_SPACING), []).append(glyph)
    text = []
    for number in sorted(lines):
        baseline, pen, script, line, run_start, run_count = -number * LINE_SPACING, None, "", "", 0, 0
        for glyph in sorted(lines[number], key=lambda g: g.x):
            if glyph.character == " ":
                continue
            shift = (
                "^"
                if glyph.y > baseline + 0.5 * SCRIPT_RAISE
                else "_"
                if glyph.y < baseline - 0.5 * SCRIPT_LOWER
                else ""
            )
            if script and shift != script:
                line = _braced(line, script, run_start, run_count)
            if (
                pen is not None
                and glyph.x - pen > 0.2 * glyph.scale
                and not (shift and shift != script)
                and not line.endswith("(")
            ):
                line += " "
            if shift and shift != script:
                line += shift
                run_start, run_count = len(line), 0
            line += glyph.character
            run_count += 1
            pen, script = glyph.x + glyph.advance, shift
        text.append(_braced(line, script, run_start, run_count) if script else line)
    return "\n".join(text)


def _braced(line, script, start, count):
    """``line`` with its raised run from ``start`` in brackets when it has more than one glyph."""
    return f"{line[:start]}({line[start:]})" if script == "^" and count > 1 else line


def glyph_indices(glyphs: Iterable[Glyph], glyph_set: Sequence[tuple[str, str]] = GLYPH_SET) -> list[int]:
    """The index in ``glyph_set`` of each glyph's (character, style); ValueError for one not in it."""
    index = {key: n for n, key in enumerate(glyph_set)}
    try:
        return [index[glyph.character, glyph.style] for glyph in glyphs]
    except KeyError as error:
        raise ValueError(f"glyph {error.args[0]!r} is not in the glyph set") from None
