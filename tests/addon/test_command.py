"""`blender --command qd`: its subcommands, its exit statuses and the name it gives itself."""

import sys

import pytest

from qd_addon.pipeline import command
from tests.movie_colours import chapter_titles


@pytest.mark.parametrize(
    ("argv", "typed"),
    [
        (["blender", "--command", "qd", "render"], "blender --command qd"),
        (["/opt/blender/blender", "-c", "qd", "render", "--out", "x.mp4"], "blender -c qd"),
        (["blender", "-b", "x.blend", "-c", "qd"], "blender -c qd"),
        ([], "blender --command qd"),  # no arguments to read: Blender's own spelling
    ],
)
def test_the_command_is_named_as_it_was_typed(argv, typed):
    assert command.typed(argv) == typed


@pytest.mark.parametrize(
    ("argv", "status", "said"),
    [
        (["--help"], 0, None),
        ([], 2, "blender -c qd: error: no subcommand: expected render (see blender -c qd --help)"),
        (["frob", "--out", "x"], 2, "blender -c qd: error: unknown subcommand 'frob': expected render"),
        (["render", "--fps", "0"], 2, "blender -c qd render: error: --fps must be between 1 and 240, got 0"),
        (["render", "--out", "x.txt"], 2, "blender -c qd render: error: --out x.txt: expected a .mp4"),
    ],
)
def test_its_exit_statuses_and_one_line_errors(monkeypatch, capsys, argv, status, said):
    monkeypatch.setattr(sys, "argv", ["blender", "-c", "qd", *argv])
    assert command.execute(argv) == status
    out, err = capsys.readouterr()
    if said is None:
        assert out.startswith("usage: blender -c qd SUBCOMMAND [options]") and "  render " in out and not err
    else:
        assert len(err.splitlines()) == 1 and err.startswith(said), err


def test_render_renders_as_render_movie_does(monkeypatch, capsys, tmp_path):
    """In the process itself, as Blender runs a command: the movie, its chapters and subtitles."""
    monkeypatch.setattr(sys, "argv", ["blender", "--command", "qd", "render"])
    movie = tmp_path / "x.mp4"
    argv = ["render", "--program", "i j", "--fps", "6", "--resolution", "64x36", "--out", str(movie)]
    assert command.execute(argv) == 0
    assert f"wrote the movie {movie} (" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "x.mp4"]
    assert sorted(p.name for p in (tmp_path / "captions").iterdir()) == ["x.srt", "x.vtt"]
    assert chapter_titles(movie) == ["q = 1", "q = i", "i j = k"]


def test_the_render_help_names_the_command(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["blender", "--command", "qd", "render", "--help"])
    assert command.execute(["render", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: blender --command qd render [-h] [--program PROGRAM]")
