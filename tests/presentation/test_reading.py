"""Captions a class can read: every caption, generated or written, on screen at least 2 s and at
least its characters / 15 seconds (between Netflix's 17 characters a second for adults and 13 for
children; DCMP's 2 s least for educational media), the first state's included. The holds
lengthen, the moves keep their speed. Measured on the WebVTT and SRT text as written, read back
by a parser of this test's own."""

import math
import re

import numpy as np
import pytest

from qd_addon.presentation import captions
from qd_addon.presentation.pacing import Pace, schedule
from qd_addon.presentation.program import parse

RATE, LEAST = 15.0, 2.0  # characters a second, seconds
MINUS = "\u2212"
PROGRAMS = [
    "i j",
    "i reset j reset k reset i j reset k k hold:k:360",
    "hold:k:720",
    "i i i i",
    "-j -j trick hold:i:90",
    '"this is 1: the label 1 faces you" pause:1.5 i',
    '"a flip" i ="the tag reads i" "a spin" j ="i j = k" +"a turn" k',
    '"a caption written before a move: 59 characters, long enough" i ="and a caption for the state it reaches, longer than its hold" j',
    f'k k ="k k = {MINUS}1: the labels carry no sign; the belt\'s twist tells {MINUS}1 from 1" hold:k:360',
    '"a pause with a caption long enough to outlast it by far" pause:0.5 k',
]
TIMING = re.compile(r"(\d+):(\d\d):(\d\d)[.,](\d{3}) --> (\d+):(\d\d):(\d\d)[.,](\d{3})")


def read_subtitles(text):
    """[(start ms, end ms, the lines as read)] of a WebVTT or SRT file's text: blocks split at
    blank lines, the timing line found by its arrow, WebVTT's &amp; &lt; &gt; and SRT's word
    joiners undone."""
    cues = []
    for block in text.replace("\r\n", "\n").split("\n\n"):
        lines = block.strip("\n").split("\n")
        timed = [n for n, line in enumerate(lines) if "-->" in line]
        if not timed:
            continue
        h1, m1, s1, f1, h2, m2, s2, f2 = map(int, TIMING.search(lines[timed[0]]).groups())
        words = [line.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&") for line in lines[timed[0] + 1 :]]
        words = [line.replace("\u2060", "") for line in words]
        start = ((h1 * 60 + m1) * 60 + s1) * 1000 + f1
        end = ((h2 * 60 + m2) * 60 + s2) * 1000 + f2
        cues.append((start, end, words))
    return cues


def too_short(text):
    """The cues of a subtitle file's text shown for less than max(2 s, characters / 15 s), the
    characters being its lines joined by spaces: [(text, seconds shown, seconds needed)]."""
    short = []
    for start, end, lines in read_subtitles(text):
        words = " ".join(lines)
        needed = max(LEAST, len(words) / RATE)
        if (end - start) / 1000 < needed:
            short.append((words, (end - start) / 1000, round(needed, 3)))
    return short


def readable(program, pace=None):
    return captions.readable(schedule(parse(program), pace or Pace()))


@pytest.mark.parametrize("program", PROGRAMS)
def test_every_caption_is_on_screen_long_enough_to_read(program):
    line = readable(program)
    cue_list = captions.cues(line)
    for text in (captions.webvtt(cue_list), captions.srt(cue_list)):
        assert read_subtitles(text)[0][0] == 0 and too_short(text) == []
    assert cue_list[-1].end == round(line.frames * 1000 / line.pace.fps)


@pytest.mark.parametrize("fps", [2, 24, 30, 60])
def test_at_any_frame_rate(fps):
    line = readable(PROGRAMS[7], Pace(fps=fps))
    assert too_short(captions.webvtt(captions.cues(line))) == []


def test_the_measure_sees_the_captions_as_they_were():
    """Before: "q = 1" 0.63 s, each x i 1.47 s, the tour's k k caption (68 characters) 2.53 s."""
    before = too_short(captions.webvtt(captions.cues(schedule(parse(PROGRAMS[8])))))
    assert ("q = 1", 0.633, 2.0) in before
    assert ("\u00d7 k", 1.467, 2.0) in before
    assert any(
        "no sign" in words and shown == 2.533 and needed == pytest.approx(68 / 15, abs=1e-3)
        for words, shown, needed in before
    )


def runs(line):
    """The schedule as runs of one state: [(w, frames)]."""
    found = []
    for w in line.w:
        if found and np.array_equal(found[-1][0], w):
            found[-1][1] += 1
        else:
            found.append([w, 1])
    return found


@pytest.mark.parametrize("program", PROGRAMS)
def test_the_holds_lengthen_and_the_moves_keep_their_speed(program):
    """The same states in the same order, each step of a move from one frame to the next as it
    was (so the tag's speed too); only the frames a state is held for grow."""
    before, after = runs(schedule(parse(program))), runs(readable(program))
    assert len(before) == len(after)
    for (w0, n0), (w1, n1) in zip(before, after):
        np.testing.assert_array_equal(w0, w1)
        assert n1 >= n0
    assert sum(n for _, n in after) > sum(n for _, n in before)


def test_a_caption_written_before_a_move_is_read_over_the_still_tag_then_the_tag_moves():
    line = readable(PROGRAMS[7])
    written = next(cue for cue in captions.cues(line) if cue.text.startswith("a caption written"))
    first, last = (round(ms * line.pace.fps / 1000) for ms in (written.start, written.end))
    moving = np.flatnonzero(np.any(np.diff(line.w, axis=0) != 0, axis=1)) + 1  # frames that differ from the one before
    in_cue = moving[(moving >= first) & (moving < last)]
    assert (written.end - written.start) / 1000 >= 59 / RATE
    assert in_cue[0] > first + line.pace.fps  # a second and more of reading with the tag still
    assert in_cue[-1] == last - 1  # then the move, to its end, at its own speed
    assert len(in_cue) == len(moving[(moving > 0) & (moving <= in_cue[-1])])  # the whole of the first move


def test_a_narrated_timeline_keeps_its_teachers_times():
    pace = Pace(narration=((1000, 1500), (3000, 3200)))
    line = schedule(parse("i j"), pace)
    assert captions.readable(line) is line


def test_a_lesson_held_past_its_longest_is_refused():
    pace = Pace(max_frames=300)
    line = schedule(
        parse('"a caption long enough to hold the state far beyond three hundred frames' + " and more" * 10 + '" i'),
        pace,
    )
    assert line.frames <= 300
    with pytest.raises(ValueError, match="would pass 300 frames .* long enough to read"):
        captions.readable(line)


def test_reading_time():
    assert captions.reading_seconds("q = 1") == LEAST
    assert captions.reading_seconds("x" * 45) == 3.0
    assert captions.reading_seconds("one\ntwo") == LEAST  # its lines joined by a space: 7 characters
    assert captions.reading_milliseconds("x" * 46) == math.ceil(46 / RATE * 1000)
    for fps in (2, 24, 30):
        frames = captions.reading_frames("x" * 46, fps)
        assert all(round((a + frames) * 1000 / fps) - round(a * 1000 / fps) >= 3067 for a in range(200))
