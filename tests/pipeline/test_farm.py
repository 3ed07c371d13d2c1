"""Render farms for real: an Open Job Description bundle run end to end by `openjd run` and checked
by openjd-model, its movie and subtitles against the local run's; chunk processes sharing one
folder at the same time; the join refusing a folder with a frame missing or damaged."""

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
import yaml
from openjd import model

from qd_addon import safe_write
from qd_addon.pipeline import farm
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.cli import UsageError
from qd_addon.presentation import captions
from qd_addon.presentation.captions import subtitle_file
from tests.pipeline.conftest import (
    TONE_RATE,
    assert_same_movie,
    assert_same_render,
    loudness,
    read_png,
    sound_track,
    temporaries,
    tone,
)

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "render_movie.py"
OPENJD = Path(sys.executable).with_name("openjd")  # installed from farm-requirements.txt by scripts/run.sh
LESSON = ["--program", "i", "--fps", "10", "--resolution", "64x36"]  # 76 frames, a hold at each end


def run(*arguments):
    return render_movie.main([*LESSON, *map(str, arguments)])


def decoded(movie):
    """A movie's frames as an (n, height, width, 3) array, decoded by ffmpeg (imageio-ffmpeg's)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(movie))
    meta = next(reader)
    width, height = meta["size"]
    return np.stack([np.frombuffer(frame, np.uint8).reshape(height, width, 3) for frame in reader])


def chapters(movie):
    """The chapter marks ffmpeg reads from a movie (its ffmetadata's CHAPTER blocks)."""
    import imageio_ffmpeg

    result = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(movie), "-f", "ffmetadata", "-"],
        capture_output=True,
        text=True,
        check=True,
    )
    return result.stdout[result.stdout.index("[CHAPTER]") :]


def frame_numbers(folder):
    return sorted(int(path.stem.split("_")[1]) for path in folder.glob("frame_*.png"))


def test_openjd_runs_the_bundle_and_makes_the_local_movie(tmp_path):
    bundle = tmp_path / "bundle"
    assert run("--farm-bundle", bundle, "--farm-chunk-size", "8", "--out", "lesson.mp4") == 0
    assert not (tmp_path / "lesson.mp4").exists()  # a bundle renders nothing here
    check = subprocess.run([OPENJD, "check", bundle / "template.yaml"], capture_output=True, text=True)
    assert check.returncode == 0 and "passes validation" in check.stdout, check.stdout + check.stderr

    template = model.decode_job_template(
        template=yaml.safe_load((bundle / "template.yaml").read_text()), supported_extensions=["TASK_CHUNKING"]
    )
    values = model.preprocess_job_parameters(
        job_template=template, job_parameter_values={}, job_template_dir=bundle, current_working_dir=tmp_path
    )
    job = model.create_job(job_template=template, job_parameter_values=values)
    assert [step.name for step in job.steps] == ["Render", "Join"]
    assert [dependency.dependsOn for dependency in job.steps[1].dependencies] == ["Render"]
    assert values["Blender"].value == sys.executable and values["OutputDir"].value == str(bundle / "output")
    chunks = [task["Frame"].value for task in model.StepParameterSpaceIterator(space=job.steps[0].parameterSpace)]
    rendered = [
        frame
        for chunk in chunks
        for part in chunk.split(",")
        for frame in range(int(part.split("-")[0]), int(part.split("-")[-1]) + 1)
    ]
    assert len(chunks) >= 2 and len(rendered) == len(set(rendered)) and 1 in rendered
    assert len(rendered) < 76  # the holds are left out: joined, not rendered

    result = subprocess.run([OPENJD, "run", bundle / "template.yaml"], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert frame_numbers(bundle / "output" / "frames") == sorted(rendered)
    # the job's log: the steps' own lines, none of Blender's or OpenGL's (EGL_BAD_MATCH), no bytes warnings
    assert not re.findall(r".*(?:EGL|Warning|Saved: |Read blend).*", result.stdout + result.stderr)

    local = tmp_path / "local" / "lesson.mp4"
    assert run("--out", local) == 0
    farmed = bundle / "output" / "lesson.mp4"
    assert_same_movie(decoded(farmed), decoded(local))
    assert bpy.data.movieclips.load(str(farmed)).frame_duration == 76
    assert chapters(farmed) == chapters(local) and chapters(local).count("[CHAPTER]") == 2
    for suffix in (".vtt", ".srt"):
        joined = subtitle_file(farmed, suffix)
        assert joined.read_text() == subtitle_file(local, suffix).read_text()
    assert "× i" in subtitle_file(local, ".vtt").read_text()
    assert sorted(path.name for path in (bundle / "output").iterdir()) == ["captions", "frames", "lesson.mp4"]
    assert temporaries(bundle) == [] and temporaries(bundle / "output") == []
    assert temporaries(bundle / "output" / "frames") == []


def test_a_bundle_folder_holding_other_files_is_refused(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    assert run("--farm-bundle", folder) == 2
    assert "'notes.txt'" in capsys.readouterr().err
    assert [path.name for path in folder.iterdir()] == ["notes.txt"]
    (folder / "notes.txt").unlink()
    assert run("--farm-bundle", folder, "--program", "reset") == 0  # an empty folder takes a bundle
    before = (folder / "template.yaml").read_bytes()
    (folder / "output").mkdir()  # as openjd run leaves it: the job's results are not replaced
    assert run("--farm-bundle", folder, "--program", "reset") == 2
    assert "'output'" in capsys.readouterr().err and (folder / "template.yaml").read_bytes() == before
    (folder / "output").rmdir()
    assert run("--farm-bundle", folder) == 0  # a bundle is replaced by the next
    assert (folder / "template.yaml").read_bytes() != before


def start(*arguments):
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), *LESSON, "--verbose", *map(str, arguments)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def stopped_after_its_first_frame(process):
    """Read a --verbose run's output up to its first frame written ("Saved: ..."), then stop it
    (SIGSTOP): it holds its claim on the folder, mid-chunk, until it is continued."""
    for line in process.stdout:  # ends with the process's output
        if "Saved:" in line:
            process.send_signal(signal.SIGSTOP)
            return
    raise AssertionError(f"no frame written; stderr: {process.stderr.read()}")


def test_chunk_processes_share_one_folder_at_the_same_time(tmp_path, capsys):
    """Another process stopped mid-chunk while this one renders a chunk overlapping it, into one folder."""
    folder = tmp_path / "frames"
    other = start("--frames", "1:24", "--out", folder)
    try:
        stopped_after_its_first_frame(other)
        assert run("--frames", "20:36", "--out", folder) == 0  # overlapping the other's 20 to 24, too
        capsys.readouterr()
        assert run("--out", folder) == 2  # a whole run, which replaces the folder, waits for the chunks
        assert "in use by another run" in capsys.readouterr().err
        other.send_signal(signal.SIGCONT)
        _, error = other.communicate(timeout=120)
        assert other.returncode == 0, error
    finally:
        if other.poll() is None:
            other.kill()
            other.wait()
    assert frame_numbers(folder) == list(range(1, 37))
    for frame in range(1, 37):
        safe_write.check_png(folder / f"frame_{frame:04d}.png", (64, 36))
    assert run("--frames", "16:28", "--out", tmp_path / "one") == 0
    for frame in range(16, 29):  # both sides of where the chunks meet and overlap
        name = f"frame_{frame:04d}.png"
        assert_same_render(read_png(folder / name), read_png(tmp_path / "one" / name))
    assert temporaries(folder) == [] and temporaries(tmp_path) == []

    before = {path.name: path.stat().st_ino for path in folder.iterdir()}
    assert run("--frames", "5:7", "--out", folder) == 0
    after = {path.name: path.stat().st_ino for path in folder.iterdir()}
    replaced = sorted(name for name in before if after[name] != before[name])
    assert replaced == ["frame_0005.png", "frame_0006.png", "frame_0007.png", "qd-join.json"]


def test_the_join_refuses_a_folder_with_a_frame_missing_or_damaged(tmp_path, capsys):
    folder = tmp_path / "frames"
    assert run("--frames", "1:9", "--out", folder) == 0
    capsys.readouterr()
    movie = tmp_path / "joined.mp4"
    assert run("--join", folder, "--out", movie) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith(f"render_movie.py: error: --join {folder}: ")
    # 10 to 20 hold frame 1, 22 to 26 frame 21 (x i read before i turns), 42 to 76 frame 41
    assert error[0].endswith("frames are missing: 21,27-41")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["frames"]

    assert run("--frames", "10:76", "--out", folder) == 0
    damaged = folder / "frame_0030.png"
    damaged.write_bytes(damaged.read_bytes()[:-20])
    capsys.readouterr()
    assert run("--join", folder, "--out", movie) == 2
    assert "frame_0030.png is damaged" in capsys.readouterr().err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["frames"]


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["--join", "frames", "--out", "x.png"], "--out must name the movie"),
        (["--join", "frames", "--frames", "1:2", "--out", "x.mp4"], "goes without --frames"),
        (["--farm-bundle", "b", "--farm-chunk-size", "0"], "--farm-chunk-size"),
        (["--join", "nowhere", "--out", "x.mp4"], "not a folder of frames"),
    ],
)
def test_bad_farm_options_are_one_line_exit_2(tmp_path, capsys, monkeypatch, arguments, named):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "frames").mkdir()
    assert run(*arguments) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and named in error[0]
    assert [path.name for path in tmp_path.iterdir()] == ["frames"]


def test_a_whole_run_into_a_folder_of_frames_and_its_plan_replaces_it(tmp_path):
    folder = tmp_path / "frames"
    assert run("--frames", "1:2", "--out", folder) == 0
    assert run("--program", "reset", "--out", folder) == 0  # the plan is the run's own, not in the way
    assert (folder / "qd-join.json").is_file() and os.listdir(folder)


def test_a_stopped_chunk_leaves_the_shared_folder_as_it_was(tmp_path):
    folder = tmp_path / "frames"
    assert run("--frames", "1:3", "--out", folder) == 0
    before = {path.name: path.read_bytes() for path in folder.iterdir()}
    chunk = start("--frames", "1:30", "--out", folder)
    stopped_after_its_first_frame(chunk)
    chunk.send_signal(signal.SIGTERM)
    chunk.send_signal(signal.SIGCONT)
    _, error = chunk.communicate(timeout=60)
    assert chunk.returncode == 143, error
    assert {path.name: path.read_bytes() for path in folder.iterdir()} == before
    assert temporaries(tmp_path) == [] and temporaries(folder) == []  # its shared lock too


def test_a_chunk_of_another_animation_is_refused_in_a_folder_of_frames(tmp_path, capsys):
    folder = tmp_path / "frames"
    assert run("--frames", "1:3", "--out", folder) == 0
    before = {path.name: path.read_bytes() for path in folder.iterdir()}
    capsys.readouterr()
    for other in (["--program", "j"], ["--resolution", "32x18"], ["--fps", "12"]):
        assert run("--frames", "4:6", "--out", folder, *other) == 2
        assert "frames of another animation" in capsys.readouterr().err
        assert {path.name: path.read_bytes() for path in folder.iterdir()} == before


def test_the_chunk_script_reads_open_job_description_range_expressions():
    from qd_addon.pipeline import farm_chunk

    assert farm_chunk.frames_of("1-3,7, 10-14:2", 1, 36) == [1, 2, 3, 7, 10, 12, 14]
    for bad in ("30-40", "0", "5-3", "1-9:0", "a", "1,,2", "-3"):
        with pytest.raises(UsageError, match="FRAMES"):
            farm_chunk.frames_of(bad, 1, 36)


# --- bundles and joins keep what the local movie has: the recording, the narration ---------------

NARRATION = "WEBVTT\n\nNOTEBOOK\n00:00.500 --> 00:02.500\nMultiply by <b>i</b> &amp; watch &lt;the tag&gt;\n"
NARRATED = "Multiply by i & watch <the tag>"  # the cue as plain text: what every subtitle file says
HOSTILE_NAME = "{{Param.OutputDir}} k\u00b2 = (\u2212k)\u00b2 \U0001f600 lesson"


def openjd_check(template):
    check = subprocess.run([OPENJD, "check", template], capture_output=True, text=True)
    assert check.returncode == 0 and "passes validation" in check.stdout, check.stdout + check.stderr


def test_a_bundle_carries_the_recording_and_the_narration_into_the_local_movie(tmp_path):
    voice = tone(tmp_path / "voice.wav", 7.0)  # longer than the lesson: the movie lasts as long
    (tmp_path / "lesson.vtt").write_text(NARRATION, encoding="utf-8")
    sound = ["--audio", tmp_path / "voice.wav", "--narration", tmp_path / "lesson.vtt"]
    bundle = tmp_path / "bundle"
    assert run(*sound, "--farm-bundle", bundle, "--farm-chunk-size", "20", "--out", f"{HOSTILE_NAME}.mp4") == 0
    openjd_check(bundle / "template.yaml")
    template = yaml.safe_load((bundle / "template.yaml").read_text(encoding="utf-8"))
    defaults = {parameter["name"]: parameter["default"] for parameter in template["parameterDefinitions"]}
    assert defaults["MovieName"] == HOSTILE_NAME and "{" not in template["name"]
    result = subprocess.run([OPENJD, "run", bundle / "template.yaml"], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    farmed = bundle / "output" / f"{HOSTILE_NAME}.mp4"
    local = tmp_path / "local" / "lesson.mp4"
    assert run(*sound, "--out", local) == 0
    assert_same_movie(decoded(farmed), decoded(local))
    assert len(decoded(farmed)) == 70  # 7 s at 10 fps: as long as the recording
    for suffix in (".vtt", ".srt"):
        assert subtitle_file(farmed, suffix).read_text() == subtitle_file(local, suffix).read_text()
    assert [cue.text for cue in captions.parse_subtitles(subtitle_file(farmed, ".vtt").read_text())] == [NARRATED]
    heard = sound_track(farmed)
    assert len(heard) >= len(voice) - 0.05 * TONE_RATE
    assert 0.8 <= loudness(heard[: len(voice)]) / loudness(voice) <= 1.25


HOSTILE_NAMES = {
    "open braces": "a{{b",
    "close braces": "a}}b",
    "a parameter reference": "{{Param.MovieName}}",
    "a task reference": "x{{Task.Param.Frame}}",
    "an emoji": "lesson \U0001f600",
    "emoji only": "\U0001f393\U0001f4d0",
    "YAML's line breaks": "a\x85b\u2028c\u2029d",
    "a byte order mark": "\ufeffname",
    "quotes": "a 'b' `c`",  # a name may hold no '"' or '\\' (Windows holds none: refused on every system)
    "YAML's indicators": "- &a !c #d %e @f, [g] {h}",  # nor '*' or ':'
    "130 characters": "n" * 130,
    "250 characters": "m" * 250,
}


@pytest.mark.parametrize("name", sorted(HOSTILE_NAMES))
def test_every_bundle_passes_openjd_check_whatever_its_movie_is_named(tmp_path, name):
    bundle = tmp_path / "bundle"
    stem = HOSTILE_NAMES[name]
    assert run("--program", "reset", "--farm-bundle", bundle, "--out", tmp_path / f"{stem}.mp4") == 0
    openjd_check(bundle / "template.yaml")
    template = model.decode_job_template(
        template=yaml.safe_load((bundle / "template.yaml").read_text(encoding="utf-8")),
        supported_extensions=["TASK_CHUNKING"],
    )
    values = model.preprocess_job_parameters(
        job_template=template, job_parameter_values={}, job_template_dir=bundle, current_working_dir=tmp_path
    )
    assert values["MovieName"].value == stem  # the movie's name reaches the Join step as it was written
    job = model.create_job(job_template=template, job_parameter_values=values)
    assert len(job.name) <= 128 and job.name.startswith("qd ")
    join = job.steps[1].script.actions.onRun.args
    assert join[join.index("--out") + 1].endswith("/{{Param.MovieName}}.mp4")


def test_a_lesson_of_many_quick_moves_fits_its_frames_in_the_bundles_1024_characters(tmp_path):
    bundle = tmp_path / "bundle"
    quick = ["--multiply-seconds", "0.1", "--hold-seconds", "0.1", "--fps", "30"]
    assert run("--program", "i -i " * 75, *quick, "--farm-bundle", bundle, "--out", "quick.mp4") == 0
    openjd_check(bundle / "template.yaml")
    template = yaml.safe_load((bundle / "template.yaml").read_text(encoding="utf-8"))
    frames = next(p["default"] for p in template["parameterDefinitions"] if p["name"] == "Frames")
    shows = json.loads((bundle / "qd-join.json").read_text(encoding="utf-8"))["shows"]
    listed = set(model.IntRangeExpr.from_str(frames))
    assert len(frames) <= 1024 and set(shows) <= listed  # every frame the movie shows is rendered
    assert len(shows) > len(listed) > len(set(shows))  # holds joined across the shortest gaps only
    assert len(farm.spans(sorted(set(shows)))) > 1024  # the frames alone would not have fitted


def test_a_bundle_folder_inside_the_package_it_copies_is_refused(tmp_path, capsys):
    before = sorted(os.walk(farm.PACKAGE))
    (tmp_path / "link").symlink_to(farm.PACKAGE)
    for bundle in (farm.PACKAGE / "pipeline" / "job", farm.PACKAGE, tmp_path / "link" / "job"):
        assert run("--farm-bundle", bundle, "--out", tmp_path / "m.mp4") == 2
        error = capsys.readouterr().err.strip().splitlines()
        assert len(error) == 1 and "lies inside qd's package" in error[0] and len(error[0]) < 400
    assert sorted(os.walk(farm.PACKAGE)) == before


@pytest.fixture(params=["imageio-ffmpeg", "sequencer"])
def encoder(request, monkeypatch):
    if request.param == "sequencer":
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    return request.param


def test_chunks_carry_the_narration_and_last_as_the_recording_which_the_join_muxes(tmp_path, capsys, encoder):
    voice = tone(tmp_path / "voice.wav", 7.0)
    (tmp_path / "lesson.vtt").write_text(NARRATION, encoding="utf-8")
    sound = ["--audio", tmp_path / "voice.wav", "--narration", tmp_path / "lesson.vtt"]
    folder = tmp_path / "frames"
    if encoder == "sequencer" and not bpy.app.build_options.audaspace:  # the bpy module of 4.2
        assert run(*sound, "--frames", "1:30", "--out", folder) == 2  # refused before any work, saying why
        assert "no audio library" in capsys.readouterr().err and not folder.exists()
        return
    assert run(*sound, "--frames", "1:30", "--out", folder) == 0
    assert run(*sound, "--frames", "31:70", "--out", folder) == 0  # the recording made the lesson 70 frames
    plan = json.loads((folder / "qd-join.json").read_text(encoding="utf-8"))
    assert [cue[2] for cue in plan["cues"]] == [NARRATED] and len(plan["shows"]) == 70
    movie = tmp_path / "joined.mp4"
    capsys.readouterr()
    assert run("--join", folder, "--narration", tmp_path / "lesson.vtt", "--out", movie) == 2
    assert "the join plan in" in capsys.readouterr().err and not movie.exists()  # it paced the frames already
    assert run("--join", folder, "--audio", tmp_path / "voice.wav", "--out", movie) == 0
    sys.modules.pop("imageio_ffmpeg", None) if encoder == "sequencer" else None
    heard = sound_track(movie)
    assert 0.5 <= loudness(heard[: len(voice)]) / loudness(voice) <= 1.5  # the sequencer pans mono at -3 dB
    subtitles = captions.parse_subtitles(subtitle_file(movie, ".vtt").read_text(encoding="utf-8"))
    assert [(cue.start, cue.end, cue.text) for cue in subtitles] == [(500, 2500, NARRATED)]


def test_a_join_refuses_a_recording_longer_than_its_frames(tmp_path, capsys):
    folder = tmp_path / "frames"
    assert run("--out", folder) == 0  # 76 frames: 7.6 s
    tone(tmp_path / "voice.wav", 9.0)
    capsys.readouterr()
    assert run("--join", folder, "--audio", tmp_path / "voice.wav", "--out", tmp_path / "m.mp4") == 2
    error = capsys.readouterr().err.strip()
    assert "the recording lasts 9 s, the frames 7.6 s" in error and "--audio" in error
    assert sorted(path.name for path in tmp_path.iterdir()) == ["frames", "voice.wav"]


def test_a_join_follows_the_captions_of_its_frames(tmp_path):
    """Frames rendered with ``--captions soft`` (none in the picture) join into a movie whose
    subtitle track carries the captions; either way the subtitle files go to captions/, where no
    player loads them by itself."""
    from tests.pipeline.test_encoders import track_cues
    from tests.presentation.test_reading import read_subtitles

    for mode in ("soft", "burnt"):
        folder, movie = tmp_path / f"{mode}-frames", tmp_path / f"{mode}.mp4"
        assert run("--captions", mode, "--out", folder) == 0
        assert json.loads((folder / "qd-join.json").read_text())["captions"] == mode
        assert run("--join", folder, "--out", movie) == 0
        written = read_subtitles(subtitle_file(movie, ".srt").read_text(encoding="utf-8"))
        assert track_cues(movie) == (written if mode == "soft" else [])
    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "burnt-frames",
        "burnt.mp4",
        "captions",
        "soft-frames",
        "soft.mp4",
    ]
