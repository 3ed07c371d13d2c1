"""The command-line tools' shared pieces: the PNG writer (read back by Blender), WxH sizes, the
scripts' own arguments."""

import struct
import sys
import types
import zlib

import bpy
import numpy as np
import pytest

from qd_addon.pipeline import cli
from tests.pipeline.conftest import read_png


def test_write_png_round_trip_through_blenders_reader(tmp_path):
    rgb = np.random.default_rng(1).random((5, 7, 3))
    path = tmp_path / "image.png"
    cli.write_png_atomically(path, rgb)
    data = path.read_bytes()
    length, kind = struct.unpack(">I4s", data[8:16])
    assert (kind, struct.unpack(">IIBBBBB", data[16 : 16 + length])) == (b"IHDR", (7, 5, 8, 2, 0, 0, 0))
    start = data.index(b"IDAT")
    (idat_length,) = struct.unpack(">I", data[start - 4 : start])
    rows = np.frombuffer(zlib.decompress(data[start + 4 : start + 4 + idat_length]), np.uint8).reshape(5, 1 + 7 * 3)
    np.testing.assert_array_equal(rows[:, 1:].reshape(5, 7, 3), np.round(rgb * 255).astype(np.uint8))
    blender = read_png(path)[::-1, :, :3]  # Blender's rows start at the bottom
    np.testing.assert_allclose(blender, np.round(rgb * 255) / 255, atol=1 / 255 + 1e-6)
    assert [p.name for p in tmp_path.iterdir()] == ["image.png"]
    with pytest.raises(ValueError, match="shape"):
        cli.write_png(path, rgb[..., :2])


@pytest.mark.parametrize("text, message", [("12x", "WxH"), ("axb", "WxH"), ("8x8", "between 16")])
def test_resolution_names_bad_text(text, message):
    with pytest.raises(cli.UsageError, match=message):
        cli.resolution(text)
    assert cli.resolution("640x360") == (640, 360)


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["/usr/bin/blender", "-b", "-P", "scripts/x.py", "--", "--out", "a.png"], ["--out", "a.png"]),
        (["/usr/bin/blender", "-b", "-P", "scripts/x.py"], []),  # Blender's own arguments are not the script's
    ],
)
def test_command_line_arguments_under_a_blender_binary(monkeypatch, argv, expected):
    blender = types.SimpleNamespace(app=types.SimpleNamespace(binary_path="/usr/bin/blender"))
    monkeypatch.setitem(sys.modules, "bpy", blender)  # the binary itself: tests/blender_binary
    monkeypatch.setattr(sys, "argv", argv)
    assert cli.command_line_arguments() == expected


def test_command_line_arguments_under_the_bpy_module(monkeypatch):
    assert bpy.app.binary_path == ""  # the module: sys.argv is python's
    monkeypatch.setattr(sys, "argv", ["scripts/x.py", "--out", "a.png"])
    assert cli.command_line_arguments() == ["--out", "a.png"]
