"""A lesson's narration drafted offline: the lesson keyed once for its steps' words and lengths
(``scene.lesson``), each step's words spoken by an offline engine (``espeak``), the steps timed
to the speech (``presentation.voicing``), as a narration (a cue a step) and one recording.

The narration then paces the lesson as a teacher's would (``--narration``, ``--audio``): the
voice adds no pacing of its own. ``draft`` is what the command line's --voice and --voice-draft
call, and what an operator calls with the same scene options; ``write_wav`` and
``output.write_cues`` write it like every other output (a temporary, read back, renamed).
"""

import array
import contextlib
import math
import wave
from dataclasses import dataclass, replace

from .. import safe_write
from ..presentation import captions, voicing
from . import espeak, scene

NARRATION_SUFFIX = "-narration.vtt"  # the narration beside the subtitles: lesson.vtt, lesson-narration.vtt


def narration_path(subtitles):
    """Where a voiced movie's narration is written: beside its WebVTT subtitles ``subtitles``."""
    return subtitles.with_name(subtitles.stem + NARRATION_SUFFIX)


@dataclass(frozen=True)
class Draft:
    """A lesson voiced: ``cues``, a narration cue a step (its words as written, the times of its
    speech, milliseconds from the lesson's first frame); ``samples``, the whole lesson's sound
    from its first frame (16-bit mono, ``rate`` a second); the ``engine`` and ``voice`` that
    spoke it."""

    cues: tuple
    samples: array.array
    rate: int
    engine: str
    voice: str

    @property
    def seconds(self):
        return len(self.samples) / self.rate

    def narrated(self, options):
        """The scene options (``scene.SceneOptions``) paced to this narration, lasting as long as its sound."""
        return replace(
            options, narration=tuple((cue.start, cue.end) for cue in self.cues), at_least_seconds=self.seconds
        )


def check(voice, texts=(), label="text"):
    """ValueError, before any work, unless a speech engine is installed, ``voice`` is one of its
    voices and it says something for each of ``texts`` (a program's captions, a narration's
    words), the message naming the one it cannot say as the ``label`` and its number."""
    _speak(voicing.to_say(texts), voice, espeak.MAX_SECONDS, label)


def _speak(say, voice, max_seconds, label):
    """Each text of ``say`` spoken ('' is silent: None); ValueError naming the ``label`` and
    number of a text the engine says nothing for. (engine, rate, [samples or None])."""
    places = [n for n, text in enumerate(say) if text]
    try:
        engine, rate, parts = espeak.speak([say[n] for n in places], voice, max_seconds=max_seconds)
    except espeak.Unspeakable as error:
        raise ValueError(f"{error} ({label} {places[error.index] + 1})") from None
    speech = iter(parts)
    return engine, rate, [next(speech) if text else None for text in say]


def draft(options, voice=espeak.DEFAULT_VOICE, texts=None):
    """The lesson of ``options`` (``scene.SceneOptions``, unnarrated) voiced by ``voice``: each
    step's captions spoken, or with ``texts`` (one a step) those words; a Draft. ValueError for
    a lesson without steps, a count of texts unlike the steps', a text the engine says nothing
    for, no engine or an unknown voice, or a voiced lesson past the longest allowed;
    espeak.SpeechFailed if the engine fails."""
    animated = scene.lesson(replace(options, narration=(), at_least_seconds=0.0))
    schedule = animated.schedule
    if schedule is None:
        raise ValueError(f"the {options.program} preset has no program steps to voice")
    steps = len(schedule.segments) - 1
    words = voicing.step_words(schedule, animated.cues) if texts is None else list(texts)
    if len(words) != steps:
        raise ValueError(f"the narration has {len(words)} cues and the program {steps} steps: give one cue per step")
    longest = schedule.pace.max_frames / schedule.pace.fps
    engine, rate, sounds = _speak(voicing.to_say(words), voice, longest, "step")
    lengths = [math.ceil(len(sound) * 1000 / rate) if sound is not None else 0 for sound in sounds]
    times, end = voicing.voiced_cues(schedule, lengths)
    if end > longest * 1000:
        raise ValueError(f"the voiced lesson lasts {end / 1000:.1f} s, past the {longest:g} s allowed")
    samples = array.array("h", bytes(2 * round(end * rate / 1000)))
    for (start, _), sound in zip(times, sounds):
        if sound is not None:
            at = round(start * rate / 1000)
            samples[at : at + len(sound)] = sound
    cues = tuple(captions.Cue(start, stop, text) for (start, stop), text in zip(times, words))
    return Draft(cues, samples, rate, engine, voice)


def write_wav(path, voiced):
    """The Draft's sound as the 16-bit mono WAV ``path``, read back before it replaces anything."""
    data = voiced.samples.tobytes()
    with safe_write.writing(path) as partial:
        write_wav_file(partial, voiced)
        with wave.open(str(partial), "rb") as read:
            same = (read.getnchannels(), read.getsampwidth(), read.getframerate()) == (1, 2, voiced.rate)
            same = same and read.readframes(read.getnframes()) == data
        if not same:
            raise safe_write.Damaged("the recording does not read back as written")
        safe_write.replace(partial, path)
    return path


@contextlib.contextmanager
def recording(voiced, beside):
    """The Draft ``voiced``'s sound as a temporary WAV beside ``beside`` for the block to mux,
    removed after it (a failure or a signal too); None without a Draft."""
    if voiced is None:
        yield None
        return
    path = safe_write.temporary(beside.with_suffix(".wav"))
    try:
        write_wav_file(path, voiced)
        yield path
    finally:
        safe_write.discard(path)


def write_wav_file(path, voiced):
    """The Draft's sound into the (temporary) file ``path``, as a 16-bit mono WAV."""
    with wave.open(str(path), "wb") as recording:
        recording.setnchannels(1)
        recording.setsampwidth(2)
        recording.setframerate(voiced.rate)
        recording.writeframes(voiced.samples.tobytes())
