"""scripts/render_movie.py under the binary (``blender -b -P scripts/render_movie.py -- ...``):
a movie and stills decoded by ffmpeg, each engine, bad input, and a --save-blend file that
stock Blender renders to the pipeline's own frames, and a farm bundle run with stock Blender."""

import shlex
import shutil
import subprocess
import sys
import wave
from pathlib import Path

import numpy as np
import pytest
import yaml

from qd_addon.presentation.captions import subtitle_file
from tests.blender_binary.conftest import result_of
from tests.movie_colours import CHAPTERS, FRAMES, HELD, PACE, SIZE, assert_same_colours, chapter_titles

STILL = 128, 72  # the belt a few hundred pixels: enough to compare engines, EEVEE still quick


def render(chroot, *options, size=(64, 36), check=True):
    resolution = "x".join(map(str, size))
    return chroot.blender(
        "-b", "-P", "scripts/render_movie.py", "--", "--resolution", resolution, *options, check=check
    )


def belt_mask(rgb):
    """Where the belt's blue bottom face shows: blue well above red (the background is grey)."""
    rgb = rgb.astype(int)
    return rgb[..., 2] - rgb[..., 0] > 20


def test_a_movie_decodes_to_its_frames(chroot, tmp_path):
    movie = tmp_path / "i.mp4"
    render(chroot, "--program", "i", "--fps", "10", "--frames", "1:45", "--out", movie)  # i reached at frame 41
    assert chroot.probe(movie) == (45, 64, 36)
    frames = chroot.pixels(movie)
    assert np.abs(frames[0].astype(int) - frames[-1]).max() > 50  # the tag has turned
    # with its captions, and no temporaries left (encoded by Blender's sequencer: no imageio-ffmpeg here)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "i.mp4"]
    assert sorted(p.name for p in (tmp_path / "captions").iterdir()) == ["i.srt", "i.vtt"]
    assert (tmp_path / "captions" / "i.vtt").read_text(encoding="utf-8").startswith("WEBVTT\n\n1\n00:00:00.000 --> ")


def test_blenders_sequencer_keeps_the_frames_colours_and_chapters(chroot, tmp_path):
    """No imageio-ffmpeg in Debian's Python: the sequencer encodes, in a scene whose own view
    would be AgX, and Debian's /usr/bin/ffmpeg adds the chapter marks."""
    movie, frames = tmp_path / "m.mp4", tmp_path / "f"
    render(chroot, *PACE, "--frames", f"1:{FRAMES}", "--out", movie, size=SIZE)
    render(chroot, *PACE, "--frames", f"{HELD}:{HELD}", "--out", frames, size=SIZE)
    assert_same_colours(movie, frames / f"frame_{HELD:04d}.png", HELD - 1)
    assert chapter_titles(movie) == CHAPTERS


def test_a_narrated_movie_carries_its_recording(chroot, tmp_path):
    """--narration and --audio under the binary (Blender's sequencer muxes the sound): ffprobe
    finds the AAC stream, the movie is as long as the recording, the subtitles are the cues."""
    rate, seconds = 22050, 4.5
    with wave.open(str(tmp_path / "voice.wav"), "wb") as recording:  # a 220 Hz tone stands in for a voice
        recording.setnchannels(1)
        recording.setsampwidth(2)
        recording.setframerate(rate)
        tone = 8000 * np.sin(2 * np.pi * 220 * np.arange(int(rate * seconds)) / rate)
        recording.writeframes(tone.astype(np.int16).tobytes())
    (tmp_path / "cues.vtt").write_text(
        "WEBVTT\n\n00:00.000 --> 00:01.800\nfirst i\n\n00:02.000 --> 00:04.000\nthen j\n", encoding="utf-8"
    )
    movie = tmp_path / "narrated.mp4"
    render(
        chroot,
        "--program",
        "i j",
        "--fps",
        "8",
        "--narration",
        tmp_path / "cues.vtt",
        "--audio",
        tmp_path / "voice.wav",
        "--out",
        movie,
    )
    streams = chroot.run(
        "ffprobe", "-v", "error", "-show_entries", "stream=codec_type,codec_name", "-of", "csv=p=0", movie
    ).stdout.split()
    assert sorted(stream for stream in streams if not stream.endswith(",data")) == ["aac,audio", "h264,video"]
    frames, _, _ = chroot.probe(movie)
    assert frames / 8 >= seconds
    assert "then j" in (tmp_path / "captions" / "narrated.vtt").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def workbench_still(chroot, tmp_path_factory):
    still = tmp_path_factory.mktemp("workbench") / "ijk.png"
    render(chroot, "--program", "ijk", "--engine", "workbench", "--out", still, size=STILL)
    return chroot.pixels(still)[0]


def test_workbench_still(chroot, workbench_still):
    assert workbench_still.shape == (STILL[1], STILL[0], 3)
    assert 40 < belt_mask(workbench_still).sum() < STILL[0] * STILL[1] / 10  # a belt, not the picture


@pytest.mark.parametrize("engine", ["cycles", "eevee"])
def test_the_other_engines_show_the_same_belt(chroot, tmp_path, workbench_still, engine):
    """Cycles (which in Debian's build has no OpenImageDenoise) and EEVEE (through Mesa): the
    belt where Workbench draws it."""
    still = tmp_path / f"{engine}.png"
    render(chroot, "--program", "ijk", "--engine", engine, "--samples", "16", "--out", still, size=STILL)
    pixels = chroot.pixels(still)[0]
    assert pixels.shape == (STILL[1], STILL[0], 3)
    mask, reference = belt_mask(pixels), belt_mask(workbench_still)
    overlap = (mask & reference).sum() / (mask | reference).sum()
    assert overlap > 0.5


@pytest.mark.parametrize(
    "options, named",
    [
        (["--engine", "nope"], "--engine"),
        (["--program", "i x"], "x"),
        (["--frames", "9:3"], "9:3"),
    ],
)
def test_bad_input_exits_2_with_one_line(chroot, tmp_path, options, named):
    result = render(chroot, *options, "--out", tmp_path / "x.png", check=False)
    errors = [line for line in result.stdout.splitlines() if line.startswith("render_movie.py:")]
    assert result.returncode == 2, result.stdout
    assert len(errors) == 1 and named in errors[0], result.stdout
    assert list(tmp_path.iterdir()) == []


# Printed by stock Blender before it renders: the add-on is not there.
NO_ADDON = r"""
import bpy
print("RESULT " + str(hasattr(bpy.types.Object, "qd")).lower())
"""


def test_a_saved_blend_renders_in_stock_blender_to_the_pipelines_frames(chroot, tmp_path):
    blend = tmp_path / "farm" / "scene.blend"
    render(chroot, "--program", "ijk", "--frames", "20:22", "--out", tmp_path / "own", "--save-blend", blend)
    farm = chroot.blender("-b", blend, "--python-expr", NO_ADDON, "-s", "20", "-e", "22", "-a", user=tmp_path / "user")
    assert result_of(farm.stdout) is False
    names = [f"frame_{n:04d}.png" for n in (20, 21, 22)]
    assert sorted(p.name for p in (tmp_path / "own").glob("frame_*.png")) == names
    assert sorted(p.name for p in (tmp_path / "farm" / "frames").iterdir()) == names
    for frame, name in zip((20, 21, 22), names):  # the pipeline's still of a frame: Workbench's FXAA, as stock
        own = tmp_path / f"still_{frame}.png"  # Blender renders every frame (its movies leave FXAA off in motion)
        render(chroot, "--program", "ijk", "--still-frame", str(frame), "--out", own)
        own = chroot.pixels(own)[0].astype(int)
        baked = chroot.pixels(tmp_path / "farm" / "frames" / name)[0].astype(int)
        assert np.abs(own - baked).max() <= 8 and np.abs(own - baked).mean() < 0.5, name


def test_a_farm_bundle_runs_with_stock_blender_and_joins_the_local_movie(chroot, tmp_path):
    """The bundle written by the binary, run by `openjd run` (on the host, from the .venv) with
    the chroot's Blender as the workers' Blender: stock, with an empty user folder (no add-on)."""
    lesson = ["--program", "i", "--fps", "10"]
    bundle = tmp_path / "bundle"
    render(chroot, *lesson, "--farm-bundle", bundle, "--farm-chunk-size", "12", "--out", "lesson.mp4")
    template = yaml.safe_load((bundle / "template.yaml").read_text())
    (blender,) = [p["default"] for p in template["parameterDefinitions"] if p["name"] == "Blender"]
    assert Path(blender).name.startswith("blender")  # the binary that wrote it, not a Python
    workers = tmp_path / "blender"
    command = chroot.command("blender", env={"BLENDER_USER_RESOURCES": str(tmp_path / "empty")})
    workers.write_text(f'#!/bin/sh\nexec {shlex.join(map(str, command))} "$@"\n')
    workers.chmod(0o755)
    openjd = Path(sys.executable).with_name("openjd")
    result = subprocess.run(
        [openjd, "run", bundle / "template.yaml", "-p", f"Blender={workers}"], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-4000:]
    local = tmp_path / "local" / "lesson.mp4"
    render(chroot, *lesson, "--out", local)
    farmed = bundle / "output" / "lesson.mp4"
    assert chroot.probe(farmed) == chroot.probe(local) == (76, 64, 36)
    assert np.array_equal(chroot.pixels(farmed), chroot.pixels(local))
    for suffix in (".vtt", ".srt"):
        assert subtitle_file(farmed, suffix).read_text() == subtitle_file(local, suffix).read_text()


def test_what_is_not_the_runs_is_refused_and_names_with_pattern_characters_work(chroot, tmp_path):
    (tmp_path / "captions" / "m.vtt").mkdir(parents=True)
    (tmp_path / "captions" / "m.vtt" / "notes.txt").write_text("mine")
    result = render(chroot, "--program", "i", "--frames", "1:3", "--out", tmp_path / "m.mp4", check=False)
    errors = [line for line in result.stdout.splitlines() if line.startswith("render_movie.py:")]
    in_the_way = tmp_path / "captions" / "m.vtt"
    assert result.returncode == 2 and len(errors) == 1 and f"{in_the_way} is a folder" in errors[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions"] and (in_the_way / "notes.txt").exists()
    odd = tmp_path / "a%d {x}#\nb"  # ffmpeg's image2 pattern, Blender's templates and frame numbers, a newline
    odd.mkdir()
    render(chroot, "--program", "i", "--frames", "1:3", "--out", odd / "m.mp4")  # the sequencer encodes here
    assert chroot.probe(odd / "m.mp4") == (3, 64, 36)
    assert sorted(p.name for p in odd.iterdir()) == ["captions", "m.mp4"]
    assert sorted(p.name for p in (odd / "captions").iterdir()) == ["m.srt", "m.vtt"]


def test_the_output_folder_removed_mid_render_fails_in_one_line_and_leaves_nothing(chroot, tmp_path):
    folder = tmp_path / "renders"
    argv = ["blender", "-b", "-P", "scripts/render_movie.py", "--", "--resolution", "64x36", "--program", "i j"]
    process = subprocess.Popen(
        chroot.command(*argv, "--verbose", "--out", folder / "m.mp4", env={"BLENDER_USER_RESOURCES": str(chroot.user)}),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    for line in process.stdout:
        if "Saved:" in line:
            break
    shutil.rmtree(folder)
    rest, _ = process.communicate(timeout=300)
    errors = [line for line in rest.splitlines() if line.startswith("render_movie.py:")]
    assert process.returncode == 1, rest[-2000:]
    assert len(errors) == 1 and "removed during the run" in errors[0]
    assert list(tmp_path.iterdir()) == []


def test_hostile_inputs_are_refused_and_odd_frames_join_under_the_binary(chroot, tmp_path):
    """The binary's Python opens a FIFO as a narration without waiting, refuses an input that is an
    output, and joins frames of an odd size through Blender's own image reader and sequencer."""
    import os

    os.mkfifo(tmp_path / "fifo.vtt")
    subtitles = tmp_path / "captions" / "lesson.vtt"  # the movie's own subtitles
    subtitles.parent.mkdir()
    subtitles.write_text("WEBVTT\n\nNOTE mine\n\n00:00.000 --> 00:01.000\na &amp; b\n", encoding="utf-8")
    before = subtitles.read_bytes()
    for narration, named in (("fifo.vtt", "it is a pipe"), ("captions/lesson.vtt", "is also an output of this run")):
        result = render(
            chroot, "--program", "i", "--narration", tmp_path / narration, "--out", tmp_path / "lesson.mp4", check=False
        )
        errors = [line for line in result.stdout.splitlines() if line.startswith("render_movie.py:")]
        assert result.returncode == 2 and len(errors) == 1 and named in errors[0], result.stdout
    assert subtitles.read_bytes() == before
    render(chroot, "--program", "i", "--fps", "4", "--out", tmp_path / "frames", size=(48, 27))
    render(chroot, "--join", tmp_path / "frames", "--out", tmp_path / "joined.mp4")
    rendered = len(list((tmp_path / "frames").glob("frame_*.png")))
    assert rendered > 20 and chroot.probe(tmp_path / "joined.mp4") == (rendered, 48, 26)  # every frame, its height even
