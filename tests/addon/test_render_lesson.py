"""Render Lesson (qd.render_lesson) under the bpy module, where it runs to completion: what it
writes (with Voice, a movie whose decoded sound speaks inside every cue of its narration; with
Draft Narration, the command line's --voice-draft beside the output), what it refuses before any
work, and the open file, which it never changes."""

import os
import types

import bpy
import pytest

from qd_addon.pipeline import espeak
from qd_addon.pipeline import render as render_movie
from qd_addon.presentation import captions, program
from qd_addon.ui import render_lesson
from tests.movie_colours import chapter_titles
from tests.speech import AAC_MARGIN, check_speech_and_silence, read_wav, sound_track

SMALL = {"resolution_x": 160, "resolution_y": 90, "fps": 6}


def open_file():
    return sorted(o.name for o in bpy.data.objects), sorted(s.name for s in bpy.data.scenes)


def test_it_writes_the_lesson_and_leaves_the_open_file(belt, tmp_path, capsys):
    before = open_file()
    movie = tmp_path / "lessons" / "y.mp4"
    assert bpy.ops.qd.render_lesson(program="k k", filepath=str(movie), **SMALL) == {"FINISHED"}
    assert sorted(p.name for p in movie.parent.iterdir()) == ["captions", "y.mp4"]
    assert sorted(p.name for p in (movie.parent / "captions").iterdir()) == ["y.srt", "y.vtt"]
    assert chapter_titles(movie) == ["q = 1", "q = k", "k k = \u22121"]
    assert open_file() == before and bpy.context.active_object == belt
    assert f"Render Lesson: wrote the movie {movie} (" in capsys.readouterr().out  # its report


def test_a_relative_path_is_the_open_files_and_a_preset_is_a_program(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a path Blender calls relative (//) needs a saved file; none here: the folder
    assert bpy.ops.qd.render_lesson(program="fig3", filepath="fig3.png", **SMALL) == {"FINISHED"}
    assert (tmp_path / "fig3.png").is_file()


@pytest.mark.parametrize(
    ("settings", "said"),
    [
        ({"program": "k q"}, "Program 'k q' is neither a preset"),
        ({"program": ""}, "Program is empty"),
        ({"filepath": "{folder}/notes.txt"}, "Output {folder}{sep}notes.txt: expected a .mp4, .png or .html file"),
        (
            {"audio": "{elsewhere}/voice.flac"},
            "Audio {elsewhere}{sep}voice.flac: expected a .wav, .mp3, .m4a, .ogg recording",
        ),
        ({"narration": "{folder}/missing.vtt"}, "Narration {folder}{sep}missing.vtt: cannot read it"),
        (  # the language's own message (tests/presentation/program_corpus.json)
            {"program": "i " * (program.MAX_TOKENS + 1)},
            f"a program has at most {program.MAX_TOKENS} tokens; token {program.MAX_TOKENS + 1} starts at character",
        ),
        ({"voice": True, "voice_name": "xx"}, "Voice xx: eSpeak NG 1.52.0 has no voice 'xx'"),
        ({"draft_narration": True, "voice_name": "en-us+zz"}, "Voice en-us+zz: eSpeak NG 1.52.0 has no variant 'zz'"),
        ({"voice": True, "program": '"..." i'}, "Voice en-us: eSpeak NG 1.52.0 says nothing for '...'"),
        (
            {"voice": True, "filepath": "{folder}/y.png"},
            "Voice: only a movie (Output x.mp4) or a lesson page (Output x.html) carries sound",
        ),
        ({"voice": True, "audio": "{elsewhere}/voice.wav"}, "Voice speaks the narration itself: give Voice or Audio"),
    ],
)
def test_bad_input_is_refused_before_any_work(tmp_path, settings, said):
    folder, elsewhere = tmp_path / "kept", tmp_path / "inputs"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "y.mp4").write_bytes(b"the previous movie")
    (elsewhere / "voice.flac").write_bytes(b"fLaC")  # there, so that its kind is what is wrong
    (elsewhere / "voice.wav").write_bytes(b"RIFF")
    before = open_file()
    given = {"program": "i", "filepath": str(folder / "y.mp4"), **SMALL}
    given.update(
        {
            name: value.format(folder=folder, elsewhere=elsewhere) if isinstance(value, str) else value
            for name, value in settings.items()
        }
    )
    with pytest.raises(RuntimeError) as refused:  # CANCELLED, its report an error
        bpy.ops.qd.render_lesson(**given)
    assert (
        said.format(folder=folder, elsewhere=elsewhere, sep=os.sep) in str(refused.value)  # as the system writes it
        and "--" not in str(refused.value).split(": ", 1)[1]
    )
    assert [p.name for p in folder.iterdir()] == ["y.mp4"] and (folder / "y.mp4").read_bytes() == b"the previous movie"
    assert open_file() == before


def test_with_voice_the_movie_speaks_inside_every_cue(tmp_path):
    """The movie's sound, decoded: speech inside each cue of the narration written beside it,
    silence from each cue's end to the next."""
    movie = tmp_path / "v.mp4"
    assert bpy.ops.qd.render_lesson(program="i j", filepath=str(movie), voice=True, **SMALL) == {"FINISHED"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "v.mp4"]
    assert sorted(p.name for p in (tmp_path / "captions").iterdir()) == ["v-narration.vtt", "v.srt", "v.vtt"]
    cues = captions.parse_webvtt((tmp_path / "captions" / "v-narration.vtt").read_text(encoding="utf-8"))
    assert [cue.text for cue in cues] == ["\u00d7 i\nq = i", "\u00d7 j\ni j = k"]
    check_speech_and_silence(sound_track(movie), cues, margin=AAC_MARGIN)


def test_draft_narration_writes_the_voices_draft_beside_the_output(tmp_path):
    """NAME-draft.vtt and NAME-draft.wav, as the command line's --voice-draft writes them for the
    same settings, speech inside every cue; nothing rendered; then taken back as Narration and
    Audio. Draft Narration is not remembered: the next Render Lesson renders."""
    out = tmp_path / "lessons" / "y.mp4"
    settings = {"program": "i j", "voice_name": "en-us+f3", **SMALL}
    assert bpy.ops.qd.render_lesson(filepath=str(out), draft_narration=True, **settings) == {"FINISHED"}
    narration, recording = out.with_name("y-draft.vtt"), out.with_name("y-draft.wav")
    assert sorted(p.name for p in out.parent.iterdir()) == [narration.name, recording.name]
    typed = tmp_path / "typed.vtt"
    lesson = ["--program", "i j", "--fps", "6", "--resolution", "160x90", "--voice", "en-us+f3"]
    assert render_movie.main([*lesson, "--voice-draft", str(typed)]) == 0
    assert narration.read_bytes() == typed.read_bytes()
    assert recording.read_bytes() == typed.with_suffix(".wav").read_bytes()
    check_speech_and_silence(read_wav(recording), captions.parse_webvtt(narration.read_text(encoding="utf-8")))

    taken = {"narration": str(narration), "audio": str(recording)}
    assert bpy.ops.qd.render_lesson(filepath=str(out), **taken, **settings) == {"FINISHED"}
    assert sorted(p.name for p in out.parent.iterdir()) == ["captions", "y-draft.vtt", "y-draft.wav", "y.mp4"]


def test_no_speech_engine_is_refused_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(espeak, "_chosen", None)
    monkeypatch.setattr(espeak, "library_paths", list)
    before = open_file()
    for settings in ({"voice": True}, {"draft_narration": True}):
        with pytest.raises(
            RuntimeError, match="Voice en-us: no offline speech engine is installed: qd's extension zip"
        ):
            bpy.ops.qd.render_lesson(program="i", filepath=str(tmp_path / "y.mp4"), **settings, **SMALL)
    assert list(tmp_path.iterdir()) == [] and open_file() == before


def test_the_panel_offers_a_draft_and_the_dialog_its_voice():
    """The Lesson Movie panel's two buttons (the second sets Draft Narration); the dialog's Voice,
    its name (greyed out while neither Voice nor Draft Narration is on) and Draft Narration."""
    from tests.addon.test_panel import RecordingLayout

    calls = []
    render_lesson.QD_PT_lesson.draw(types.SimpleNamespace(layout=RecordingLayout(calls)), bpy.context)
    buttons = [kwargs["text"] for name, _, kwargs in calls if name == "operator"]
    assert buttons == ["Render Lesson...", "Draft Narration..."] and calls[-1] == ("set", "draft_narration", True)
    calls = []
    dialog = types.SimpleNamespace(layout=RecordingLayout(calls), voice=False, draft_narration=False)
    render_lesson.QD_OT_render_lesson.draw(dialog, bpy.context)
    drawn = [args[1] for name, args, _ in calls if name == "prop"]
    assert drawn[-3:] == ["voice", "voice_name", "draft_narration"] and ("set", "active", False) in calls


def test_the_dialogs_voice_is_the_engines_default():
    assert render_lesson.DEFAULT_VOICE == espeak.DEFAULT_VOICE
    assert bpy.ops.qd.render_lesson.get_rna_type().properties["voice_name"].default == espeak.DEFAULT_VOICE


def test_one_lesson_at_a_time(monkeypatch):
    assert render_lesson.QD_OT_render_lesson.poll(bpy.context)
    monkeypatch.setitem(render_lesson._running, "job", object())
    assert not render_lesson.QD_OT_render_lesson.poll(bpy.context)
    assert not bpy.ops.qd.render_lesson.poll()


def test_where_a_lesson_goes_unless_told():
    home = os.path.expanduser("~")
    assert render_lesson.default_output("") == os.path.join(home, "lesson.mp4")
    assert render_lesson.default_output(os.path.join("/classes", "belts.blend")) == os.path.join(
        "/classes", "lesson.mp4"
    )
