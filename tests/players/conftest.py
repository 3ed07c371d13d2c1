"""Fixtures for the player tests: Debian's mpv and VLC (``apt-get install mpv vlc``) playing the
movies qd writes, to see which subtitles each loads by itself.

They run only when named (``pytest tests/players``, as .ci/run does) and fail, not skip, when a
player is missing. VLC refuses to run as root: as root it runs as the user nobody, so the movies
are written to a folder everyone may read.
"""

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from qd_addon.pipeline import render as render_movie

TINY = ["--resolution", "320x180", "--fps", "4", "--samples", "1"]


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def player(name):
    found = shutil.which(name)
    assert found, f"{name} is not installed (Debian: apt-get install mpv vlc)"
    return found


@pytest.fixture(scope="session")
def shared_folder():
    """A folder everyone may read (VLC runs as nobody under root), removed at the end."""
    folder = Path(tempfile.mkdtemp(prefix="qd-players-"))
    folder.chmod(0o755)
    yield folder
    shutil.rmtree(folder)


def readable_by_all(folder):
    for path in [folder, *folder.rglob("*")]:
        path.chmod(0o755 if path.is_dir() else 0o644)


@pytest.fixture(scope="session")
def movies(shared_folder):
    """{"burnt": movie, "soft": movie} of one lesson in one folder, as the command line writes them."""
    folder = shared_folder / "lesson"
    made = {}
    for captions in ("burnt", "soft"):
        out = folder / f"{captions}.mp4"
        assert render_movie.main([*TINY, "--program", "i j", "--captions", captions, "--out", str(out)]) == 0
        made[captions] = out
    readable_by_all(shared_folder)
    return made


def mpv(movie, *options):
    """mpv's output playing the first frame of ``movie`` with no configuration and no window."""
    command = [player("mpv"), "--no-config", "--vo=null", "--ao=null", "--frames=1", *options, str(movie)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout + result.stderr


def mpv_tracks(movie, sub_auto):
    """The tracks mpv lists for ``movie`` with ``--sub-auto`` (exact, its default, fuzzy or all):
    their lines, and the subtitle track it selects (``no`` for none)."""
    out = mpv(movie, f"--sub-auto={sub_auto}", "--term-playing-msg=QD-SID ${sid}")
    tracks = [line.strip() for line in out.splitlines() if "--vid=" in line or "--sid=" in line or "--aid=" in line]
    selected = next(line.split(" ", 1)[1] for line in out.splitlines() if line.startswith("QD-SID "))
    return tracks, selected


def vlc_log(movie, *options):
    """VLC's debug log playing ``movie`` to its end with no window and no sound (as nobody under root)."""
    home = Path(tempfile.mkdtemp(prefix="qd-vlc-home-"))
    home.chmod(0o777)
    prefix = ["runuser", "-u", "nobody", "--"] if os.geteuid() == 0 else []
    command = [*prefix, "env", f"HOME={home}", player("cvlc"), "--play-and-exit", "--vout=dummy", "--aout=dummy"]
    try:
        result = subprocess.run([*command, *options, "-vv", str(movie)], capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(home, ignore_errors=True)
    return result.stdout + result.stderr


def vlc_subtitles(movie, fuzzy):
    """The subtitle files VLC loads by itself for ``movie`` at ``--sub-autodetect-fuzzy`` ``fuzzy``
    (3, its default: names that start with the movie's; 1: any subtitle file), and the folders it looked in."""
    log = vlc_log(movie, f"--sub-autodetect-fuzzy={fuzzy}")
    loaded = [
        line.split("autodetected subtitle: ", 1)[1] for line in log.splitlines() if "autodetected subtitle: " in line
    ]
    looked = [
        line.split("looking for a subtitle file in ", 1)[1] for line in log.splitlines() if "subtitle file in " in line
    ]
    assert looked, "VLC did not look for subtitles: " + log[-500:]
    return loaded, looked
