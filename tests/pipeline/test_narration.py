"""A lesson paced to a teacher's narration: a real recording (espeak-ng speaks each step's
caption), its WebVTT cues, the movie's sound track (decoded by ffmpeg) and each step's motion
starting at its cue (the tag Blender evaluates)."""

import re
import shutil
import subprocess
import sys
import wave

import bpy
import imageio_ffmpeg
import numpy as np
import pytest

from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline import scene as pipeline_scene
from qd_addon.presentation import captions
from tests.pipeline.conftest import loudness, motion_starts, sound_track, tag_moves
from tests.pipeline.test_not_theirs import ffmpeg_cues

FPS = 30
PROGRAM = "i j reset"
SPOKEN = ("multiply by i: the tag flips", "then by j: i j is k", "and reset, back to one")
RATE = 22050


def speak(text, path):
    """espeak-ng's voice for ``text`` as 16-bit mono samples (CI installs espeak-ng, .ci/run)."""
    espeak = shutil.which("espeak-ng")
    assert espeak, "espeak-ng is needed: apt-get install espeak-ng"
    subprocess.run([espeak, "-w", str(path), text], check=True, capture_output=True)
    with wave.open(str(path)) as recording:
        assert recording.getframerate() == RATE and recording.getsampwidth() == 2
        return np.frombuffer(recording.readframes(recording.getnframes()), dtype=np.int16)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """voice.wav (the captions spoken one after another, each step's slot at least 2 s and 0.4 s
    of silence after it) and narration.vtt (a cue a step, as long as its speech), the cues."""
    folder = tmp_path_factory.mktemp("narration")
    samples, cues, at = [], [], 0
    for number, text in enumerate(SPOKEN):
        voice = speak(text, folder / f"part{number}.wav")
        slot = max(len(voice), 2 * RATE) + int(0.4 * RATE)
        samples.append(np.concatenate([voice, np.zeros(slot - len(voice), np.int16)]))
        cues.append(captions.Cue(round(at * 1000 / RATE), round((at + len(voice)) * 1000 / RATE), text))
        at += slot
    with wave.open(str(folder / "voice.wav"), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(RATE)
        out.writeframes(np.concatenate(samples).tobytes())
    vtt = "WEBVTT\n\n" + "".join(
        f"step {n}\n{captions._timestamp(c.start, '.')} --> {captions._timestamp(c.end, '.')}\n{c.text}\n\n"
        for n, c in enumerate(cues, 1)
    )
    (folder / "narration.vtt").write_text(vtt, encoding="utf-8")
    return folder, cues, at / RATE


def probe(movie):
    """What ffmpeg says of a movie's streams and length: (stream lines, seconds)."""
    result = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(movie)], capture_output=True, text=True)
    streams = [line.strip() for line in result.stderr.splitlines() if "Stream #" in line]
    h, m, s = re.search(r"Duration: (\d+):(\d+):([\d.]+)", result.stderr).groups()
    return streams, (int(h) * 60 + int(m)) * 60 + float(s)


def test_each_step_starts_at_its_cue_on_the_evaluated_tag(recording):
    _, cues, _ = recording
    options = pipeline_scene.SceneOptions(
        program=PROGRAM, resolution=(64, 36), fps=FPS, narration=tuple((c.start, c.end) for c in cues)
    )
    scene, _, animated = pipeline_scene.build_scene(options)
    moved = tag_moves(scene, animated)
    starts = motion_starts(moved)
    assert len(starts) == len(cues)
    for start, cue in zip(starts, cues):
        assert abs(start / FPS - cue.start / 1000) <= 1 / FPS
    ends = [n for n in range(len(moved)) if moved[n] and (n + 1 == len(moved) or not moved[n + 1])]
    for cue, end, next_start in zip(cues, ends, starts[1:] + [len(moved)]):
        assert next_start / FPS >= cue.end / 1000 - 1 / FPS  # the step lasts as long as its cue
        assert end < next_start  # it reaches its state and holds it before the next cue


@pytest.mark.parametrize("encoder", ["imageio-ffmpeg", "sequencer"])
def test_the_movie_carries_the_recording_and_the_narrations_subtitles(
    recording, tmp_path, monkeypatch, capsys, encoder
):
    folder, cues, seconds = recording
    if encoder == "sequencer":  # as under blender -b -P without the pipeline's packages
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    out = tmp_path / "lesson.mp4"
    arguments = ["--program", PROGRAM, "--resolution", "64x36", "--samples", "1", "--fps", "4", "--out", str(out)]
    arguments += ["--narration", str(folder / "narration.vtt"), "--audio", str(folder / "voice.wav")]
    if encoder == "sequencer" and not bpy.app.build_options.audaspace:  # the bpy module of 4.2
        assert render_movie.main(arguments) == 2  # refused before any work, saying why
        assert "no audio library" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
        return
    assert render_movie.main(arguments) == 0
    monkeypatch.delitem(sys.modules, "imageio_ffmpeg", raising=False)
    streams, length = probe(out)
    assert any("Video: h264" in line for line in streams)
    assert any("Audio: aac" in line for line in streams), streams
    assert length >= seconds - 0.05
    with wave.open(str(folder / "voice.wav")) as recording:
        voice = np.frombuffer(recording.readframes(recording.getnframes()), dtype=np.int16)
    heard = sound_track(out, RATE)
    assert len(heard) >= len(voice) - 0.05 * RATE  # all of the recording, and as loud: not a silent track
    assert 0.5 <= loudness(heard[: len(voice)]) / loudness(voice) <= 1.5, (loudness(heard), loudness(voice))
    subtitles = captions.parse_subtitles(captions.subtitle_file(out, ".vtt").read_text(encoding="utf-8"))
    assert [(c.start, c.end, c.text) for c in subtitles] == [(c.start, c.end, c.text) for c in cues]


def test_a_narration_with_a_cue_count_unlike_the_steps_is_refused(recording, tmp_path, capsys):
    folder, _, _ = recording
    two = tmp_path / "two.vtt"
    two.write_text("WEBVTT\n\n00:00.000 --> 00:01.000\none\n\n00:02.000 --> 00:03.000\ntwo\n", encoding="utf-8")
    out = tmp_path / "lesson.mp4"
    assert render_movie.main(["--program", PROGRAM, "--narration", str(two), "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "2 cues" in error[0] and "3 steps" in error[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["two.vtt"]


MARKED_UP = (  # a teacher's cue text as written, and as plain text
    ("Multiply by <b>i</b> &amp; the tag &lt;flips&gt;", "Multiply by i & the tag <flips>"),
    ("<v Teacher>then by <i>j</i>: i j = k</v>", "then by j: i j = k"),
    ("and reset &#x2192; back to one&nbsp;&#8722;&minus;", "and reset \u2192 back to one\u00a0\u2212\u2212"),
)


def test_a_narrations_text_is_read_once_and_escaped_once_in_each_subtitle_file(tmp_path):
    vtt = "WEBVTT\n\n" + "".join(
        f"NOTE{n}\n00:0{2 * n}.000 --> 00:0{2 * n + 1}.500 line:90%\n{written}\n\n"
        for n, (written, _) in enumerate(MARKED_UP)
    )
    (tmp_path / "n.vtt").write_text(vtt, encoding="utf-8")
    tiny = ["--program", PROGRAM, "--resolution", "64x36", "--samples", "1", "--fps", "4"]
    assert render_movie.main([*tiny, "--narration", str(tmp_path / "n.vtt"), "--out", str(tmp_path / "a.mp4")]) == 0
    plain = [text for _, text in MARKED_UP]
    subtitles = tmp_path / "captions"
    for suffix in (".vtt", ".srt"):  # ffmpeg's readers: each cue the plain text, no tag, no reference left
        assert [cue.replace("\u2060", "").rstrip("\n") for cue in ffmpeg_cues(subtitles / f"a{suffix}")] == plain
    written = (subtitles / "a.vtt").read_text(encoding="utf-8")
    assert "&amp;amp;" not in written and written.count("&amp;") == 1 and "<b>" not in written
    # the subtitles written are a narration too: read again, the same text; nothing grows on each run
    assert render_movie.main([*tiny, "--narration", str(subtitles / "a.vtt"), "--out", str(tmp_path / "b.mp4")]) == 0
    assert (subtitles / "b.vtt").read_text(encoding="utf-8") == written
    assert (subtitles / "b.srt").read_text(encoding="utf-8") == (subtitles / "a.srt").read_text(encoding="utf-8")
