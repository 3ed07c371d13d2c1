"""Quiet logs: without --verbose a run prints only its own lines (its phases, its progress, what
it wrote), none of Blender's (a frame saved, a file read, a copy saved), Cycles' lines about the
GPU libraries a CPU machine lacks, or OpenGL's warnings; progress lines say only what is true for
the engine. Read at the file descriptors, where Blender writes."""

import re
import subprocess
import sys

from qd_addon.pipeline import render as render_movie

TINY = ["--resolution", "64x36", "--samples", "1", "--program", "i"]
OURS = re.compile(r"^(preparing|rendering|encoding the movie|verifying|wrote |render_movie\.py: )")


def printed(capfd, *arguments):
    """Every line a run prints at the file descriptors 1 and 2, in this process."""
    capfd.readouterr()
    assert render_movie.main([*TINY, *map(str, arguments)]) == 0
    captured = capfd.readouterr()
    return [line for line in (captured.out + captured.err).replace("\r", "\n").splitlines() if line.strip()]


def test_a_cycles_still_on_a_cpu_prints_only_its_own_lines(tmp_path, capfd):
    lines = printed(capfd, "--engine", "cycles", "--out", tmp_path / "c.png", "--save-blend", tmp_path / "c.blend")
    assert [line for line in lines if not OURS.match(line)] == []
    assert not [line for line in lines if re.search("CUEW|HIPEW|initialization failed|Saved|EGL", line)]


def test_with_verbose_blenders_own_lines_are_shown(tmp_path, capfd):
    lines = printed(capfd, "--verbose", "--out", tmp_path / "w.png", "--save-blend", tmp_path / "w.blend")
    assert any(line.startswith("Info: Saved copy as") for line in lines)  # the .blend's save
    assert any("Saved: " in line for line in lines)  # the still's


def test_progress_says_how_much_of_a_frame_was_rendered_only_where_that_means_something(tmp_path, capfd):
    """Workbench renders whole frames: its lines say nothing of a share; Cycles renders each frame
    after the first only where it changed, and says how much."""
    workbench = printed(capfd, "--frames", "90:94", "--out", tmp_path / "w")
    cycles = printed(capfd, "--engine", "cycles", "--frames", "90:94", "--out", tmp_path / "c")
    assert [line for line in workbench if line.startswith("rendering frame")]
    assert not [line for line in workbench if "of the frame" in line]
    assert [line for line in cycles if re.match(r"rendering frame 5 of 5 .* \d+% of the frame$", line)]


def test_a_farm_chunk_prints_its_line_and_nothing_of_blenders(tmp_path):
    """The bundle's chunk script under a Python with the bpy module, as ``openjd run`` starts it
    (``-b -P``): its one line; with --verbose, Blender's too."""
    bundle = tmp_path / "bundle"
    assert render_movie.main([*TINY, "--fps", "10", "--farm-bundle", str(bundle), "--out", "lesson.mp4"]) == 0
    command = [sys.executable, "-b", "-P", str(bundle / "qd" / "farm_chunk.py"), "--", str(bundle / "scene.blend")]
    command += ["1,30-32", str(tmp_path / "frames"), str(bundle / "qd-join.json")]
    quiet = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path)
    assert quiet.returncode == 0, quiet.stderr
    lines = [line for line in (quiet.stdout + quiet.stderr).splitlines() if line.strip()]
    assert lines == [f"farm_chunk.py: rendered frames 1,30-32 into {tmp_path / 'frames'}"], lines
    loud = subprocess.run([*command, "--verbose"], capture_output=True, text=True, cwd=tmp_path)
    assert loud.returncode == 0 and "Saved: " in loud.stdout + loud.stderr
