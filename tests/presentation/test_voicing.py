"""A lesson voiced: captions in spoken words, each step's words, and the narration cues that a
voice's lengths give, checked against the narrated timeline pacing builds from them."""

from dataclasses import replace

import pytest

from qd_addon.presentation import captions, pacing, voicing
from qd_addon.presentation.program import parse

PROGRAM = "i pause j k trick reset"
FPS = 30


@pytest.mark.parametrize(
    ("caption", "said"),
    [
        ("belt trick: k\u00b2 = (\u2212k)\u00b2", "belt trick: k squared = \u2212k, squared."),
        ("k\u2074 = 1", "k to the power 4 = 1."),
        ("(\u22121) k\u00b2 = 1", "(\u22121) k squared = 1."),
        ("(i)\u00b3", "i, cubed."),
        ("\u00d7 i\nq = i", "\u00d7 i. q = i."),
        ("back to 1 after 720\u00b0", "back to 1 after 720\u00b0."),
        ("Multiply by i: the tag flips!", "Multiply by i: the tag flips!"),
        ("one & <two> &amp; three", "one & <two> &amp; three."),  # plain text, said as written: read once
        ("a\x00b\tc", "a b c."),
        ("  \n \n", ""),
    ],
)
def test_a_caption_in_spoken_words(caption, said):
    assert voicing.spoken(caption) == said


@pytest.fixture(scope="module")
def lesson():
    line = pacing.schedule(parse(PROGRAM), pacing.Pace(fps=FPS))
    return line, captions.cues(line)


def test_each_steps_words_are_its_captions(lesson):
    """A step (after the lead-in's "q = 1") gets the captions that start within it; the pause
    holds the caption of the state before it."""
    words = voicing.step_words(*lesson)
    assert words == [
        "\u00d7 i\nq = i",
        "q = i",
        "\u00d7 j\ni j = k",
        "\u00d7 k\nk k = \u22121",
        "belt trick: k\u00b2 = (\u2212k)\u00b2\n\u22121 again, the twist reversed",
        "reset\nback to 1",
    ]
    said = voicing.to_say(words)
    assert said[1] == ""  # the pause says nothing: its caption was just said
    assert said[0] == "\u00d7 i. q = i." and said[4].startswith("belt trick: k squared")


SPEECH = [4000, 0, 500, 2000, 4200, 100]  # ms a step: the first longer than its move and hold, the pause silent


def test_the_voiced_cues_pace_each_step_to_its_speech(lesson):
    """pacing's narrated timeline from the cues: each step starts on its cue's frame; a spoken
    step's state is held until its speech has ended and a breath after it (at least 0.3 s),
    and never shorter than the pace's own hold; a silent step keeps its length."""
    line, _ = lesson
    cues, end = voicing.voiced_cues(line, SPEECH)
    narrated = pacing.schedule(parse(PROGRAM), replace(line.pace, narration=tuple(cues)))
    steps, plain = narrated.segments[1:], line.segments[1:]
    assert [segment.start for segment in steps] == [round(start * FPS / 1000) for start, _ in cues]
    assert steps[0].start == plain[0].start  # the lead-in is as long
    for (start, stop), next_cue, speech, segment, before in zip(cues, cues[1:], SPEECH, steps, plain):
        assert segment.end - segment.start >= before.end - before.start  # never quicker than the pace
        if speech:
            assert stop - start == speech
            assert next_cue[0] - stop >= 0.3 * 1000  # the breath between the speech and the next step
            assert segment.end / FPS >= stop / 1000 + 0.3
        else:
            assert segment.end - segment.start == before.end - before.start
    # 4 s of speech and a breath outlast the first move and its hold (4 s)
    assert steps[0].end - steps[0].start > plain[0].end - plain[0].start
    # the last step's hold is the sound's (the movie lasts as long): as the pace holds it, its 0.1 s of speech shorter
    assert round(end * FPS / 1000) == steps[-1].start + plain[-1].end - plain[-1].start >= steps[-1].end


def test_a_speech_count_unlike_the_steps_is_refused(lesson):
    with pytest.raises(ValueError, match="5 speeches for the 6 steps"):
        voicing.voiced_cues(lesson[0], SPEECH[:5])
