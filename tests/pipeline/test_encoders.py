"""Both encoders keep the frames' colours and chapter marks: imageio-ffmpeg's ffmpeg and
Blender's own sequencer (what ``blender -b -P`` gets without the pipeline's packages). Each movie
is decoded by ffmpeg and compared with the PNG frame the same run renders."""

import os
import shutil
import sys

import pytest

from qd_addon.pipeline import render as render_movie
from tests.movie_colours import CHAPTERS, FFMPEG, FRAMES, HELD, PACE, SIZE, assert_same_colours, chapter_titles


@pytest.fixture
def blenders_encoder(monkeypatch):
    """The sequencer path: imageio-ffmpeg cannot be imported."""
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)


@pytest.fixture
def ffmpeg_on_path(tmp_path, monkeypatch):
    """An ``ffmpeg`` on PATH (imageio-ffmpeg's binary), as Debian's Blender has /usr/bin/ffmpeg."""
    folder = tmp_path / "bin"
    folder.mkdir()
    if sys.platform == "win32":  # a copy: Windows makes links only with the right to, Wine none
        shutil.copy(FFMPEG, folder / "ffmpeg.exe")
    else:
        (folder / "ffmpeg").symlink_to(FFMPEG)
    monkeypatch.setenv("PATH", f"{folder}{os.pathsep}{os.environ['PATH']}")


def movie_and_frame(tmp_path):
    """A movie of the lesson and its held frame as a PNG, rendered with the same options."""
    options = ["--resolution", "x".join(map(str, SIZE)), *PACE]
    assert render_movie.main([*options, "--frames", f"1:{FRAMES}", "--out", str(tmp_path / "m.mp4")]) == 0
    assert render_movie.main([*options, "--frames", f"{HELD}:{HELD}", "--out", str(tmp_path / "f")]) == 0
    return tmp_path / "m.mp4", tmp_path / "f" / f"frame_{HELD:04d}.png"


def test_imageio_ffmpeg_keeps_the_colours_and_marks_the_chapters(tmp_path):
    movie, png = movie_and_frame(tmp_path)
    assert_same_colours(movie, png, HELD - 1)
    assert chapter_titles(movie) == CHAPTERS


def test_blenders_sequencer_keeps_the_colours_and_marks_the_chapters(tmp_path, blenders_encoder, ffmpeg_on_path):
    movie, png = movie_and_frame(tmp_path)
    assert_same_colours(movie, png, HELD - 1)
    assert chapter_titles(movie) == CHAPTERS


def test_without_an_ffmpeg_blenders_movie_says_it_has_no_chapters(tmp_path, blenders_encoder, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    assert (
        render_movie.main(
            ["--resolution", "64x36", "--program", "i j", "--frames", "1:4", "--out", str(tmp_path / "m.mp4")]
        )
        == 0
    )
    said = [line for line in capsys.readouterr().out.splitlines() if "chapter" in line]
    assert len(said) == 1 and "no ffmpeg" in said[0], said
    assert chapter_titles(tmp_path / "m.mp4") == []
