"""A held frame is decoded once: imageio-ffmpeg's ffmpeg reads the distinct frames through a
concat list, each shown for its run. The movie must still show every frame at its own time."""

import subprocess

import numpy as np
import pytest

from qd_addon.pipeline import output
from qd_addon.pipeline import render as render_movie
from tests.movie_colours import FFMPEG

SIZE = 64, 36
# "i j" at 10 frames a second: each turn 5 frames, each hold 5 frames: runs of one, and of six.
OPTIONS = ["--program", "i j", "--fps", "10", "--multiply-seconds", "0.5", "--hold-seconds", "0.5"]
OPTIONS += ["--resolution", "x".join(map(str, SIZE)), "--no-chapters"]


def every_frame(movie):
    """Every frame of a movie as int RGB (frames, height, width, 3), decoded by ffmpeg."""
    raw = subprocess.run(
        [FFMPEG, "-v", "error", "-i", str(movie), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        capture_output=True,
        check=True,
    ).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, SIZE[1], SIZE[0], 3).astype(int)


@pytest.mark.parametrize("fps", [30, 24, 30000 / 1001])
def test_each_run_starts_at_its_first_frames_time_to_the_microsecond(fps):
    runs = [("a.png", 1), ("b.png", 45), ("c.png", 2), ("d.png", 1000), ("e.png", 7)]
    lines = output.concat_list(runs, fps).splitlines()
    durations = [float(line.split()[1]) for line in lines if line.startswith("duration")]
    starts = np.cumsum([0.0, *durations])
    firsts = np.cumsum([0, *(count for _, count in runs)])
    assert np.abs(starts - firsts / fps).max() <= 0.5e-6
    named = [line.split()[1] for line in lines if line.startswith("file")]
    assert named == [name for name, _ in runs] + [runs[-1][0]]


def test_the_movie_shows_each_frame_at_its_own_time(tmp_path):
    movie, folder = tmp_path / "m.mp4", tmp_path / "frames"
    assert render_movie.main([*OPTIONS, "--out", str(movie)]) == 0
    assert render_movie.main([*OPTIONS, "--out", f"{folder}/"]) == 0
    pngs = sorted(folder.glob("frame_*.png"))
    expected = np.array([every_frame(png)[0] for png in pngs])
    runs = output.held_runs(folder, range(1, len(pngs) + 1))
    assert max(count for _, count in runs) >= 5 and min(count for _, count in runs) == 1, runs
    found = every_frame(movie)
    assert len(found) == len(expected)
    for n, frame in enumerate(found):
        distance = np.abs(expected - frame).mean(axis=(1, 2, 3))
        nearest = int(np.argmin(distance))
        assert np.array_equal(expected[nearest], expected[n]), (n, nearest, distance[n], distance[nearest])
