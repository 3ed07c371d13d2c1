"""Render Lesson (qd.render_lesson) under the bpy module, where it runs to completion: what it
writes, what it refuses before any work, and the open file, which it never changes."""

import os

import bpy
import pytest

from qd_addon.presentation import program
from qd_addon.ui import render_lesson
from tests.movie_colours import chapter_titles

SMALL = {"resolution_x": 160, "resolution_y": 90, "fps": 6}


def open_file():
    return sorted(o.name for o in bpy.data.objects), sorted(s.name for s in bpy.data.scenes)


def test_it_writes_the_lesson_and_leaves_the_open_file(belt, tmp_path, capsys):
    before = open_file()
    movie = tmp_path / "lessons" / "y.mp4"
    assert bpy.ops.qd.render_lesson(program="k k", filepath=str(movie), **SMALL) == {"FINISHED"}
    assert sorted(p.name for p in movie.parent.iterdir()) == ["y.mp4", "y.srt", "y.vtt"]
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
        ({"filepath": "{folder}/notes.txt"}, "Output {folder}/notes.txt: expected a .mp4, .png or .html file"),
        (
            {"audio": "{elsewhere}/voice.flac"},
            "Audio {elsewhere}/voice.flac: expected a .wav, .mp3, .m4a, .ogg recording",
        ),
        ({"narration": "{folder}/missing.vtt"}, "Narration {folder}/missing.vtt: cannot read it"),
        (  # the language's own message (tests/presentation/program_corpus.json)
            {"program": "i " * (program.MAX_TOKENS + 1)},
            f"a program has at most {program.MAX_TOKENS} tokens; token {program.MAX_TOKENS + 1} starts at character",
        ),
    ],
)
def test_bad_input_is_refused_before_any_work(tmp_path, settings, said):
    folder, elsewhere = tmp_path / "kept", tmp_path / "inputs"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "y.mp4").write_bytes(b"the previous movie")
    (elsewhere / "voice.flac").write_bytes(b"fLaC")  # there, so that its kind is what is wrong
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
        said.format(folder=folder, elsewhere=elsewhere) in str(refused.value)
        and "--" not in str(refused.value).split(": ", 1)[1]
    )
    assert [p.name for p in folder.iterdir()] == ["y.mp4"] and (folder / "y.mp4").read_bytes() == b"the previous movie"
    assert open_file() == before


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
