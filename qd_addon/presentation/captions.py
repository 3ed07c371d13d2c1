"""The words of a lesson: a caption for every step of a schedule, as subtitles and chapters.

Each segment of a ``pacing.Schedule`` gets cues in order, never overlapping, covering the
movie: while the tag moves, what is done ("× i", "holding k"); while the belt trick runs,
"belt trick: k² = (−k)²" (section 3, figure 3); while the state is held, its algebra
("i j = k", "k k = −1", eq. 1), multiplied out to the state reached when it is one of ±1,
±i, ±j, ±k. A return to 1 with the belt untwisted after a belt trick is the tag's
720-degree turn (section 5.1): "back to 1 after 720°" (undoing a 360-degree twist is not). A move's own caption
(``"text"`` in the program) replaces its cues; an added one (``+"text"``) is a further line
of each; the caption of the state it reaches (``="text"`` after it) replaces the cue of the
hold.

Text uses the true minus sign U+2212, × U+00D7 and superscript digits. Times are whole
milliseconds, computed once per frame boundary, so WebVTT and SRT carry identical timing.
"""

import html
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import PurePath

import numpy as np

from ..core.quat import QuaternionLike
from .pacing import Schedule
from .program import BeltTrick, Multiply, MultiplyBy, Pause, Reset, Turn
from .typeset import MINUS, SUPERSCRIPT_DIGITS, TIMES

SUPERSCRIPTS = str.maketrans("0123456789", SUPERSCRIPT_DIGITS)
_NAMED = {(1, 0, 0, 0): "1", (0, 1, 0, 0): "i", (0, 0, 1, 0): "j", (0, 0, 0, 1): "k"}
_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Cue:
    """A caption shown from ``start`` to ``end`` (milliseconds, end exclusive)."""

    start: int
    end: int
    text: str


def signed(name: str) -> str:
    """'-k' as '−k' (true minus)."""
    return name.replace("-", MINUS)


def state_name(q: QuaternionLike) -> str | None:
    """'1', '−1', 'i', '−k'... for a q within 1e-6 of one of them, else None."""
    q = np.asarray(q, dtype=float)
    for unit, name in _NAMED.items():
        for sign, prefix in ((1.0, ""), (-1.0, MINUS)):
            if np.max(np.abs(q - sign * np.array(unit))) <= _TOLERANCE:
                return prefix + name
    return None


def _factor(name):
    return f"({name})" if name.startswith(MINUS) else name


def _power(name, exponent):
    return _factor(name) + (str(exponent).translate(SUPERSCRIPTS) if exponent != 1 else "")


def _trick_text(axis_name):
    if axis_name is None:
        return "belt trick"
    opposite = axis_name[1:] if axis_name.startswith(MINUS) else MINUS + axis_name
    return f"belt trick: {_power(axis_name, 2)} = {_power(opposite, 2)}"


def _axis_of(w):
    """The name of the principal axis along w ('k', '−i'...), or None."""
    length = float(np.linalg.norm(w))
    if length == 0.0:
        return None
    return state_name(np.concatenate([[0.0], np.asarray(w) / length]))


def _algebra(before, move, after):
    """'i j = k' for the move from state ``before`` to ``after`` (names, or None when not named);
    from 1, 'q = i' for one factor and 'k⁴ = 1' for a power; None if there is no such equation."""
    if isinstance(move, MultiplyBy):
        return None
    if isinstance(move, Multiply):
        factor, power = _factor(signed(move.axis)), False
    else:
        exponent = move.degrees / 180.0
        if not math.isclose(exponent, round(exponent), abs_tol=1e-9):
            return None
        factor, power = _power(signed(move.axis), round(exponent)), round(exponent) != 1
    if after is None or before is None:
        return None
    if before == "1":
        return f"{factor} = {after}" if power else f"q = {after}"
    return f"{_factor(before)} {factor} = {after}"


class _Words:
    """The cue texts of each segment, tracking whether a belt trick has happened since 1."""

    def __init__(self, schedule):
        self.schedule, self.tricked = schedule, False

    def held(self, segment, before):
        """The text while the state ``segment`` reached is held."""
        move, after = segment.move, state_name(segment.state.q)
        self.tricked = self.tricked or bool(segment.tricks)
        if move is None:
            return f"q = {after}" if after else "the start"
        if isinstance(move, Pause):
            return None
        if isinstance(move, Reset):
            text = "back to 1"
        elif isinstance(move, BeltTrick):
            text = f"{MINUS}1 again, the twist reversed"
        else:
            text = _algebra(before, move, after) or (
                f"{signed(move.axis)} held through {move.degrees:g}\u00b0"
                if isinstance(move, Turn)
                else self.moving(segment)
            )
        if after == "1" and np.linalg.norm(segment.state.w) < 1e-6:
            if self.tricked and not isinstance(move, Reset):
                text += "\nback to 1 after 720\u00b0"
            self.tricked = False
        return text

    def turning(self, segment, first, last):
        """The text while the tag turns over frames [first, last) of ``segment``: ``moving``'s, and
        for a hold whose twist unwinds there to none (after its belt trick) what the readout shows."""
        move, w = segment.move, self.schedule.w
        if isinstance(move, Turn) and last > first and np.linalg.norm(w[last - 1]) < 1e-6 < np.linalg.norm(w[first]):
            return f"holding {signed(move.axis)}: the twist unwinds, the exponent shrinks to 0"
        return self.moving(segment)

    @staticmethod
    def moving(segment):
        move = segment.move
        if isinstance(move, Multiply):
            return f"{TIMES} {_factor(signed(move.axis))}"
        if isinstance(move, MultiplyBy):
            return f"{TIMES} {move.name}"
        if isinstance(move, Turn):
            return f"holding {signed(move.axis)}"
        if isinstance(move, Reset):
            return "reset"
        return None

    def trick(self, segment, frame):
        return _trick_text(_axis_of(self.schedule.w[frame - 1]))


def _milliseconds(frame, fps):
    return round(frame * 1000 / fps)


def _segment_cues(schedule):
    """The cues of each segment, [[Cue]], in order."""
    words, fps, result, before, previous_held = _Words(schedule), schedule.pace.fps, [], None, None
    for segment in schedule.segments:
        held = words.held(segment, before)
        held = previous_held if held is None else held
        parts, edge = [], segment.start
        for a, b in segment.tricks:
            b = min(b, segment.still)  # a trick that ends the move ends on the state reached
            parts += [(edge, a, words.turning(segment, edge, a)), (a, b, words.trick(segment, a))]
            edge = b
        parts += [
            (edge, segment.still, words.turning(segment, edge, segment.still + 1)),
            (segment.still, segment.end, held),
        ]
        move = segment.move
        if move is not None and move.caption is not None:
            parts = [(segment.start, segment.end, move.caption)]
        if move is not None and move.reached is not None:
            parts = [(start, min(end, segment.still), text) for start, end, text in parts]
            parts.append((segment.still, segment.end, move.reached))
        segment_cues = []
        for start, end, text in parts:
            if end > start:
                text = text or held
                if move is not None and move.added:
                    text = f"{text}\n{move.added}"
                segment_cues.append(Cue(_milliseconds(start, fps), _milliseconds(end, fps), text))
        result.append(segment_cues)
        before, previous_held = state_name(segment.state.q), held
    return result


def cues(schedule: Schedule) -> list[Cue]:
    """The cues of a schedule: one or more a segment, in order, contiguous, covering the movie."""
    return [cue for segment_cues in _segment_cues(schedule) for cue in segment_cues]


# --- reading time -------------------------------------------------------------------------

READING_RATE = 15.0  # characters a second: between Netflix's 17 for adults and 13 for children
SHORTEST_CAPTION_SECONDS = 2.0  # the least a caption stays in educational media (DCMP)
_MAX_READINGS = 8


def reading_seconds(text: str) -> float:
    """How long a caption stays on screen at least: its characters (its lines joined by spaces)
    at READING_RATE a second, and never less than SHORTEST_CAPTION_SECONDS."""
    return max(SHORTEST_CAPTION_SECONDS, len(" ".join(lines_of(text))) / READING_RATE)


def reading_milliseconds(text: str) -> int:
    """``reading_seconds`` in whole milliseconds, rounded up (as a cue's times are written)."""
    return math.ceil(round(reading_seconds(text) * 1000, 6))


def reading_frames(text: str, fps: float) -> int:
    """The frames that show a caption for at least ``reading_milliseconds`` wherever it starts
    (each of its times rounded to a millisecond)."""
    return math.ceil((reading_milliseconds(text) + 1) * fps / 1000 - 1e-9)


def readable(schedule: Schedule, cues_of: Callable[[Schedule], list[Cue]] | None = None) -> Schedule:
    """The schedule with its still frames added where a caption is too short to read
    (``reading_seconds``): a caption of a state held (the lead-in's included) holds it longer; a
    caption of a move, or of a run of one (a turn after a belt trick), shows first over the state
    before it, still, and the tag then moves at its speed. ``cues_of(schedule)``: the captions
    (default ``cues``; a preset that renames some passes its own). Narrated (``Pace.narration``),
    the teacher's cues set the time and nothing is added. ValueError past ``pace.max_frames``."""
    cues_of = cues if cues_of is None else cues_of
    if schedule.pace.narration:
        return schedule
    fps = schedule.pace.fps
    for _ in range(_MAX_READINGS):  # each pass holds every short caption long enough; the next checks
        holds = []
        for cue in cues_of(schedule):
            short = reading_milliseconds(cue.text) - (cue.end - cue.start)
            if short <= 0:
                continue
            first, last = (round(ms * fps / 1000) for ms in (cue.start, cue.end))
            count = math.ceil(short * fps / 1000)
            while _milliseconds(last + count, fps) - cue.start < reading_milliseconds(cue.text):
                count += 1
            still = bool(np.all(schedule.w[first:last] == schedule.w[first]))
            holds.append((last, count, False) if still or first == 0 else (first, count, True))
        if not holds:
            return schedule
        schedule = schedule.held_longer(holds)
    raise RuntimeError(f"captions still too short to read after {_MAX_READINGS} passes")  # pragma: no cover


def chapters(schedule: Schedule) -> list[tuple[float, str]]:
    """Chapter marks, one a segment: [(start in seconds, title)], the title the first line of the
    segment's last cue (the state's algebra, or the move's own caption)."""
    return [
        (segment.start / schedule.pace.fps, segment_cues[-1].text.split("\n")[0])
        for segment, segment_cues in zip(schedule.segments, _segment_cues(schedule))
    ]


# --- subtitle files -------------------------------------------------------------------------

SUBTITLES_FOLDER = "captions"  # beside an output: where no player looks for subtitles by itself


def subtitle_file(output: PurePath, suffix: str) -> PurePath:
    """Where the subtitles (``suffix`` .vtt or .srt) of ``output`` (a movie x.mp4, a web twin
    x.html) are written: in the folder "captions" beside it, named like it (captions/x.vtt).
    VLC loads by itself the subtitle files in a movie's folder, and in its subs, Subs, subtitles
    and Subtitles folders, whose names start with the movie's name; mpv loads those named like
    it in its folder. Neither looks in captions/, so a movie with its captions burnt in (or in
    its own subtitle track) shows each caption once."""
    return output.parent / SUBTITLES_FOLDER / output.with_suffix(suffix).name


def _timestamp(milliseconds, separator):
    hours, rest = divmod(milliseconds, 3_600_000)
    minutes, rest = divmod(rest, 60_000)
    seconds, millis = divmod(rest, 1000)
    return f"{hours:02d}:{minutes:02d}:{seconds:02d}{separator}{millis:03d}"


WORD_JOINER = "\u2060"  # invisible, no width: SubRip's only way to keep a character from being read as markup
_WEBVTT_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}
_WEBVTT_ENTITY = re.compile(r"&(amp|lt|gt);")
_SRT_MARKUP = re.compile(r"([<{\\]|--(?=>))")  # a tag, an ASS override, an ASS escape, a cue timing's arrow


def lines_of(text: str) -> list[str]:
    """A caption as subtitle lines: each line trimmed, empty ones left out (in both formats an
    empty line ends the cue)."""
    return [line.strip() for line in text.splitlines() if line.strip()]


def as_written(cue_list: Sequence[Cue]) -> list[Cue]:
    """The cues as subtitle files hold them: texts as ``lines_of`` makes them, cues left empty by that dropped."""
    return [Cue(cue.start, cue.end, "\n".join(lines_of(cue.text))) for cue in cue_list if lines_of(cue.text)]


def _webvtt_text(line):
    """A WebVTT cue line: & < > as character references (so no tag, and no "-->", can be read)."""
    return "".join(_WEBVTT_ESCAPES.get(character, character) for character in line)


def _srt_text(line):
    """A SubRip line: a word joiner after each character a reader takes for the start of markup
    (<b>, {\\an8}, \\N) and inside "-->", so that no line reads as a tag or a cue's timing."""
    return _SRT_MARKUP.sub(lambda match: match.group() + WORD_JOINER, line)


def _blocks(cue_list, separator, escape):
    return "".join(
        f"{number}\n{_timestamp(cue.start, separator)} --> {_timestamp(cue.end, separator)}\n"
        + "".join(escape(line) + "\n" for line in lines_of(cue.text))
        + "\n"
        for number, cue in enumerate(as_written(cue_list), 1)
    )


def webvtt(cue_list: Sequence[Cue]) -> str:
    """The cues as a WebVTT file's text (see ``as_written``)."""
    return "WEBVTT\n\n" + _blocks(cue_list, ".", _webvtt_text)


def srt(cue_list: Sequence[Cue]) -> str:
    """The cues as a SubRip (.srt) file's text (see ``as_written``)."""
    return _blocks(cue_list, ",", _srt_text)


_TIMING = re.compile(r"^(\d{2,}):(\d{2}):(\d{2})[.,](\d{3}) --> (\d{2,}):(\d{2}):(\d{2})[.,](\d{3})$")


def parse_subtitles(text: str) -> list[Cue]:
    """The cues of a WebVTT or SRT text written by ``webvtt`` or ``srt`` (numbered blocks), their
    texts unescaped; ValueError naming a block that does not parse."""
    webvtt_file = text.startswith("WEBVTT\n\n")
    body = text[len("WEBVTT\n\n") :] if webvtt_file else text
    result = []
    for number, block in enumerate(filter(None, body.split("\n\n")), 1):
        lines = block.split("\n")
        timing = _TIMING.match(lines[1]) if len(lines) >= 3 and lines[0] == str(number) else None
        if timing is None:
            raise ValueError(f"subtitle block {number} does not parse: {block[:60]!r}")
        h1, m1, s1, f1, h2, m2, s2, f2 = map(int, timing.groups())
        words = "\n".join(lines[2:])
        if webvtt_file:
            words = _WEBVTT_ENTITY.sub(lambda match: {"amp": "&", "lt": "<", "gt": ">"}[match.group(1)], words)
        else:
            words = re.sub(r"([<{\\]|--(?=\u2060>))\u2060", r"\1", words)
        result.append(Cue(((h1 * 60 + m1) * 60 + s1) * 1000 + f1, ((h2 * 60 + m2) * 60 + s2) * 1000 + f2, words))
    return result


_VTT_TIME = r"(?:(\d{2,}):)?([0-5]\d):([0-5]\d)\.(\d{3})"
_VTT_TIMING = re.compile(rf"^{_VTT_TIME}[ \t]+-->[ \t]+{_VTT_TIME}(?:[ \t].*)?$")
_VTT_TAG = re.compile(r"<[^>]*(?:>|$)")  # <b>, </i>, <v Teacher>, <c.loud>, <00:01.000>: WebVTT's cue markup
_VTT_COMMENT = re.compile(r"^NOTE(?:[ \t]|$)")
_VTT_HEADER_BLOCK = re.compile(r"^(?:STYLE|REGION)[ \t]*$")
MAX_NARRATION_CHARACTERS = 2_000_000
MAX_CUE_HOURS = 24  # a narration's cue times, read before any arithmetic on them


def _vtt_milliseconds(line_number, hours, minutes, seconds, millis):
    if hours is not None and (len(hours) > 2 or int(hours) > MAX_CUE_HOURS):
        raise ValueError(
            f"line {line_number}: a cue time of {hours[:12]}{'...' if len(hours) > 12 else ''} hours is past {MAX_CUE_HOURS}"
        )
    total = ((int(hours or 0) * 60 + int(minutes)) * 60 + int(seconds)) * 1000 + int(millis)
    if total > MAX_CUE_HOURS * 3_600_000:
        raise ValueError(f"line {line_number}: a cue time past {MAX_CUE_HOURS} hours")
    return total


def webvtt_plain_text(body: str) -> str:
    """A WebVTT cue's text as plain text, read once: its markup (<b>, <i>, <v Teacher>, <c.x>,
    timestamps) left out, then its character references (&amp;, &lt;, &nbsp;, &#x2212;...) decoded."""
    return html.unescape(_VTT_TAG.sub("", body))


def parse_webvtt(text: str) -> list[Cue]:
    """The cues of any WebVTT file (a teacher's narration): the header, NOTE, STYLE and REGION
    blocks skipped (a block that holds a timing is a cue, whatever its identifier), cue
    identifiers and settings allowed, hours optional (at most MAX_CUE_HOURS); each cue's text as
    plain text (``webvtt_plain_text``). ValueError naming the line that does not parse."""
    if len(text) > MAX_NARRATION_CHARACTERS:
        raise ValueError(f"a WebVTT file here has at most {MAX_NARRATION_CHARACTERS} characters, got {len(text)}")
    lines = text.lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if not re.match(r"^WEBVTT(?:[ \t].*)?$", lines[0]):
        raise ValueError(f"line 1 is {lines[0][:40]!r}: a WebVTT file starts with WEBVTT")
    result, number = [], 1
    while number < len(lines):  # each pass consumes a block (or a blank line)
        block_start = number
        while number < len(lines) and lines[number].strip():
            number += 1
        block = lines[block_start:number]
        number += 1
        if not block or _VTT_COMMENT.match(block[0]):
            continue
        timing_line = 0 if "-->" in block[0] else 1 if len(block) > 1 and "-->" in block[1] else None
        if timing_line is None and _VTT_HEADER_BLOCK.match(block[0]):
            continue
        timing_line = timing_line or 0
        line_number = block_start + timing_line + 1
        timing = _VTT_TIMING.match(block[timing_line].strip())
        if timing is None:
            raise ValueError(f"line {line_number} is not a cue timing: {block[timing_line][:60]!r}")
        body = webvtt_plain_text("\n".join(block[timing_line + 1 :])).strip()
        if not lines_of(body):
            raise ValueError(f"the cue at line {line_number} has no text")
        groups = timing.groups()
        result.append(
            Cue(_vtt_milliseconds(line_number, *groups[:4]), _vtt_milliseconds(line_number, *groups[4:]), body)
        )
    return result


def ffmetadata(marks: Sequence[tuple[float, str]], end_seconds: float) -> str:
    """Chapter marks as an FFmpeg metadata file (``ffmpeg -i movie -i chapters.txt -map_metadata 1``)."""
    escaped = [(start, re.sub(r"([=;#\\\n])", r"\\\1", title)) for start, title in marks]
    ends = [start for start, _ in marks[1:]] + [end_seconds]
    return ";FFMETADATA1\n" + "".join(
        f"[CHAPTER]\nTIMEBASE=1/1000\nSTART={round(start * 1000)}\nEND={round(end * 1000)}\ntitle={title}\n"
        for (start, title), end in zip(escaped, ends)
    )
