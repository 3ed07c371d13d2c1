"""scripts/render_movie.py: presets render, movies decode, chunks and baked files agree, bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.pipeline import engines, output
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.presets import PRESETS
from qd_addon.presentation import captions, program
from tests.pipeline.conftest import assert_same_render, read_png
from tests.presentation.test_reading import read_subtitles, too_short

REPO = Path(__file__).resolve().parents[2]
TINY = ["--resolution", "64x36", "--samples", "1"]


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


def assert_two_frames_in_view(folder):
    frames = sorted(folder.glob("frame_*.png"))
    assert [f.name for f in frames] == ["frame_0020.png", "frame_0021.png"]
    first = read_png(frames[0])
    assert first.shape == (36, 64, 4)
    assert first[..., :3].std() > 0.02  # not a blank image: the demonstrator is in view
    assert not list(folder.glob(".partial*"))


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_preset_renders_two_frames(tmp_path, preset):
    """In Workbench through the command line; then in Cycles, the scene that run built set up
    as ``--engine cycles`` sets it up (the build does not depend on the engine: only
    ``engines.configure_engine`` does), so the scene is built once."""
    assert run("--program", preset, "--frames", "20:21", "--out", tmp_path / "workbench") == 0
    assert_two_frames_in_view(tmp_path / "workbench")
    built = bpy.context.scene
    engines.configure_engine(built, "cycles", 1, (64, 36), built.render.fps)
    output.render_animation(built, 20, 21, tmp_path / "cycles", "frames")
    assert_two_frames_in_view(tmp_path / "cycles")
    workbench, cycles = (read_png(tmp_path / engine / "frame_0020.png") for engine in ("workbench", "cycles"))
    assert np.abs(workbench - cycles).max() > 0.1  # another renderer's picture, not Workbench's again
    assert_every_caption_can_be_read(tmp_path / "workbench", built, tmp_path / "movie.mp4")


def assert_every_caption_can_be_read(frames, built, movie):
    """The subtitle files of the whole animation, as ``--join`` writes them from the frames' join
    plan, read back by a parser of the test's own: every caption on screen at least 2 s and at
    least its characters / 15 seconds, the first from the movie's start, the last to its end."""
    plan = json.loads((frames / output.JOIN_PLAN).read_text(encoding="utf-8"))
    written = output.write_subtitles(movie, [captions.Cue(*cue) for cue in plan["cues"]])
    assert [path.relative_to(movie.parent).as_posix() for path in written] == [
        "captions/movie.vtt",
        "captions/movie.srt",
    ]
    fps = built.render.fps / built.render.fps_base
    for path in written:
        text = path.read_text(encoding="utf-8")
        cues = read_subtitles(text)
        assert cues[0][0] == 0 and cues[-1][1] == round((built.frame_end - built.frame_start + 1) * 1000 / fps)
        assert too_short(text) == [], path.name


def test_a_run_parses_its_program_once(tmp_path, monkeypatch):
    """The command line is the program's edge: a run parses the text once, and what renders it
    (the preset, the keys, the pacing) takes the moves."""
    parsed, parse = [], program.parse
    monkeypatch.setattr(program, "parse", lambda text: parsed.append(text) or parse(text))
    text = '"two turns" i j'
    assert run("--program", text, "--frames", "20:21", "--out", tmp_path / "frames") == 0
    assert parsed == [text]
    assert_two_frames_in_view(tmp_path / "frames")


def test_eevee_smoke(tmp_path):
    assert run("--program", "ijk", "--engine", "eevee", "--out", tmp_path / "eevee.png") == 0
    assert read_png(tmp_path / "eevee.png")[..., :3].std() > 0.02


def test_the_movie_decodes_with_blenders_reader(tmp_path, capsys):
    out = tmp_path / "ijk.mp4"
    assert run("--program", "ijk", "--frames", "1:12", "--fps", "24", "--out", out) == 0
    clip = bpy.data.movieclips.load(str(out))
    assert clip.frame_duration == 12 and tuple(clip.size) == (64, 36)
    assert abs(clip.fps - 24) < 1e-6
    captured = capsys.readouterr()
    progress = [line for line in captured.out.splitlines() if line.startswith("rendering frame ")]
    assert progress[0].startswith("rendering frame 1 of 12 ") and progress[-1].startswith("rendering frame 12 of 12 ")
    assert "left" in progress[-1] and len(progress) <= 12  # plain lines in a log, at most one a frame
    assert "Saved:" not in captured.out  # Blender's own line a frame is kept out without --verbose
    assert not list(tmp_path.glob(".qd-tmp*"))


def test_chunks_give_the_same_frames_as_a_whole_run(tmp_path):
    assert run("--program", "i j", "--frames", "80:99", "--out", tmp_path / "whole") == 0  # x i turning
    assert run("--program", "i j", "--frames", "80:89", "--out", tmp_path / "chunks") == 0
    assert run("--program", "i j", "--frames", "90:99", "--out", tmp_path / "chunks") == 0
    whole = sorted(p.name for p in (tmp_path / "whole").glob("frame_*.png"))
    assert whole == sorted(p.name for p in (tmp_path / "chunks").glob("frame_*.png")) and len(whole) == 20
    for name in whole:
        assert_same_render(read_png(tmp_path / "whole" / name), read_png(tmp_path / "chunks" / name))
    assert np.abs(read_png(tmp_path / "whole" / whole[0]) - read_png(tmp_path / "whole" / whole[-1])).max() > 0.1


RENDER_WITHOUT_ADDON = r"""
import os, sys
import bpy
blend, frames, folder = sys.argv[-3:]
bpy.ops.wm.open_mainfile(filepath=blend)
assert not hasattr(bpy.types.Object, "qd"), "the add-on must not be here"
scene = bpy.context.scene
scene.render.image_settings.file_format = "PNG"
for frame in map(int, frames.split(",")):
    scene.frame_set(frame)
    scene.render.filepath = f"{folder}/farm_{frame}.png"
    bpy.ops.render.render(write_still=True)
sys.stdout.flush()
os._exit(0)  # bpy 4.2 and 4.5 crash or hang at interpreter exit: see qd_addon/pipeline/cli.py
"""


def render_without_addon(blend, frames, folder):
    """Render ``frames`` of the baked ``blend`` into ``folder`` as farm_N.png in stock Blender (a
    process without the add-on)."""
    subprocess.run(
        [sys.executable, "-c", RENDER_WITHOUT_ADDON, str(blend), ",".join(map(str, frames)), str(folder)],
        check=True,
        capture_output=True,
        cwd=folder,
        env=dict(os.environ, PYTHONPATH=""),
    )


def test_the_baked_blend_renders_the_same_frames_without_the_add_on(tmp_path):
    blend = tmp_path / "farm" / "scene.blend"
    assert run("--program", "k k", "--frames", "60:61", "--out", tmp_path / "frames", "--save-blend", blend) == 0
    assert blend.exists() and not list(blend.parent.glob(".*partial*"))
    render_without_addon(blend, (150, 60), tmp_path)  # the late frame straight after opening the file
    np.testing.assert_allclose(
        read_png(tmp_path / "farm_60.png"), read_png(tmp_path / "frames" / "frame_0060.png"), atol=2 / 255
    )
    assert run("--program", "k k", "--frames", "150:150", "--out", tmp_path / "late") == 0
    np.testing.assert_allclose(
        read_png(tmp_path / "farm_150.png"), read_png(tmp_path / "late" / "frame_0150.png"), atol=2 / 255
    )


def test_the_baked_dirac_belts_render_the_same_without_the_add_on(tmp_path):
    blend = tmp_path / "farm.blend"
    assert (
        run("--program", "entanglement", "--frames", "90:90", "--out", tmp_path / "frames", "--save-blend", blend) == 0
    )
    render_without_addon(blend, (90,), tmp_path)
    np.testing.assert_allclose(
        read_png(tmp_path / "farm_90.png"), read_png(tmp_path / "frames" / "frame_0090.png"), atol=2 / 255
    )


def test_the_saved_blend_renders_png_frames_beside_itself(tmp_path):
    blend = tmp_path / "farm.blend"
    assert run("--program", "i", "--frames", "1:1", "--out", tmp_path / "x.mp4", "--save-blend", blend) == 0
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    render = bpy.context.scene.render
    assert render.filepath == "//frames/frame_####" and render.image_settings.file_format == "PNG"


def test_the_axes_are_optional(tmp_path):
    assert run("--program", "i", "--out", tmp_path / "axes.png", "--resolution", "320x180") == 0
    assert run("--program", "i", "--out", tmp_path / "none.png", "--resolution", "320x180", "--no-axes") == 0
    shown, hidden = read_png(tmp_path / "axes.png"), read_png(tmp_path / "none.png")

    def red(image):  # the i axis: red, with little green or blue (the belt's amber has more green)
        scene = image[45:153]  # between the readout and the caption, whose bold i is red too
        return ((scene[..., 0] > 0.55) & (scene[..., 1] < 0.35) & (scene[..., 2] < 0.35)).sum()

    assert red(shown) > 10 and red(hidden) == 0


def test_odd_movie_sizes_are_made_even_for_h264(tmp_path):
    out = tmp_path / "odd.mp4"
    assert run("--program", "i", "--frames", "1:3", "--resolution", "65x37", "--out", out) == 0
    assert tuple(bpy.data.movieclips.load(str(out)).size) == (64, 36)


def test_a_failure_is_one_line_and_status_1(tmp_path, capsys, monkeypatch):
    def broken(*_arguments, **_keywords):
        raise RuntimeError("the engine fell over")

    monkeypatch.setattr(output, "render_still", broken)
    assert run("--program", "i", "--out", tmp_path / "x.png") == 1
    assert capsys.readouterr().err.strip() == "render_movie.py: failed: RuntimeError: the engine fell over"


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["--bogus"], "--bogus"),
        (["--program", "i x j"], "'x'"),
        (["--program", "fig9"], "fig9"),
        (["--frames", "30:20"], "30:20"),
        (["--frames", "1:99999"], "1:99999"),
        (["--frames", "a:b"], "a:b"),
        (["--resolution", "12x"], "12x"),
        (["--engine", "povray"], "povray"),
        (["--fps", "0"], "0"),
        (["--out", "/proc/qd/movie.mp4"], "/proc/qd"),
        (["--out", "movie.gif"], "movie.gif"),
        (["--save-blend", "scene.txt"], "scene.txt"),
        (["--out", "x.png", "--still-frame", "soon"], "soon"),
        (["--program", f'"{"a caption far too long " * 6}" i', "--resolution", "640x360"], "characters fit"),
        (["--program", '"a caption long enough for two lines on a wide frame" i', "--resolution", "120x200"], "fit"),
        (["--reset-seconds", "0"], "reset_seconds"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, arguments, named, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert render_movie.main([*TINY, "--out", "out.mp4", *arguments]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("render_movie.py: error:") and named in error[0]
    assert list(tmp_path.iterdir()) == []


def test_the_command_line_exits_with_status_2(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            str(REPO / "scripts" / "render_movie.py"),
            "--frames",
            "9:1",
            "--out",
            str(tmp_path / "x.mp4"),
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith("render_movie.py: error: --frames 9:1")
    assert list(tmp_path.iterdir()) == []
    help_text = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "render_movie.py"), "--help"], capture_output=True, text=True
    )
    assert help_text.returncode == 0 and "fig3" in help_text.stdout and "--save-blend" in help_text.stdout
