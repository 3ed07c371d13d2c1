"""Both encoders keep the frames' colours and chapter marks and write ``--captions soft`` as the
movie's subtitle track: imageio-ffmpeg's ffmpeg and Blender's own sequencer (what ``blender -b
-P`` gets without the pipeline's packages). Each movie is decoded by ffmpeg and compared with
the PNG frame the same run renders, or the subtitle files the run writes."""

import os
import shutil
import subprocess
import sys

import bpy
import pytest

from qd_addon.pipeline import render as render_movie
from qd_addon.presentation import captions
from tests.movie_colours import CHAPTERS, FFMPEG, FRAMES, HELD, PACE, SIZE, assert_same_colours, chapter_titles
from tests.presentation.test_reading import read_subtitles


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


def soft_movie(tmp_path):
    """A movie of the lesson with ``--captions soft``: its captions in its own subtitle track."""
    out = tmp_path / "soft.mp4"
    options = ["--resolution", "64x36", *PACE, "--captions", "soft", "--out", str(out)]
    assert render_movie.main(options) == 0
    return out


def track_cues(movie):
    """The cues of the movie's first subtitle track, decoded by ffmpeg as SubRip and read by the
    reading test's own parser: [(start, end, lines)]; [] for a movie without one."""
    result = subprocess.run(
        [FFMPEG, "-v", "error", "-i", str(movie), "-map", "0:s:0?", "-f", "srt", "-"],
        capture_output=True,
        text=True,
        encoding="utf-8",
    )
    if result.returncode and "does not contain any stream" in result.stderr:
        return []
    assert result.returncode == 0, result.stderr
    return read_subtitles(result.stdout)


def assert_soft(movie):
    """Its track holds the cues of the subtitle files written for it, and its picture no caption."""
    written = read_subtitles(captions.subtitle_file(movie, ".srt").read_text(encoding="utf-8"))
    assert track_cues(movie) == written and len(written) == 5
    assert not [obj for obj in bpy.context.scene.objects if "qd_caption" in obj]  # none burnt in
    assert chapter_titles(movie)[:2] == CHAPTERS


def test_imageio_ffmpeg_writes_soft_captions_as_the_movies_subtitle_track(tmp_path):
    assert_soft(soft_movie(tmp_path))


def test_blenders_sequencer_gets_soft_captions_through_the_ffmpeg_on_path(tmp_path, blenders_encoder, ffmpeg_on_path):
    assert_soft(soft_movie(tmp_path))


def test_without_an_ffmpeg_soft_captions_are_refused_before_any_work(tmp_path, blenders_encoder, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    out = tmp_path / "renders" / "soft.mp4"
    assert render_movie.main(["--resolution", "64x36", "--captions", "soft", "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--captions soft" in error[0] and "ffmpeg" in error[0]
    assert sorted(os.listdir(tmp_path)) == []
