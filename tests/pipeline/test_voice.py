"""--voice and --voice-draft: a lesson's narration spoken offline, measured on decoded audio (the
draft's WAV read by Python's wave module, the movie's AAC decoded by ffmpeg): speech inside
every cue, silence from each cue's end to the next; the same input giving the same bytes; each
step's motion on the tag Blender evaluates starting at its cue and its state held through its
speech; the draft taken back by --narration and --audio; bad input refused before any work."""

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import imageio_ffmpeg
import numpy as np
import pytest

from qd_addon import safe_write
from qd_addon.exports import web_twin
from qd_addon.pipeline import espeak, output, voice
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline import scene as pipeline_scene
from qd_addon.presentation import captions
from tests.pipeline.conftest import motion_starts, tag_moves
from tests.speech import AAC_MARGIN, BREATH, RATE, check_speech_and_silence, read_wav, sound_track

PROGRAM = "i j reset"
HOLD = "0.5"  # seconds each state is held: shorter than the speech, which the lesson then waits for
FPS = 4
MOVIE = ["--program", PROGRAM, "--hold-seconds", HOLD, "--resolution", "64x36", "--samples", "1", "--fps", str(FPS)]


def snapshot(folder):
    """What is in ``folder``: each file's bytes, each folder as such."""
    return {path.name: path.read_bytes() if path.is_file() else "folder" for path in sorted(folder.iterdir())}


def read_cues(path):
    return captions.parse_webvtt(path.read_text(encoding="utf-8"))


def draft(folder, *options, name="draft.vtt"):
    arguments = ["--program", PROGRAM, "--hold-seconds", HOLD, "--fps", str(FPS), *options]
    assert render_movie.main([*arguments, "--voice-draft", str(folder / name)]) == 0
    return folder / name, (folder / name).with_suffix(".wav")


@pytest.fixture(scope="module")
def drafted(tmp_path_factory):
    """The program's draft: draft.vtt and draft.wav, with their cues and samples."""
    narration, recording = draft(tmp_path_factory.mktemp("voice"))
    return narration, recording, read_cues(narration), read_wav(recording)


def test_the_draft_speaks_each_steps_captions_inside_its_cue(drafted):
    _, _, cues, samples = drafted
    assert [cue.text for cue in cues] == ["\u00d7 i\nq = i", "\u00d7 j\ni j = k", "reset\nback to 1"]
    check_speech_and_silence(samples, cues)
    assert np.all(samples[: round(cues[0].start * RATE / 1000)] == 0)  # the lead-in silent, to the sample
    for cue in cues:  # the speech starts on a frame, as its move does
        assert cue.start * FPS % 1000 == 0


def test_the_same_input_gives_the_same_audio(drafted, tmp_path):
    narration, recording, _, _ = drafted
    again, again_recording = draft(tmp_path)
    assert again_recording.read_bytes() == recording.read_bytes()
    assert again.read_bytes() == narration.read_bytes()


@pytest.mark.parametrize("encoder", ["imageio-ffmpeg", "sequencer"])
def test_the_movie_carries_the_voice_and_its_narration(drafted, tmp_path, monkeypatch, capsys, encoder):
    """The movie's AAC, decoded: the draft's speech in each cue, silent between; the narration
    beside the subtitles is the draft's; the subtitles are the lesson's captions."""
    narration, _, cues, samples = drafted
    if encoder == "sequencer":  # as under blender -b -P without the pipeline's packages
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    out = tmp_path / "lesson.mp4"
    if encoder == "sequencer" and not bpy.app.build_options.audaspace:  # the bpy module of 4.2
        assert render_movie.main([*MOVIE, "--voice", "--out", str(out)]) == 2  # refused before any work
        assert "no audio library" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
        return
    assert render_movie.main([*MOVIE, "--voice", "--out", str(out)]) == 0
    monkeypatch.delitem(sys.modules, "imageio_ffmpeg", raising=False)
    probed = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(out)], capture_output=True, text=True).stderr
    assert "Video: h264" in probed and "Audio: aac" in probed
    heard = sound_track(out)
    assert len(heard) >= len(samples) - 0.05 * RATE  # all of the voice: no speech cut off
    check_speech_and_silence(heard[: len(samples)], cues, margin=AAC_MARGIN)
    beside = voice.narration_path(captions.subtitle_file(out, ".vtt"))
    assert beside.name == "lesson-narration.vtt" and beside.read_text(encoding="utf-8") == narration.read_text(
        encoding="utf-8"
    )
    subtitles = captions.parse_subtitles(captions.subtitle_file(out, ".vtt").read_text(encoding="utf-8"))
    assert [cue.text for cue in subtitles[:3]] == ["q = 1", "\u00d7 i", "q = i"]
    assert sorted(path.name for path in tmp_path.iterdir()) == ["captions", "lesson.mp4"]
    assert sorted(path.name for path in (tmp_path / "captions").iterdir()) == [
        "lesson-narration.vtt",
        "lesson.srt",
        "lesson.vtt",
    ]


def test_the_lesson_page_carries_the_voice_and_its_narration(drafted, tmp_path, capsys):
    """The page's sound (its MP3, decoded): the draft's speech in each cue, silent between, the
    lesson as long as the voice; the narration beside the page's captions is the draft's."""
    narration, _, cues, samples = drafted
    out = tmp_path / "lesson.html"
    if not output.can_mux_audio():  # the bpy module of 4.2 without imageio-ffmpeg
        assert render_movie.main([*MOVIE, "--voice", "--out", str(out)]) == 2
        return
    assert render_movie.main([*MOVIE, "--voice", "--out", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    subtitles, sound = web_twin.read_narration(html)
    assert subtitles is None  # the page shows its captions, which the voice speaks
    (tmp_path / "heard.mp3").write_bytes(sound)
    heard = sound_track(tmp_path / "heard.mp3")
    assert len(heard) >= len(samples) - 0.05 * RATE  # all of the voice
    check_speech_and_silence(heard[: len(samples)], cues, margin=AAC_MARGIN)
    state = web_twin.read_page(html)[2]
    assert (state["frame_end"] - state["frame_start"] + 1) / FPS >= len(samples) / RATE - 1 / FPS
    beside = voice.narration_path(web_twin.captions_path(out))
    assert beside.read_text(encoding="utf-8") == narration.read_text(encoding="utf-8")
    assert "its voice (eSpeak NG" in capsys.readouterr().out.splitlines()[-1]
    (tmp_path / "heard.mp3").unlink()
    assert sorted(path.name for path in tmp_path.iterdir()) == ["captions", "lesson.html"]
    assert sorted(path.name for path in (tmp_path / "captions").iterdir()) == ["lesson-narration.vtt", "lesson.vtt"]


def test_each_step_moves_at_its_cue_and_holds_through_its_speech():
    """The tag Blender evaluates at 30 fps: each step's motion starts within a frame of its cue,
    and the next step's starts no sooner than a breath after the speech ends."""
    options = pipeline_scene.SceneOptions(program=PROGRAM, resolution=(64, 36), fps=30, hold_seconds=float(HOLD))
    voiced = voice.draft(options)
    scene, _, animated = pipeline_scene.build_scene(voiced.narrated(options))
    moved = tag_moves(scene, animated)
    starts = motion_starts(moved)
    assert len(starts) == len(voiced.cues) == 3
    for start, cue in zip(starts, voiced.cues):
        assert abs(start / 30 - cue.start / 1000) <= 1 / 30
    for cue, next_start in zip(voiced.cues, starts[1:]):
        assert next_start / 30 >= cue.end / 1000 + BREATH - 1 / 30
    assert len(moved) / 30 >= voiced.seconds  # the movie lasts as long as its sound


def test_the_draft_renders_as_a_recorded_narration(drafted, tmp_path):
    """--narration draft.vtt --audio draft.wav paces the lesson as --voice does: the same cues,
    the movie as long as the recording (read by Blender's audio library or ffmpeg)."""
    narration, recording, _, _ = drafted
    out = str(tmp_path / "lesson.mp4")
    recorded = render_movie.parse_arguments(
        [*MOVIE, "--narration", str(narration), "--audio", str(recording), "--out", out]
    )
    voiced_args = render_movie.parse_arguments([*MOVIE, "--voice", "--out", out])
    voiced = voice.draft(render_movie.scene_options(voiced_args))
    expected = voiced.narrated(render_movie.scene_options(voiced_args))
    assert render_movie.scene_options(recorded).narration == expected.narration
    assert abs(render_movie.scene_options(recorded).at_least_seconds - expected.at_least_seconds) < 0.01


def test_edited_words_are_spoken_again(drafted, tmp_path):
    """The draft's second cue rewritten and voiced again (--narration with --voice): its words
    spoken, longer, the steps after it later; the first cue as it was."""
    narration, _, cues, _ = drafted
    edited = tmp_path / "edited.vtt"
    words = "Then multiply by j. The tag turns about j, and i j is k."
    edited.write_text(narration.read_text(encoding="utf-8").replace("\u00d7 j\ni j = k", words), encoding="utf-8")
    again, recording = draft(tmp_path, "--narration", str(edited), name="again.vtt")
    spoken = read_cues(again)
    assert [cue.text for cue in spoken] == [cues[0].text, words, cues[2].text]
    assert spoken[0] == cues[0]
    assert spoken[1].end - spoken[1].start > 1.5 * (cues[1].end - cues[1].start)
    assert spoken[2].start > cues[2].start
    check_speech_and_silence(read_wav(recording), spoken)


def no_engine(monkeypatch):
    monkeypatch.setattr(espeak, "_chosen", None)
    monkeypatch.setattr(espeak, "library_paths", list)


@pytest.mark.parametrize(
    ("arguments", "expected", "setup"),
    [
        (["--voice", "xx"], "--voice xx: eSpeak NG 1.52.0 has no voice 'xx'", None),
        (["--voice", "en-us+zz"], "has no variant 'zz'", None),
        (
            ["--voice"],
            "no offline speech engine is installed: qd's extension zip for this system carries eSpeak NG",
            no_engine,
        ),
        (["--voice-draft", "{tmp}/draft.vtt"], "no offline speech engine is installed", no_engine),
        (["--program", '"..." i j', "--voice"], "says nothing for '...' (the program's caption 1)", None),
        (["--voice", "--narration", "{tmp}/words.vtt"], "says nothing for '?!' (the narration's cue 3)", None),
        (["--voice", "--audio", "{tmp}/words.vtt"], "give --voice or --audio", None),
        (["--voice", "--out", "{tmp}/lesson.png"], "only a movie (--out x.mp4) or a lesson page (--out x.html)", None),
        (["--voice", "--live", "--out", "{tmp}/lesson.html"], "carries sound, not", None),
        (["--voice", "--frames", "1:4"], "goes without --frames", None),
        (["--voice-draft", "{tmp}/draft.txt"], "expected a .vtt path", None),
        (["--voice-draft", "{tmp}/in the way.vtt"], "in the way.wav is a folder", None),
    ],
)
def test_bad_input_is_refused_before_any_work(tmp_path, capsys, monkeypatch, arguments, expected, setup):
    (tmp_path / "words.vtt").write_text(
        "WEBVTT\n\n00:00.000 --> 00:01.000\nhello\n\n00:02.000 --> 00:03.000\nhello\n\n00:04.000 --> 00:05.000\n?!\n",
        encoding="utf-8",
    )
    (tmp_path / "in the way.wav").mkdir()
    if setup is not None:
        setup(monkeypatch)
    before = snapshot(tmp_path)
    arguments = ["--program", PROGRAM, "--out", str(tmp_path / "lesson.mp4")] + [
        argument.format(tmp=tmp_path) for argument in arguments
    ]
    assert render_movie.main(arguments) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and expected in error[0], error
    assert snapshot(tmp_path) == before


def test_a_failed_draft_keeps_the_previous_one(drafted, tmp_path, monkeypatch, capsys):
    """The narration's write fails after the recording's: neither replaces the previous draft,
    and no temporary is left."""
    narration, recording = draft(tmp_path)
    before = snapshot(tmp_path)

    def failing(final, cues, writer=captions.webvtt):
        with safe_write.writing(final):
            raise safe_write.Damaged("the subtitles do not read back as written")

    monkeypatch.setattr(output, "write_cues", failing)
    assert render_movie.main(["--program", "i j k", "--fps", str(FPS), "--voice-draft", str(narration)]) == 1
    assert "cannot write" in capsys.readouterr().err
    assert snapshot(tmp_path) == before and recording.exists()


def test_the_docs_examples_go_together(tmp_path, monkeypatch):
    """docs/rendering.md's drafted-voice commands in turn, from one folder: the draft written,
    then each render taking it back checked as the command line checks it before any work (a
    draft named as the voice's own narration output would be refused)."""
    page = (Path(__file__).resolve().parents[2] / "docs" / "rendering.md").read_text(encoding="utf-8")
    block = re.search(r"### A drafted voice.*?```sh\n(.*?)```", page, re.S)[1]
    commands = [shlex.split(line.split("#")[0])[3:] for line in block.splitlines()]  # after `bash scripts/run.sh movie`
    assert len(commands) == 4 and all(command[:2] == ["--program", "i j reset"] for command in commands)
    monkeypatch.chdir(tmp_path)
    small = ["--fps", str(FPS), "--resolution", "64x36"]
    (draft_command,) = [command for command in commands if "--voice-draft" in command]
    assert render_movie.main([*draft_command, *small]) == 0
    shutil.copy(Path(draft_command[-1]).with_suffix(".wav"), "mine.wav")
    for command in commands:
        if command is not draft_command:
            render_movie.check_arguments([*command, *small])  # UsageError if they do not go together
