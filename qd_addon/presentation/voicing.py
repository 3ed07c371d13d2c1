"""A lesson voiced: each step's words as a speech engine should say them, and the narration cues
that make each step last until its speech is over.

A step's words are its captions (the cues that start within it) or a teacher's narration, one
text a step. Each line is said as a sentence, in words an engine reads right (k² as "k
squared"); a line that repeats the line said just before it (a pause's held caption) is not
said again. A step's speech starts with its move, and the next step starts once both the pace's
own hold is over and the speech has ended with a breath after it (``BREATH_SECONDS``). The
result is a narration (``pacing.Pace.narration``: a (start, end) cue a step, in whole
milliseconds), so a voiced lesson is paced as a narrated one: the schedule is not changed here.
"""

import re
from collections.abc import Sequence

from .captions import Cue
from .pacing import Schedule
from .typeset import SUPERSCRIPT_DIGITS

BREATH_SECONDS = 0.5  # silence after each step's speech before the next step starts
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
_POWER = re.compile(rf"(\([^()]*\)|\S)([{SUPERSCRIPT_DIGITS}]+)")
_POWERS = {"2": "squared", "3": "cubed"}


def _power(match):
    base, exponent = match.group(1), match.group(2).translate(str.maketrans(SUPERSCRIPT_DIGITS, "0123456789"))
    words = _POWERS.get(exponent, f"to the power {exponent}")
    return f"{base[1:-1]}, {words}," if base.startswith("(") else f"{base} {words}"


def spoken(text: str) -> str:
    """A caption (plain text: a narration's cues are read from WebVTT once, by
    ``captions.parse_webvtt``) as an engine should say it: control characters as spaces, powers
    in words ("k² = (−k)²": "k squared = −k, squared"), each line a sentence."""
    sentences = []
    for line in text.splitlines():
        line = " ".join(_POWER.sub(_power, _CONTROL.sub(" ", line)).split()).rstrip(",")
        if line:
            sentences.append(line if line[-1] in ".!?:;" else line + ".")
    return " ".join(sentences)


def step_words(schedule: Schedule, cue_list: Sequence[Cue]) -> list[str]:
    """The captions of each step of ``schedule`` (its segments after the lead-in) from its cues
    (``cue_list``, milliseconds from frame 0): the texts of the cues that start within the step,
    in order, a cue's text repeated by the cue after it once."""
    fps, words = schedule.pace.fps, []
    for segment in schedule.segments[1:]:
        start, end = round(segment.start * 1000 / fps), round(segment.end * 1000 / fps)
        texts = [cue.text for cue in cue_list if start <= cue.start < end]
        words.append("\n".join(text for n, text in enumerate(texts) if n == 0 or text != texts[n - 1]))
    return words


def to_say(texts: Sequence[str]) -> list[str]:
    """What to say for each step's text (``spoken``): '' for a step with nothing new, its lines
    left out where each repeats the line said before it."""
    said, result = None, []
    for text in texts:
        lines = []
        for line in text.splitlines():
            line = spoken(line)
            if line and line != said:
                lines.append(line)
                said = line
        result.append(" ".join(lines))
    return result


def voiced_cues(
    schedule: Schedule, speech_ms: Sequence[int], breath_seconds: float = BREATH_SECONDS
) -> tuple[list[tuple[int, int]], int]:
    """The narration cues of ``schedule`` (unnarrated) voiced: [(start, end) ms] a step, from
    ``speech_ms`` (how long each step's speech lasts, 0 for a silent step), and the lesson's
    end (ms). A step starts on a frame, as its move did, once the step before has both run its
    own length and, spoken, ended its speech ``breath_seconds`` before; a spoken step's cue is
    its speech, a silent one's its own length. ValueError for a speech count unlike the steps."""
    steps, pace = schedule.segments[1:], schedule.pace
    if len(speech_ms) != len(steps):
        raise ValueError(f"{len(speech_ms)} speeches for the {len(steps)} steps: give one per step")
    frame, cues = steps[0].start, []
    for segment, speech in zip(steps, speech_ms):
        start = round(frame * 1000 / pace.fps)
        length = segment.end - segment.start
        if speech > 0:
            cues.append((start, start + speech))
            length = max(length, pace.frames((start + speech) / 1000 + breath_seconds) - frame)
        else:
            cues.append((start, round((frame + length) * 1000 / pace.fps)))
        frame += length
    return cues, round(frame * 1000 / pace.fps)
