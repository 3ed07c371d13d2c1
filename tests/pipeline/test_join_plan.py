"""--join against damaged join plans and frames, and frames as they were rendered: every field of
qd-join.json checked for its type and range (exit 2, one line, "qd-join.json is damaged",
nothing written), frames that are not qd's 8-bit RGB refused, and frames of odd sizes joined
as the local movie of the same frames is made."""

import json
import shutil
import struct
import sys
import zlib

import bpy
import numpy as np
import pytest

from qd_addon.pipeline import render as render_movie
from tests.pipeline.conftest import read_png, snapshot, temporaries
from tests.pipeline.test_farm import decoded

LESSON = ["--program", "i", "--fps", "4", "--resolution", "64x36", "--samples", "1"]  # 31 frames


def run(*arguments):
    return render_movie.main([*LESSON, *map(str, arguments)])


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A folder of frames and its plan, rendered once: copied by each test that damages it."""
    folder = tmp_path_factory.mktemp("plan") / "frames"
    assert run("--out", folder) == 0
    return folder


@pytest.fixture
def frames(rendered, tmp_path):
    folder = tmp_path / "frames"
    shutil.copytree(rendered, folder)
    return folder


def refused(tmp_path, capsys, folder, named):
    """--join of ``folder`` exits 2 with one line saying ``named``, and writes nothing."""
    before = snapshot(folder)
    capsys.readouterr()
    assert run("--join", folder, "--out", tmp_path / "joined.mp4") == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith(f"render_movie.py: error: --join {folder}: "), error
    assert named in error[0], error[0]
    assert sorted(path.name for path in tmp_path.iterdir()) == ["frames"]
    assert snapshot(folder) == before and temporaries(folder) == []
    return error[0]


def test_the_plan_joins_as_rendered(frames, tmp_path):
    assert run("--join", frames, "--out", tmp_path / "joined.mp4") == 0  # the damaged cases below start from it
    assert bpy.data.movieclips.load(str(tmp_path / "joined.mp4")).frame_duration == 31


DAMAGED = {  # field: values a plan must not hold there
    "fps": ["NaN", "Infinity", "-Infinity", "1e-300", "0", "-4", "241", "1e400", "true", '"4"', "null", "[4]"],
    "size": ["[64, 36.5]", "[0, 36]", "[true, 36]", "[64]", "[64, 36, 3]", "[9000, 36]", '"64x36"', "[64, -36]"],
    "first": ["-1", "1.5", "2000000", "true", "null", "NaN"],
    "shows": ["[]", '"1"', '[1, "2"]', "[2, 3]", "[1, 1, 5]", "[1, 2, 1]", "[1.0]", "[true]", "[1, null]"],
    "cues": [
        '[[1000, 500, "reversed"]]',
        '[[-5, 100, "before the start"]]',
        '[[0, 1000000000, "past the end"]]',
        '[[0, 500, "a"], [400, 900, "overlapping"]]',
        '[[500, 900, "b"], [0, 400, "out of order"]]',
        '[[0, 100, ""]]',
        '[[0, 100, "   "]]',
        "[[0, 100, 5]]",
        '[[0, 100, "\\ud800 a lone surrogate"]]',
        f'[[0, 100, "{"x" * 10001}"]]',
        "[[0, 100]]",
        '[[0.5, 100, "x"]]',
        '[[false, 100, "x"]]',
        '{"0": "x"}',
        "null",
    ],
    "chapters": [
        '[[NaN, "a"]]',
        '[[-1, "a"]]',
        '[[1e9, "a"]]',
        '[[1, "a"], [0.5, "b"]]',
        '[[0, "a"], [0, "b"]]',
        "[[0, 5]]",
        '[[0, ""]]',
        '"none"',
        "[]",
        '[[true, "a"]]',
    ],
    "captions": ['"hard"', "1", "null", '"Soft"'],
    "format": ['"qd join plan 2"', "1", "null"],
}
CASES = [(field, value) for field, values in DAMAGED.items() for value in values]


@pytest.mark.parametrize("field, value", CASES, ids=[f"{field}={value[:30]}" for field, value in CASES])
def test_every_field_of_a_damaged_plan_is_refused_by_name(frames, tmp_path, capsys, field, value):
    plan = (frames / "qd-join.json").read_text(encoding="utf-8")
    good = json.loads(plan)
    damaged = json.dumps({**good, field: None}).replace(f'"{field}": null', f'"{field}": {value}')
    (frames / "qd-join.json").write_text(damaged, encoding="utf-8")
    message = refused(tmp_path, capsys, frames, "qd-join.json is damaged: ")
    assert field in message or field.rstrip("s") in message or "frame" in message, message
    assert len(message) < 400


@pytest.mark.parametrize(
    "text, named",
    [
        ("{", "it is not JSON"),
        ("[" * 100_000, "it is not JSON"),  # nesting past the parser's recursion
        ('{"fps": ' + "9" * 5000 + "}", "it is not JSON"),  # an integer past Python's digits limit
        ("[]", "it holds list"),
        ('"a plan"', "it holds str"),
        ("", "it is not JSON"),
    ],
)
def test_a_plan_that_is_not_a_plans_json_is_damaged(frames, tmp_path, capsys, text, named):
    (frames / "qd-join.json").write_text(text, encoding="utf-8")
    refused(tmp_path, capsys, frames, f"qd-join.json is damaged: {named}")


def test_a_plan_with_a_field_unknown_or_missing_is_damaged(frames, tmp_path, capsys):
    good = json.loads((frames / "qd-join.json").read_text(encoding="utf-8"))
    (frames / "qd-join.json").write_text(json.dumps({**good, "audio": "a.wav"}), encoding="utf-8")
    refused(tmp_path, capsys, frames, "qd-join.json is damaged: an unknown field")
    del good["cues"]
    (frames / "qd-join.json").write_text(json.dumps(good), encoding="utf-8")
    refused(tmp_path, capsys, frames, "qd-join.json is damaged: no 'cues' field")
    (frames / "qd-join.json").write_bytes(b'{"format": "\xff"}')
    refused(tmp_path, capsys, frames, "qd-join.json: byte 13 is not UTF-8 text")
    (frames / "qd-join.json").unlink()
    refused(tmp_path, capsys, frames, "qd-join.json: there is none")


def png(path, width, height, colour, depth):
    """A whole PNG of one colour type and bit depth (not one qd renders), written with zlib."""
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    row = b"\0" + b"\x80" * (width * channels * depth // 8)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(row * height))
        + chunk(b"IEND", b"")
    )


@pytest.mark.parametrize(
    "colour, depth, named",
    [(6, 8, "8-bit RGBA"), (2, 16, "16-bit RGB"), (0, 8, "8-bit grey"), (4, 8, "8-bit grey with alpha")],
)
def test_a_frame_that_is_not_8_bit_rgb_is_damaged(frames, tmp_path, capsys, colour, depth, named):
    shown = max(json.loads((frames / "qd-join.json").read_text(encoding="utf-8"))["shows"])  # a frame the movie shows
    png(frames / f"frame_{shown:04d}.png", 64, 36, colour, depth)
    refused(tmp_path, capsys, frames, f"frame_{shown:04d}.png is damaged: it is {named}, not the 8-bit RGB qd renders")


@pytest.fixture(params=["imageio-ffmpeg", "sequencer"])
def encoder(request, monkeypatch):
    if request.param == "sequencer":
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    return request.param


@pytest.mark.parametrize(
    "resolution, quality, size",
    [("48x27", "final", (48, 27)), ("66x38", "preview", (33, 19)), ("17x16", "final", (17, 16))],
)
def test_frames_of_odd_sizes_join_as_the_local_movie_is_made(tmp_path, encoder, resolution, quality, size):
    options = ["--resolution", resolution, "--quality", quality]
    assert run(*options, "--out", tmp_path / "frames") == 0
    assert read_png(tmp_path / "frames" / "frame_0001.png").shape[:2] == size[::-1]  # the frames as asked
    assert run(*options, "--join", tmp_path / "frames", "--out", tmp_path / "joined.mp4") == 0
    assert run(*options, "--out", tmp_path / "local.mp4") == 0
    even = tuple(side - side % 2 for side in size)
    for movie in ("joined.mp4", "local.mp4"):
        clip = bpy.data.movieclips.load(str(tmp_path / movie))
        assert (clip.frame_duration, tuple(clip.size)) == (31, even)
    sys.modules.pop("imageio_ffmpeg", None) if encoder == "sequencer" else None
    joined = decoded(tmp_path / "joined.mp4")
    for number in (1, 12, 24):  # each movie frame is its frame, its last column or row left out
        frame = read_png(tmp_path / "frames" / f"frame_{number:04d}.png")[::-1, :, :3]  # rows from the top
        expected = frame[: even[1], : even[0]] * 255.0
        assert np.abs(joined[number - 1].astype(float) - expected).mean() < 4.0
