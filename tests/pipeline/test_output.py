"""Outputs that never lie, tried for real: a full disk, SIGINT, SIGTERM and kill -9 of a running
render, two runs to one output, long names, stale frames, and the command line's bounds."""

import errno
import os
import re
import signal
import subprocess
from pathlib import Path

import pytest

from qd_addon import safe_write, system
from qd_addon.pipeline import render as render_movie
from tests.movie_colours import FFMPEG
from tests.pipeline.conftest import (
    STOPS,
    TERMINATE,
    fill,
    read_png,
    run_in_another_process,
    snapshot,
    stop,
    temporaries,
)

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "render_movie.py"
TINY = ["--resolution", "64x36", "--samples", "1"]


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


def one_line(capsys):
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1, error
    return error[0]


def start(*arguments):
    """A render in another process (the venv's Python), its output read line by line."""
    return run_in_another_process(
        SCRIPT,
        *TINY,
        *arguments,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_progress(process):
    """Read the process's output (it runs with --verbose: Blender's line a frame, "Saved: ...")
    up to its first frame written."""
    for line in process.stdout:  # ends with the process's output
        if "Saved:" in line:
            return
    raise AssertionError(f"no frame written; stderr: {process.stderr.read()}")


LARGER = ["--resolution", "160x90"]  # frames of more bytes: fewer of them fill the page left
PREVIOUS = {  # a good previous output of each kind, a larger run over it, and the space left for that
    "movie": ("m.mp4", ["--program", "i", "--frames", "1:3"], ["--program", "i", "--frames", "1:24", *LARGER], 4096),
    "still": ("s.png", ["--program", "i"], ["--program", "i", "--still-frame", "40"], 0),
    "frames": ("f", ["--program", "i j", "--frames", "1:3"], ["--program", "i j", "--frames", "20:28"], 4096),
}  # a page left: the movie is cut off inside (its 24 frames, most of them held, need some 6 KB at
# 160x90), the first frame fits, the rest do not


@pytest.mark.parametrize("kind", sorted(PREVIOUS))
def test_a_full_disk_keeps_the_previous_output(small_disk, capsys, kind):
    name, first, second, leave = PREVIOUS[kind]
    out = small_disk / name
    assert run(*first, "--out", out) == 0
    before = snapshot(out)
    fill(small_disk, leave)
    capsys.readouterr()
    assert run(*second, "--out", out) == 1
    assert one_line(capsys).startswith(f"render_movie.py: failed: cannot write {out}: ")
    assert snapshot(out) == before
    assert temporaries(small_disk) == []


def test_a_failed_baked_scene_keeps_the_runs_other_output_too(small_disk, capsys):
    frames, blend = small_disk / "f", small_disk / "s.blend"
    assert run("--program", "i", "--frames", "1:2", "--out", frames, "--save-blend", blend) == 0
    before = snapshot(frames), snapshot(blend)
    fill(small_disk, leave=64 * 4096)  # room for the frames, not for a second .blend
    capsys.readouterr()
    assert run("--program", "i", "--frames", "1:4", "--out", frames, "--save-blend", blend) == 1
    assert one_line(capsys).startswith(f"render_movie.py: failed: cannot write {blend}: ")
    assert (snapshot(frames), snapshot(blend)) == before and temporaries(small_disk) == []


def test_a_whole_run_replaces_a_folder_of_more_frames(tmp_path):
    out, alone = tmp_path / "frames", tmp_path / "alone"
    slow = ("--fps", "6")  # fewer frames to render; what is replaced is the same at any rate
    assert run(*slow, "--program", "reset", "--out", alone) == 0
    shorter = sorted(p.name for p in alone.glob("frame_*.png"))
    assert run(*slow, "--program", "i", "--frames", f"1:{len(shorter) + 4}", "--out", out) == 0
    assert run(*slow, "--program", "reset", "--out", out) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [*shorter, "qd-join.json"]  # no stale frames; the plan for --join is the run's own
    assert shorter == [f"frame_{n:04d}.png" for n in range(1, len(shorter) + 1)]
    assert read_png(out / shorter[-1]).shape == (36, 64, 4)
    assert temporaries(tmp_path) == []


def test_a_whole_run_refuses_a_folder_holding_other_files(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert run("--program", "reset", "--out", tmp_path) == 2
    assert "notes.txt" in one_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize("number, status", sorted(STOPS.items()))
def test_a_signal_stops_the_render_and_keeps_the_previous_movie(tmp_path, number, status):
    out = tmp_path / "m.mp4"
    assert run("--program", "i", "--frames", "1:3", "--out", out) == 0
    before = snapshot(out)
    process = start("--program", "i j", "--out", out, "--verbose")
    wait_for_progress(process)
    stop(process, number)
    rest, error = process.communicate(timeout=60)
    assert process.returncode == status
    assert (
        error.strip().splitlines()[-1]
        == f"render_movie.py: stopped by {signal.Signals(number).name}; previous outputs are unchanged"
    )
    frames_after = [line for line in rest.splitlines() if "Saved:" in line]
    assert len(frames_after) <= 2  # within a frame (plus one the pipe may already hold), not 231 more
    assert snapshot(out) == before and temporaries(tmp_path) == []


def test_after_kill_9_the_next_run_removes_the_dead_runs_temporaries(tmp_path):
    out = tmp_path / "m.mp4"
    assert run("--program", "i", "--frames", "1:3", "--out", out) == 0
    before = snapshot(out)
    process = start("--program", "i j", "--out", out, "--verbose")
    wait_for_progress(process)
    process.kill()
    process.communicate(timeout=60)
    assert snapshot(out) == before
    left = temporaries(tmp_path)
    assert f".qd-lock.{out.name}" in left and any(
        name.startswith(f".qd-tmp.{safe_write.HOST}.{process.pid}.") for name in left
    )
    assert run("--program", "i", "--frames", "1:2", "--out", out) == 0
    assert temporaries(tmp_path) == []


def test_a_second_run_to_the_same_output_is_refused(tmp_path, capsys):
    out = tmp_path / "m.mp4"
    process = start("--program", "i j", "--out", out, "--verbose")
    try:
        wait_for_progress(process)
        assert run("--program", "i", "--frames", "1:2", "--out", out) == 2
        captured = capsys.readouterr()
        assert (
            captured.err.strip() == f"render_movie.py: error: {out} is in use by another run "
            f"(it holds .qd-lock.{out.name})"
        )
        assert "frame " not in captured.err.replace(f"render_movie.py: error: {out}", "")  # before any work
    finally:
        stop(process, TERMINATE)
        _, error = process.communicate(timeout=60)
    assert process.returncode == STOPS[TERMINATE], error
    assert temporaries(tmp_path) == []


@pytest.mark.parametrize("suffix, arguments", [(".png", []), (".mp4", ["--frames", "1:2"]), ("", ["--frames", "1:2"])])
def test_a_252_character_name_works_where_the_path_fits(tmp_path, capsys, suffix, arguments):
    """A name near the file systems' 255: written; on a Windows without long paths the path is
    past MAX_PATH, and refused before any work."""
    out = tmp_path / ("a" * (252 - len(suffix)) + suffix)
    assert len(out.name) == 252
    limit = system.path_limit(tmp_path)[0]
    if limit < system.path_length(out):
        assert run("--program", "i", *arguments, "--out", out) == 2
        assert f"past the system's {limit}: choose a shorter path" in one_line(capsys)
        assert not out.exists()
    else:
        assert run("--program", "i", *arguments, "--out", out) == 0
        assert out.exists()
    assert temporaries(tmp_path) == []


def test_a_file_system_without_hard_links_gets_the_holds_copied(tmp_path, monkeypatch):
    """FAT and exFAT (USB sticks) have no hard links: each held frame is a copy, and the movie is
    the same frames as where holds are links."""
    assert run("--program", "i", "--frames", "70:90", "--out", tmp_path / "linked.mp4") == 0

    def no_links(source, target):
        raise OSError(errno.EPERM, os.strerror(errno.EPERM), str(source))

    monkeypatch.setattr(os, "link", no_links)
    assert run("--program", "i", "--frames", "70:90", "--out", tmp_path / "f") == 0
    assert run("--program", "i", "--frames", "70:90", "--out", tmp_path / "copied.mp4") == 0
    frames = sorted((tmp_path / "f").glob("frame_*.png"))
    assert len(frames) == 21 and all(os.stat(frame).st_nlink == 1 for frame in frames)
    assert len({frame.read_bytes() for frame in frames}) < len(frames)  # holds among them, copied
    assert every_frame(tmp_path / "copied.mp4") == every_frame(tmp_path / "linked.mp4")


def every_frame(movie):
    """The movie's frames decoded by ffmpeg, as raw RGB bytes."""
    command = [FFMPEG, "-v", "error", "-i", str(movie), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    return subprocess.run(command, capture_output=True, check=True).stdout


def test_a_baked_scene_inside_the_folder_of_frames_is_refused(tmp_path, capsys):
    assert run("--program", "i", "--out", tmp_path / "f", "--save-blend", tmp_path / "f" / "s.blend") == 2
    assert "beside the --out folder" in one_line(capsys) and list(tmp_path.iterdir()) == []


def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run("--program", "i", "--out", "") == 2
    assert (
        one_line(capsys) == "render_movie.py: error: --out is empty: give a .mp4 or .png file, or a folder "
        "for the frames"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("samples", ["1e20", "100000000000000000000", "0", "65537"])
def test_samples_out_of_range_name_the_option(tmp_path, capsys, samples):
    assert run("--program", "i", "--samples", samples, "--out", tmp_path / "x.png") == 2
    assert "--samples" in one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_program_too_long_is_refused_before_any_work(tmp_path, capsys):
    assert run("--program", "i " * (render_movie.PROGRAM_TOKENS_MAX + 1), "--out", tmp_path / "x.mp4") == 2
    captured = capsys.readouterr()
    assert captured.err.strip().startswith("render_movie.py: error: --program 'i i i")
    assert captured.err.strip().endswith(
        f"nor a program: a program has at most {render_movie.PROGRAM_TOKENS_MAX} tokens; token "
        f"{render_movie.PROGRAM_TOKENS_MAX + 1} starts at character {2 * render_movie.PROGRAM_TOKENS_MAX + 1}: 'i '"
    )
    assert captured.out == "" and list(tmp_path.iterdir()) == []


def test_an_animation_too_long_is_refused_before_rendering(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(render_movie, "ANIMATION_FRAMES_MAX", 200)  # "i" fits, not with its closing hold
    assert run("--program", "i", "--out", tmp_path / "new" / "x.mp4") == 2
    assert re.fullmatch(
        r"render_movie.py: error: --program 'i' makes 2\d\d frames of animation, more than "
        r"the 200 allowed",
        one_line(capsys),
    )
    assert list(tmp_path.iterdir()) == []  # not even the folder it would have made


def test_help_states_the_bounds_and_how_folders_are_replaced(capsys):
    with pytest.raises(SystemExit):
        render_movie.parse_arguments(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for words in (
        f"at most {render_movie.PROGRAM_TOKENS_MAX} tokens",
        f"{render_movie.ANIMATION_FRAMES_MAX} frames",
        f"1 to {render_movie.SAMPLES_MAX}",
        "replaces only its own frames",
        "a whole run replaces the folder",
        "130 and 143",
    ):
        assert words in text


def test_the_final_message_lists_what_was_written(tmp_path, capsys):
    movie, blend, frames = tmp_path / "m.mp4", tmp_path / "s.blend", tmp_path / "f"
    assert run("--program", "i", "--frames", "1:2", "--out", movie, "--save-blend", blend) == 0
    assert re.fullmatch(
        rf"wrote the movie {re.escape(str(movie))} \(2 frames\) with its captions "
        rf"{re.escape(os.path.join('captions', 'm.vtt'))} and {re.escape(os.path.join('captions', 'm.srt'))} and the baked "
        rf"scene {re.escape(str(blend))} in \d+\.\ds",
        capsys.readouterr().out.splitlines()[-1],
    )
    assert run("--program", "i", "--frames", "3:5", "--out", frames) == 0
    assert re.fullmatch(
        rf"wrote 3 frames in {re.escape(str(frames))} \(frame_0003.png to frame_0005.png\) in \d+\.\ds",
        capsys.readouterr().out.splitlines()[-1],
    )
    assert sorted(os.listdir(frames)) == ["frame_0003.png", "frame_0004.png", "frame_0005.png", "qd-join.json"]
