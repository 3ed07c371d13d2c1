"""Captions for every step, as WebVTT, SRT and chapter marks."""

import itertools
import re

import numpy as np
import pytest

from qd_addon.core import quat
from qd_addon.presentation.captions import (
    Cue,
    chapters,
    cues,
    ffmetadata,
    parse_subtitles,
    parse_webvtt,
    srt,
    state_name,
    webvtt,
)
from qd_addon.presentation.pacing import Pace, schedule
from qd_addon.presentation.program import parse

TOUR = "i reset j reset k reset i j k hold:k:360"
UNITS = {"1": [1, 0, 0, 0], "i": [0, 1, 0, 0], "j": [0, 0, 1, 0], "k": [0, 0, 0, 1]}


def name_of(q):
    for name, unit in UNITS.items():
        for sign, prefix in ((1, ""), (-1, "\u2212")):
            if np.allclose(q, sign * np.array(unit), atol=1e-9):
                return prefix + name
    raise AssertionError(q)


def test_subtitle_files_for_a_small_program():
    """ "i j" at 30 fps: 19 frames of 1, 44 of motion and 76 held for each multiplication."""
    cue_list = cues(schedule(parse("i j"), Pace(fps=30)))
    expected = [
        (0, 633, "q = 1"),
        (633, 2100, "\u00d7 i"),
        (2100, 4633, "q = i"),
        (4633, 6100, "\u00d7 j"),
        (6100, 8633, "i j = k"),
    ]
    assert [(cue.start, cue.end, cue.text) for cue in cue_list] == expected
    assert srt(cue_list).startswith("1\n00:00:00,000 --> 00:00:00,633\nq = 1\n\n2\n00:00:00,633 --> 00:00:02,100\n")
    assert webvtt(cue_list) == (
        "WEBVTT\n\n1\n00:00:00.000 --> 00:00:00.633\nq = 1\n\n"
        "2\n00:00:00.633 --> 00:00:02.100\n\u00d7 i\n\n"
        "3\n00:00:02.100 --> 00:00:04.633\nq = i\n\n"
        "4\n00:00:04.633 --> 00:00:06.100\n\u00d7 j\n\n"
        "5\n00:00:06.100 --> 00:00:08.633\ni j = k\n\n"
    )
    assert (
        srt([Cue(3_723_004, 3_723_005, "late\ntwo lines")]) == "1\n01:02:03,004 --> 01:02:03,005\nlate\ntwo lines\n\n"
    )


@pytest.mark.parametrize(
    "program",
    [
        TOUR,
        "hold:k:720",
        'k k trick pause "own" i +"more" j hold:-j:90 k',
        "reset",
        'i "x" j ="y" +"z" k ="w" pause ="p"',
    ],
)
def test_cues_cover_the_movie_in_order(program):
    result = schedule(parse(program), Pace(fps=24))
    cue_list = cues(result)
    assert cue_list[0].start == 0 and cue_list[-1].end == round(result.frames * 1000 / 24)
    for a, b in zip(cue_list, cue_list[1:]):
        assert a.start < a.end == b.start
    for segment in result.segments:
        start, end = round(segment.start * 1000 / 24), round(segment.end * 1000 / 24)
        assert any(start <= cue.start and cue.end <= end for cue in cue_list)
    assert parse_subtitles(webvtt(cue_list)) == cue_list == parse_subtitles(srt(cue_list))
    assert all("-" not in cue.text for cue in cue_list if "own" not in cue.text)  # true minus signs only
    assert len(chapters(result)) == len(result.segments)


def test_the_tour_says_what_happens():
    result = schedule(parse(TOUR), Pace(fps=30))
    texts = [cue.text for cue in cues(result)]
    for text in (
        "q = i",
        "q = j",
        "q = k",
        "i j = k",
        "k k = \u22121",
        "back to 1",
        "belt trick: k\u00b2 = (\u2212k)\u00b2",
        "(\u22121) k\u00b2 = 1\nback to 1 after 720\u00b0",
    ):
        assert text in texts
    assert texts.count("\u00d7 i") == 2 and texts.count("reset") == 3
    # the trick's cue is shown while the tag is at -1 and w crosses from pi k to -pi k
    (trick_cue,) = [cue for cue in cues(result) if cue.text.startswith("belt trick")]
    frames = np.arange(round(trick_cue.start * 30 / 1000), round(trick_cue.end * 30 / 1000))
    assert len(frames) >= 60
    np.testing.assert_array_equal(result.q[frames], np.tile([-1.0, 0, 0, 0], (len(frames), 1)))
    assert result.w[frames[0]][2] > 3.0 and result.w[frames[-1]][2] < -3.0


def test_products_are_multiplied_out():
    axes = ["i", "j", "k", "-i", "-j", "-k"]
    for a, b in itertools.product(axes, axes):
        product = quat.mul(quat.exp(np.pi / 2 * quat.axis_vector(a)), quat.exp(np.pi / 2 * quat.axis_vector(b)))
        held = cues(schedule(parse(f"{a} {b}")))[-1].text.split("\n")
        left = " ".join("(\u2212" + x[1:] + ")" if x.startswith("-") else x for x in (a, b))
        assert held[0] == f"{left} = {name_of(product)}"


def test_holds_and_tricks():
    texts = [cue.text for cue in cues(schedule(parse("hold:k:720")))]
    assert texts == [
        "q = 1",
        "holding k",
        "belt trick: k\u00b2 = (\u2212k)\u00b2",
        "holding k: the twist unwinds, the exponent shrinks to 0",
        "k\u2074 = 1\nback to 1 after 720\u00b0",
    ]
    texts = [cue.text for cue in cues(schedule(parse("-j -j trick hold:i:90")))]
    assert "belt trick: (\u2212j)\u00b2 = j\u00b2" in texts and "\u22121 again, the twist reversed" in texts
    assert texts[-1] == "i held through 90\u00b0"
    for program in ("i -i k k reset", "i i -i -i"):  # no trick: a twist undone, not a 720-degree turn
        assert "after 720" not in " ".join(cue.text for cue in cues(schedule(parse(program))))
    assert cues(schedule(parse("i i i i")))[-1].text == "(\u2212i) i = 1\nback to 1 after 720\u00b0"


@pytest.mark.parametrize("program", ["hold:k:720", "k k hold:k:360", "-i -i hold:-i:360"])
def test_after_the_belt_trick_the_hold_is_captioned_by_what_the_readout_shows(program):
    """The trick ends on -pi u exactly (u the key held); from there, while the caption says the
    twist unwinds and the exponent shrinks to 0, the readout's exponent is |w| along -u
    (e^{-|w| u}), shrinking at every frame the tag moves, to 0 on the frame it ends (where the
    state reached is shown)."""
    line = schedule(parse(program))
    axis = program.split(":")[1]
    u = quat.axis_vector(axis)
    (cue,) = [cue for cue in cues(line) if "unwinds" in cue.text]
    assert cue.text == f"holding {axis.replace('-', chr(0x2212))}: the twist unwinds, the exponent shrinks to 0"
    first, last = (round(ms * line.pace.fps / 1000) for ms in (cue.start, cue.end))
    np.testing.assert_allclose(line.w[first - 1], -np.pi * u, atol=1e-12)  # where the trick ends
    assert np.all(line.q[first - 1] == [-1, 0, 0, 0])
    lengths = np.linalg.norm(line.w[first - 1 : last + 1], axis=1)
    np.testing.assert_allclose(line.w[first - 1 : last + 1], -lengths[:, None] * u, atol=1e-12)
    assert np.all(np.diff(lengths) <= 0) and lengths[-1] < 1e-9


def test_user_captions_replace_or_add():
    cue_list = cues(schedule(parse('"a flip" i +"then a spin" j')))
    assert [cue.text for cue in cue_list] == ["q = 1", "a flip", "\u00d7 j\nthen a spin", "i j = k\nthen a spin"]


def test_a_states_caption_is_shown_while_it_is_held():
    """``="text"`` after a move captions the state it reaches: from the arrival to the next move;
    the motion keeps its own caption, generated or written."""
    result = schedule(parse('i j +"the twist tells" k ="i j k = −1" reset "undo" i ="q = i again"'), Pace(fps=30))
    cue_list = cues(result)
    k, reset, i = result.segments[3], result.segments[4], result.segments[5]
    ms = [round(frame * 1000 / 30) for frame in (k.start, k.still, k.end, reset.end, i.still, i.end)]
    assert (ms[0], ms[1], "× k\nthe twist tells") in [(c.start, c.end, c.text) for c in cue_list]
    assert (ms[1], ms[2], "i j k = −1\nthe twist tells") in [(c.start, c.end, c.text) for c in cue_list]
    assert [c.text for c in cue_list if ms[2] <= c.start < ms[3]] == ["reset", "back to 1"]
    assert [(c.start, c.end, c.text) for c in cue_list if c.start >= ms[3]] == [
        (ms[3], ms[4], "undo"),
        (ms[4], ms[5], "q = i again"),
    ]
    assert chapters(result)[3] == (k.start / 30, "i j k = −1")


def test_state_names():
    assert state_name([-1, 0, 0, 0]) == "\u22121" and state_name([0, 0, -1, 1e-9]) == "\u2212j"
    assert state_name([0.6, 0.8, 0, 0]) is None


def test_bad_subtitles_are_named():
    with pytest.raises(ValueError, match="block 2 does not parse"):
        parse_subtitles("1\n00:00:00,000 --> 00:00:01,000\na\n\n2\n00:00:01 --> 00:00:02\nb\n\n")


def test_chapters_and_ffmetadata():
    marks = chapters(schedule(parse("i j"), Pace(fps=30)))
    assert marks == [(0.0, "q = 1"), (19 / 30, "q = i"), (139 / 30, "i j = k")]
    assert ffmetadata([(0.0, "q = 1"), (0.5, "a=b; c")], 2.0) == (
        ";FFMETADATA1\n[CHAPTER]\nTIMEBASE=1/1000\nSTART=0\nEND=500\ntitle=q \\= 1\n"
        "[CHAPTER]\nTIMEBASE=1/1000\nSTART=500\nEND=2000\ntitle=a\\=b\\; c\n"
    )


def test_a_teachers_webvtt_is_read_as_written():
    text = (
        "\ufeffWEBVTT - my lesson\r\n\r\nNOTE written by hand\r\nover two lines\r\n\r\n"
        "STYLE\n::cue { color: white }\n\n"
        "intro\n00:01.500 --> 00:04.000 align:center line:10%\nThis is one,\nthe start.\n\n"
        "01:02:03.004 --> 01:02:05.000\nk &amp; \u2212k\n"
    )
    assert parse_webvtt(text) == [Cue(1500, 4000, "This is one,\nthe start."), Cue(3723004, 3725000, "k & \u2212k")]
    for bad, message in (
        ("1\n00:00.000 --> 00:01.000\nx\n", "line 1 .* starts with WEBVTT"),
        ("WEBVTT\n\n00:00.000 -> 00:01.000\nx\n", "line 3 is not a cue timing"),
        ("WEBVTT\n\n00:00.000 --> 00:01.000\n", "the cue at line 3 has no text"),
        ("WEBVTT\n\nid\n00:00.000 --> 00:01.000\n\n", "the cue at line 4 has no text"),
    ):
        with pytest.raises(ValueError, match=message):
            parse_webvtt(bad)


@pytest.mark.parametrize(
    "written, plain",
    [
        ("k &amp; \u2212k", "k & \u2212k"),  # WebVTT's escapes, read once
        ("&lt;b&gt; is a tag", "<b> is a tag"),  # escaped markup is text
        ("a <b>bold</b> word", "a bold word"),  # markup is read, not shown
        ("<v Teacher>i j = k</v>", "i j = k"),
        ("<c.loud>loud</c> and <i>slanted</i> <u>under</u>", "loud and slanted under"),
        ("<00:00:01.000>timed <lang en>words</lang>", "timed words"),
        ("&#x2212;1 &#8722;1 &minus;1", "\u22121 \u22121 \u22121"),  # character references, named or numbered
        ("no&nbsp;break", "no\u00a0break"),
        ("an unclosed <b tag", "an unclosed"),
        ("&amp;amp; is written &amp;amp;", "&amp; is written &amp;"),
    ],
)
def test_a_narrations_markup_and_references_are_read_once_to_plain_text(written, plain):
    (cue,) = parse_webvtt(f"WEBVTT\n\n00:00.000 --> 00:01.000\n{written}\n")
    assert cue.text == plain


def test_plain_text_is_escaped_once_in_each_format_written():
    cues = parse_webvtt("WEBVTT\n\n00:00.000 --> 00:01.000\nA &amp; B <b>bold</b> &lt;i&gt;\n")
    assert webvtt(cues).endswith("A &amp; B bold &lt;i&gt;\n\n")  # written once: the reader's escapes, no tag
    assert srt(cues).endswith("A & B bold <\u2060i>\n\n")  # SubRip has no escapes: a word joiner keeps <i> text
    assert parse_webvtt(webvtt(cues)) == cues  # read again, the same plain text: nothing grows on each run


@pytest.mark.parametrize("identifier", ["NOTEBOOK", "NOTE1", "NOTE-1", "STYLE", "REGION", "STYLES of hold"])
def test_a_cue_whose_identifier_starts_like_a_block_keyword_is_a_cue(identifier):
    text = f"WEBVTT\n\nNOTE a comment\n\n{identifier}\n00:00.000 --> 00:01.000\nfirst\n\nNOTE\ntwo lines\n\n"
    text += "NOTE\tafter a tab\n\n00:02.000 --> 00:03.000\nsecond\n"
    assert parse_webvtt(text) == [Cue(0, 1000, "first"), Cue(2000, 3000, "second")]


@pytest.mark.parametrize(
    "timing, named",
    [
        ("2000:00:00.000 --> 2000:00:01.000", "line 3: a cue time of 2000 hours is past 24"),
        ("9" * 400 + ":00:00.000 --> " + "9" * 400 + ":00:01.000", "line 3: a cue time of 999999999999... hours"),
        ("00:00.000 --> 100:00:00.000", "line 3: a cue time of 100 hours"),
        ("00:00.000 --> 24:00:00.001", "line 3: a cue time past 24 hours"),
    ],
)
def test_cue_times_are_bounded_before_any_arithmetic_on_them(timing, named):
    with pytest.raises(ValueError, match=re.escape(named)):
        parse_webvtt(f"WEBVTT\n\n{timing}\nx\n")
    assert parse_webvtt("WEBVTT\n\n00:00.000 --> 24:00:00.000\nx\n") == [Cue(0, 86_400_000, "x")]
