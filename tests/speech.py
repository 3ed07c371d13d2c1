"""Speech measured on decoded sound, bpy-free (for the bpy module's tests and the real binary's):
16-bit mono samples at the voice's rate (a WAV read by Python's wave module, a movie's sound
decoded by imageio-ffmpeg's ffmpeg), their loudness over short windows, and a narration's cues
checked against them (speech inside each, silence from its end to the next)."""

import subprocess
import wave

import imageio_ffmpeg
import numpy as np

RATE = 22050  # eSpeak NG's samples a second, which the draft's WAV keeps and the movie's sound is decoded at
WINDOW = 0.05  # seconds of sound a loudness is measured over
SPEECH_RMS = 1000  # of 32767: a cue's speech, as loud as a voice
SOUND_RMS = 50  # a window that holds some sound (speech's first and last 50 ms)
SILENT_RMS = 30  # a window of silence (a decoded AAC's is a few units)
BREATH = 0.3  # the least silence after a cue's speech (issue 38)
AAC_MARGIN = 0.05  # seconds an AAC encoder spreads sound across an edge


def loudness(samples):
    return float(np.sqrt(np.mean(np.square(samples, dtype=np.float64)))) if len(samples) else 0.0


def windows(samples, start, end):
    """The loudness of each whole WINDOW from ``start`` to ``end`` (seconds)."""
    edges = np.arange(start, end - WINDOW + 1e-9, WINDOW)
    return [loudness(samples[round(t * RATE) : round((t + WINDOW) * RATE)]) for t in edges]


def sound_track(movie):
    """The movie's sound as 16-bit mono samples at RATE, decoded by ffmpeg (imageio-ffmpeg's)."""
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(movie), "-vn", "-ac", "1", "-ar", str(RATE)]
    return np.frombuffer(
        subprocess.run([*command, "-f", "s16le", "-"], capture_output=True, check=True).stdout, np.int16
    )


def read_wav(path):
    with wave.open(str(path)) as recording:
        assert (recording.getnchannels(), recording.getsampwidth(), recording.getframerate()) == (1, 2, RATE)
        return np.frombuffer(recording.readframes(recording.getnframes()), dtype=np.int16)


def check_speech_and_silence(samples, cues, margin=0.0):
    """Speech inside every cue (as loud as a voice, sound in its first and last windows) and
    silence from its end to the next cue's start (the sound's end after the last), at least a
    breath long; silence before the first cue. ``cues``: (start, end) in milliseconds, or
    objects with those attributes; ``margin``: seconds left out at each edge of a silence (a
    decoded AAC's spread)."""
    times = [(cue.start, cue.end) if hasattr(cue, "start") else cue for cue in cues]
    ends = [start / 1000 for start, _ in times[1:]] + [len(samples) / RATE]
    assert max(windows(samples, 0.0, times[0][0] / 1000 - margin), default=0.0) < SILENT_RMS
    for (start, end), next_start in zip(times, ends):
        start, end = start / 1000, end / 1000
        assert loudness(samples[round(start * RATE) : round(end * RATE)]) > SPEECH_RMS, (start, end)
        inside = windows(samples, start + margin, end - margin)
        assert inside[0] > SOUND_RMS and inside[-1] > SOUND_RMS, (start, end, inside[0], inside[-1])
        assert next_start - end >= BREATH, (start, end)
        assert max(windows(samples, end + margin, next_start - margin)) < SILENT_RMS, (start, end)
